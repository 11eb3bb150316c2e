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
3. the hulls are filled on a 4 x 4 grid per pixel (each pixel gets its covered fraction) and
   the edge softened by a Gaussian of
   sigma ``edge_px``: the sun's disc (0.53 deg) makes a penumbra of w = h 0.0093 / sin(e)
   on the ground at height h, seen from the camera at about that height: f 0.0093 / sin(e)
   pixels whatever the height (4-10 px at 512 px, 60 deg); a disc's 1-D spread has the
   standard deviation w / 4;
4. the image is multiplied, per colour channel, by 1 - m (1 - s), m the mask and s the
   shadowed over lit radiance of the ground: the sun's diffuse term removed, the sky
   light's and the renderer's residual light (RESIDUAL_LIGHT) kept (Lambertian ground, the
   lights of vision.terrain.field_lights).

The plane is the ground: on a raised surface (the cap, a stone) the rendered shadow would
fall shifted by its height / tan(elevation) towards the sun's azimuth.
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
_SUB = 2  # fillConvexPoly fractional bits: vertices at 1/4 cell
_SS = 4  # cells per pixel (each way) of the coverage grid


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
    edge_px: float  # [px] sigma of the soft edge (the penumbra)
    points_B: tuple  # [m] per solid, an (k, 3) array of points in B (module doc, step 1)

    @staticmethod
    def from_field(f, sun, *, shape: VehicleShape = VehicleShape(),
                   focal_px: float) -> "VehicleShadow | None":
        """The shadow of a realistic field ``f`` (vision.field.FieldConfig with shadows) under
        ``sun`` (vision.field.Sun; None: no sun, no shadow) for a camera of focal length
        ``focal_px``; None on a flat or unshadowed field."""
        if sun is None or not f.realistic or not f.shadows:
            return None
        d = np.asarray(sun.direction_W, float)
        sin_sun = -d[2]
        sun_rgb = f.sun_intensity * sin_sun * np.array(SUN_COLOR)
        sky_rgb = (f.sky_intensity * math.sin(math.radians(SKY_ELEVATION_DEG))
                   * np.array(SKY_COLOR))
        shade = (sky_rgb + RESIDUAL_LIGHT) / (sun_rgb + sky_rgb + RESIDUAL_LIGHT)
        edge = 0.25 * focal_px * SUN_DIAMETER_RAD / max(sin_sun, 0.05)
        points = tuple(_solid_points(X, s) for _, X, s, _, perceived in vehicle_solids(shape)
                       if perceived)
        return VehicleShadow(direction_W=tuple(d), shade_rgb=tuple(float(v) for v in shade),
                             edge_px=float(edge), points_B=points)

    def mask(self, X_WB, X_WC, K, width: int, height: int):
        """The shadow mask in the rendered (undistorted) image of the camera at ``X_WC``:
        (m, y0, x0), m a float32 array in [0, 1] covering rows y0.. and columns x0.. (the
        shadow's bounding box and its soft edge), or None when no shadow is in view."""
        import cv2

        d = np.asarray(self.direction_W)
        R_WB, p_WB = X_WB.rotation().matrix(), X_WB.translation()
        X_CW = X_WC.inverse()
        R_CW, p_CW = X_CW.rotation().matrix(), X_CW.translation()
        K = np.asarray(K, float)
        hulls = []
        for pts in self.points_B:
            p_W = pts @ R_WB.T + p_WB
            p_g = p_W - np.outer(p_W[:, 2] / d[2], d)  # step 2: along d onto z = 0
            p_C = p_g @ R_CW.T + p_CW
            if np.any(p_C[:, 2] <= 1e-3):
                continue  # behind the camera
            hulls.append((p_C @ K.T)[:, :2] / p_C[:, 2:3] + RENDER_PIXEL_OFFSET)
        if not hulls:
            return None
        uv = np.vstack(hulls)
        pad = int(math.ceil(3.0 * self.edge_px)) + 1
        x0 = max(0, int(math.floor(uv[:, 0].min())) - pad)
        x1 = min(width, int(math.ceil(uv[:, 0].max())) + pad + 1)
        y0 = max(0, int(math.floor(uv[:, 1].min())) - pad)
        y1 = min(height, int(math.ceil(uv[:, 1].max())) + pad + 1)
        if x1 <= x0 or y1 <= y0:
            return None
        # step 3: the hulls filled on a grid of _SS x _SS cells per pixel, averaged to the
        # pixel's covered fraction (the edge pixels get their share, not all or nothing)
        fine = np.zeros(((y1 - y0) * _SS, (x1 - x0) * _SS), np.uint8)
        scale = float(_SS << _SUB)
        for h in hulls:
            # pixel u spans [u - 1/2, u + 1/2): its cells' centres are at (u + 1/2) _SS - 1/2
            q = (h - [x0, y0] + 0.5) * scale - float(1 << _SUB) / 2
            cv2.fillConvexPoly(fine, cv2.convexHull(np.round(q).astype(np.int32)), 255,
                               lineType=cv2.LINE_8, shift=_SUB)
        m = cv2.resize(fine, (x1 - x0, y1 - y0), interpolation=cv2.INTER_AREA)
        m = m.astype(np.float32) * np.float32(1.0 / 255.0)
        if self.edge_px > 0.3:
            m = cv2.GaussianBlur(m, (0, 0), self.edge_px, borderType=cv2.BORDER_REPLICATE)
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
