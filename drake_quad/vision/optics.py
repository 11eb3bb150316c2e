"""What a real camera adds to the rendered (ideal pinhole, noiseless) image.

``apply_image_effects`` takes a rendered RGB uint8 image and returns a new one with, in the
order light passes through a camera:

1. motion blur: the image moves by ``blur_px`` (u, v) during the exposure (a line kernel);
   ``image_motion_px`` computes it from the vehicle's velocity and rates and the exposure
   time by projecting the ground point under the image centre at both ends of the exposure;
2. lens distortion of the calibration model (OpenCV k1, k2, p1, p2, k3; thesis 5.4.2.1):
   each output (distorted) pixel samples the rendered image at its undistorted position;
3. exposure: a gain on the digital numbers, clipped at 255 (overexposed highlights);
4. noise: Gaussian with sigma^2 = read^2 + shot^2 x signal (DN), then rounded to uint8.

The input image is never modified. OpenCV is imported inside the functions.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.vision.field import FieldConfig
from drake_quad.vision.projection import pixel_to_ground, world_to_pixel
from drake_quad.vision.scene import X_WB_from_state

_MAP_CACHE: dict = {}


@dataclasses.dataclass(frozen=True)
class ImageEffects:
    """Camera effects of a field (``from_field``); ranges are drawn per image."""

    exposure_gain: tuple[float, float] = (1.0, 1.0)  # [-] min, max
    read_noise: float = 0.0  # [DN]
    shot_noise: float = 0.0  # [DN^0.5]
    exposure_time: float = 0.0  # [s]
    dist: tuple[float, ...] | None = None  # OpenCV k1, k2, p1, p2, k3 (None: ideal lens)

    @staticmethod
    def from_field(f: FieldConfig) -> "ImageEffects | None":
        if not f.realistic:
            return None
        return ImageEffects(exposure_gain=tuple(f.exposure_gain), read_noise=f.read_noise,
                            shot_noise=f.shot_noise, exposure_time=f.exposure_time,
                            dist=tuple(f.lens_distortion))

    @property
    def dist_array(self):
        return None if self.dist is None else np.asarray(self.dist, float)


def _distortion_maps(K, dist, width, height):
    """For each distorted output pixel, its undistorted (rendered) position: (map_x, map_y)."""
    import cv2

    key = (np.asarray(K, float).tobytes(), tuple(dist), width, height)
    maps = _MAP_CACHE.get(key)
    if maps is None:
        u, v = np.meshgrid(np.arange(width, dtype=np.float64),
                           np.arange(height, dtype=np.float64))
        pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
        und = cv2.undistortPoints(pts, np.asarray(K, float), np.asarray(dist, float),
                                  P=np.asarray(K, float)).reshape(height, width, 2)
        maps = (und[..., 0].astype(np.float32), und[..., 1].astype(np.float32))
        if len(_MAP_CACHE) > 8:
            _MAP_CACHE.clear()
        _MAP_CACHE[key] = maps
    return maps


# [px] longest motion blur applied. Flight gives < 20 px (5 m/s at 1 m, or 3 rad/s, over the
# 8 ms exposure); a tumble with the camera near the horizon gave 61000 px (a 56 GiB kernel).
MAX_BLUR_PX = 64.0


def _line_kernel(du: float, dv: float):
    length = math.hypot(du, dv)
    n = int(math.ceil(length)) * 2 + 1
    k = np.zeros((n, n), np.float32)
    c = n // 2
    steps = max(2, int(math.ceil(length * 4)))
    for s in np.linspace(-0.5, 0.5, steps):
        x, y = c + s * du, c + s * dv
        x0, y0 = int(math.floor(x)), int(math.floor(y))
        fx, fy = x - x0, y - y0
        for xx, yy, w in ((x0, y0, (1 - fx) * (1 - fy)), (x0 + 1, y0, fx * (1 - fy)),
                          (x0, y0 + 1, (1 - fx) * fy), (x0 + 1, y0 + 1, fx * fy)):
            if 0 <= xx < n and 0 <= yy < n:
                k[yy, xx] += w
    return k / k.sum()


def apply_image_effects(image_rgb, effects: ImageEffects, rng: np.random.Generator, *, K,
                        blur_px=(0.0, 0.0)) -> np.ndarray:
    """A new (H, W, 3) RGB uint8 image: motion blur, distortion, exposure, noise (see above)."""
    import cv2

    img = np.asarray(image_rgb)
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.dtype != np.uint8:
        raise ValueError(f"image_rgb must be (H, W, 3|4) uint8, got {img.shape} {img.dtype}")
    out = np.ascontiguousarray(img[:, :, :3], dtype=np.float32)  # a copy
    du, dv = float(blur_px[0]), float(blur_px[1])
    length = math.hypot(du, dv)
    if not math.isfinite(length):
        du = dv = length = 0.0  # a degenerate state (camera at the horizon): no blur model
    if length > MAX_BLUR_PX:  # a tumbling vehicle: the frame is a smear either way
        du, dv = du * MAX_BLUR_PX / length, dv * MAX_BLUR_PX / length
    if length >= 0.5:
        out = cv2.filter2D(out, -1, _line_kernel(du, dv), borderType=cv2.BORDER_REPLICATE)
    if effects.dist is not None and any(abs(c) > 0 for c in effects.dist):
        mx, my = _distortion_maps(K, effects.dist, out.shape[1], out.shape[0])
        out = cv2.remap(out, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
    lo, hi = effects.exposure_gain
    gain = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    out *= gain
    np.clip(out, 0.0, 255.0, out=out)
    if effects.read_noise > 0 or effects.shot_noise > 0:
        sigma = np.sqrt(effects.read_noise**2 + effects.shot_noise**2 * out)
        out += sigma * rng.standard_normal(out.shape, dtype=np.float32)
    return np.clip(out + 0.5, 0.0, 255.0).astype(np.uint8)


def image_motion_px(state, X_BC, K, exposure_time: float, *, ground_height: float = 0.0):
    """Image displacement (du, dv) [px] of the ground under the image centre during the
    exposure, from the 12-state's velocities and Euler rates (thesis 3.4 order)."""
    if exposure_time <= 0.0:
        return (0.0, 0.0)
    s = np.asarray(state, float).reshape(-1)
    K = np.asarray(K, float)
    c = (K[0, 2], K[1, 2])
    X0 = X_WB_from_state(s) @ X_BC
    try:
        p_W = pixel_to_ground(c, X0, K, plane_height=ground_height)
    except ValueError:
        return (0.0, 0.0)
    s1 = s.copy()
    for i in (0, 2, 4, 6, 8, 10):  # positions/angles advance with their rates
        s1[i] += s[i + 1] * exposure_time
    X1 = X_WB_from_state(s1) @ X_BC
    try:
        uv1 = world_to_pixel(p_W, X1, K)
    except ValueError:
        return (0.0, 0.0)
    return (float(uv1[0] - c[0]), float(uv1[1] - c[1]))


__all__ = ["ImageEffects", "apply_image_effects", "image_motion_px"]
