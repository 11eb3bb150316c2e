"""The vehicle's shadow on the ground, drawn as an image effect instead of by the renderer.

A renderer that draws the vehicle's solids must re-bake the sun's shadow map at every
frame (the vehicle moves), about half of a realistic frame's cost; the eye-in-hand camera
below the body never sees the vehicle itself, only its shadow. So the camera's scene
leaves the vehicle out of the perception role (vision.scene.RegisterVehicle
``perception=False``), the shadow map of the fixed field is baked once, and the vehicle's
shadow is put back here:

1. every perceived solid of the vehicle (vision.vehicle_shape.vehicle_solids: hub, arms,
   skids, struts, gripper; the rotor discs cast none) is sampled at its corners (boxes) or
   on its two end circles (cylinders, 16 points each) in the body frame B;
2. each point p_W is projected along the sun's travel direction d onto the ground plane
   z = 0: p_g = p_W - (z_W / d_z) d; the projection of a convex solid is convex, and so is
   its perspective image: each solid's shadow is the convex hull of its points' pixels;
3. each hull is drawn by coverage, not by filling whole pixels: an edge covers a pixel by
   c = clamp(1/2 + s / r, 0, 1), s the signed distance [px] of the pixel's centre inside
   the edge, and the hull by the product of its edges' c (the union of hulls: their
   largest). The ramp r holds the pixel's own width (a box of variance 1/12 px^2) and the
   penumbra: the sun's disc (0.53 deg = a) spreads the light reaching a point of the
   ground over a disc of diameter a l across the ray, l = z / sin(e) the path from the
   edge's height z above the ground, and a l / sin(e) along the sun's azimuth (the ray
   meets the ground obliquely); a disc's 1-D spread has the standard deviation of a
   quarter of its diameter, so an edge whose ground normal makes the angle t with the
   azimuth gets sigma = a z / (4 sin(e)) sqrt(cos(t)^2 / sin(e)^2 + sin(t)^2) [m], times
   f / depth in pixels, and r = sqrt(12 sigma^2 + 1) (the ramp of the same variance). The
   half-covered level c = 1/2 is the edge itself, which is where the renderer's per-pixel
   shadow test puts it (shadow-mapped shadows have no penumbra: ``sun_diameter_rad=0``
   draws that hard edge); a thin part (an arm at 5 m: 1.3-2.6 px) stays less than fully
   dark, as under the real sun;
4. the image is multiplied, per colour channel, by 1 - m (1 - s), m the mask and s the
   shadowed over lit radiance of the ground: the sun's diffuse term removed, the sky
   light's and the renderer's residual light (RESIDUAL_LIGHT) kept (Lambertian ground, the
   lights of vision.terrain.field_lights).

The plane is the ground: on a raised surface (the cap, a stone) the rendered shadow would
fall shifted by its height / tan(elevation) towards the sun's azimuth, and is drawn where
the ground's would be. On a capsule's cap (its top 0.12 m up) that is 0.12 / tan(e): more
than the 0.04 m cap below e = 72 deg, so the drawn shadow may darken a cap the sun still
lights, or miss one it shades.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.geometry import Box, Cylinder

from drake_quad.vision.terrain import SKY_COLOR, SKY_ELEVATION_DEG, SUN_COLOR
from drake_quad.vision.vehicle_shape import VehicleShape, vehicle_solids

SUN_DIAMETER_RAD = math.radians(0.53)
# [-] the light RenderEngineVtk leaves in the sun's shadow beyond the sky light's diffuse
# term, in units of a unit-intensity light at normal incidence on the same surface:
# measured on renders of the realistic field with and without the vehicle's solids (0.205,
# 0.213 and 0.22 at sun elevations 51, 60 and 75 deg: a constant term).
RESIDUAL_LIGHT = 0.21
# [px] where RenderEngineVtk draws the point the pinhole K puts at (u, v): at
# (u - 1/2, v - 1/2) (measured: the shift of the drawn shadow that best matches the rendered
# one is (-0.5, -0.5) px at 1, 2 and 5 m). The mask follows the rendered image.
RENDER_PIXEL_OFFSET = -0.5
_RING = 16  # points per end circle of a cylinder


def _solid_points(X_BG, shape) -> np.ndarray:
    """Points in B whose convex hull is the solid (box corners, cylinder end circles)."""
    if isinstance(shape, Box):
        h = np.array([shape.width(), shape.depth(), shape.height()]) / 2.0
        pts = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                        for sz in (-1, 1)]) * h
    elif isinstance(shape, Cylinder):
        a = np.linspace(0.0, 2.0 * math.pi, _RING, endpoint=False)
        r, hz = shape.radius(), shape.length() / 2.0
        ring = np.column_stack([r * np.cos(a), r * np.sin(a), np.zeros(_RING)])
        pts = np.vstack([ring + [0, 0, -hz], ring + [0, 0, hz]])
    else:
        raise ValueError(f"vehicle solid of shape {type(shape).__name__}: need Box or Cylinder")
    R, p = X_BG.rotation().matrix(), X_BG.translation()
    return pts @ R.T + p


@dataclasses.dataclass(frozen=True, eq=False)
class VehicleShadow:
    """The sun's shadow of the vehicle as an image effect (module doc); compared by
    identity (it holds arrays)."""

    direction_W: tuple  # [-] unit travel direction of the sun's light (d_z < 0)
    shade_rgb: tuple  # [-] per channel: shadowed / lit radiance of the ground
    points_B: tuple  # [m] per solid, an (k, 3) array of points in B (module doc, step 1)
    sun_diameter_rad: float = SUN_DIAMETER_RAD  # [rad] the sun's disc (0: a hard edge)

    @staticmethod
    def from_field(f, sun, *, shape: VehicleShape = VehicleShape()) -> "VehicleShadow | None":
        """The shadow of a realistic field ``f`` (vision.field.FieldConfig with shadows) under
        ``sun`` (vision.field.Sun; None: no sun, no shadow); None on a flat or unshadowed
        field."""
        if sun is None or not f.realistic or not f.shadows:
            return None
        d = np.asarray(sun.direction_W, float)
        sin_sun = -d[2]
        sun_rgb = f.sun_intensity * sin_sun * np.array(SUN_COLOR)
        sky_rgb = (f.sky_intensity * math.sin(math.radians(SKY_ELEVATION_DEG))
                   * np.array(SKY_COLOR))
        shade = (sky_rgb + RESIDUAL_LIGHT) / (sun_rgb + sky_rgb + RESIDUAL_LIGHT)
        points = tuple(_solid_points(X, s) for _, X, s, _, perceived in vehicle_solids(shape)
                       if perceived)
        return VehicleShadow(direction_W=tuple(d), shade_rgb=tuple(float(v) for v in shade),
                             points_B=points)

    def mask(self, X_WB, X_WC, K, width: int, height: int):
        """The shadow mask in the rendered (undistorted) image of the camera at ``X_WC``:
        (m, y0, x0), m a float32 array in [0, 1] covering rows y0.. and columns x0.. (the
        shadow's bounding box and its soft edge), or None when no shadow is in view."""
        import cv2

        d = np.asarray(self.direction_W)
        sin_e = max(-d[2], 0.05)
        a = d[:2] / max(math.hypot(d[0], d[1]), 1e-12)  # the sun's azimuth on the ground
        R_WB, p_WB = X_WB.rotation().matrix(), X_WB.translation()
        X_CW = X_WC.inverse()
        R_CW, p_CW = X_CW.rotation().matrix(), X_CW.translation()
        K = np.asarray(K, float)
        focal = 0.5 * (K[0, 0] + K[1, 1])
        solids = []
        for pts in self.points_B:
            p_W = pts @ R_WB.T + p_WB
            p_g = p_W - np.outer(p_W[:, 2] / d[2], d)  # step 2: along d onto z = 0
            p_C = p_g @ R_CW.T + p_CW
            if np.any(p_C[:, 2] <= 1e-3):
                continue  # behind the camera
            uv = (p_C @ K.T)[:, :2] / p_C[:, 2:3] + RENDER_PIXEL_OFFSET
            i = cv2.convexHull(uv.astype(np.float32), returnPoints=False).ravel()
            if len(i) < 3:
                continue
            j = np.roll(i, -1)  # edge k runs from vertex i[k] to vertex j[k]
            e = uv[j] - uv[i]
            length = np.hypot(e[:, 0], e[:, 1])
            keep = length > 1e-9
            i, j, e, length = i[keep], j[keep], e[keep], length[keep]
            turn = np.sum(uv[i, 0] * uv[j, 1] - uv[j, 0] * uv[i, 1])
            n = np.column_stack([-e[:, 1], e[:, 0]]) * (np.sign(turn) / length)[:, None]
            # step 3: the penumbra of each edge (Gaussian sigma), on the ground and in px
            g = p_g[j, :2] - p_g[i, :2]
            n_g = np.column_stack([-g[:, 1], g[:, 0]]) / np.maximum(
                np.hypot(g[:, 0], g[:, 1]), 1e-12)[:, None]
            along = n_g @ a
            z = 0.5 * (p_W[i, 2] + p_W[j, 2])
            sigma_g = (0.25 * self.sun_diameter_rad * np.maximum(z, 0.0) / sin_e
                       * np.sqrt(along**2 / sin_e**2 + 1.0 - along**2))
            sigma_px = sigma_g * focal / (0.5 * (p_C[i, 2] + p_C[j, 2]))
            ramp = np.sqrt(12.0 * sigma_px**2 + 1.0)  # [px] the ramp of the same variance
            solids.append((uv[i], n, ramp))
        if not solids:
            return None
        boxes = []
        for v, _, ramp in solids:
            r = 0.5 * float(ramp.max()) + 1.0
            boxes.append((max(0, int(math.floor(v[:, 0].min() - r))),
                          min(width, int(math.ceil(v[:, 0].max() + r)) + 1),
                          max(0, int(math.floor(v[:, 1].min() - r))),
                          min(height, int(math.ceil(v[:, 1].max() + r)) + 1)))
        x0, y0 = min(b[0] for b in boxes), min(b[2] for b in boxes)
        x1, y1 = max(b[1] for b in boxes), max(b[3] for b in boxes)
        if x1 <= x0 or y1 <= y0:
            return None
        m = np.zeros((y1 - y0, x1 - x0), np.float32)
        for (v, n, ramp), (bx0, bx1, by0, by1) in zip(solids, boxes):
            if bx1 <= bx0 or by1 <= by0:
                continue
            # each edge's coverage of each pixel: 1/2 + its signed distance / the ramp, in
            # [0, 1]; the solid's coverage the product over its edges
            k = (n / ramp[:, None]).astype(np.float32)
            off = (0.5 - np.sum(v * n, axis=1) / ramp).astype(np.float32)
            u = np.arange(bx0, bx1, dtype=np.float32)
            w = np.arange(by0, by1, dtype=np.float32)
            c = (w[None, :, None] * k[:, 1, None, None] + (off[:, None, None]
                 + u[None, None, :] * k[:, 0, None, None]))
            np.clip(c, 0.0, 1.0, out=c)
            c = np.prod(c, axis=0)
            sub = m[by0 - y0:by1 - y0, bx0 - x0:bx1 - x0]
            np.maximum(sub, c, out=sub)
        return m, y0, x0


def apply_shadow(img_float, shade_mask, shade_rgb) -> None:
    """Darkens the float32 (H, W, 3) image in place by the mask of :meth:`VehicleShadow.mask`
    (None: nothing): each channel c times 1 - m (1 - shade_rgb[c])."""
    if shade_mask is None:
        return
    m, y0, x0 = shade_mask
    roi = img_float[y0:y0 + m.shape[0], x0:x0 + m.shape[1]]
    k = 1.0 - np.asarray(shade_rgb, np.float32)
    roi *= 1.0 - m[:, :, None] * k


__all__ = ["RENDER_PIXEL_OFFSET", "RESIDUAL_LIGHT", "SUN_DIAMETER_RAD", "VehicleShadow",
           "apply_shadow"]
