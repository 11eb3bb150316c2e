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

How it is computed (the same model; ~5 ms of CPU per 512x512 frame, bench row "vision:
apply_image_effects, realistic field"): the alpha channel is dropped in uint8 and the gain
is applied in the float32 conversion (blur and distortion are linear, so the gain commutes
with both; the clip at 255 comes after them); a blur kernel of OpenCV's DFT size is
correlated as a sum of shifted images, one per nonzero tap; the Gaussian draws are
Box-Muller on the rng's float32 uniforms (``_standard_normal``: the whole pass takes 5.4 ms
of CPU per frame with it, 11.9 ms with numpy's ``standard_normal(dtype=float32)``); the
noise pass runs band by band of rows (cache-sized), and signal + noise is rounded (half to
even) and saturated in one OpenCV pass; work arrays are reused per thread. The rng gives
the gain (first) and then the noise, so a replay reproduces the image.
"""

from __future__ import annotations

import dataclasses
import math
import threading

import numpy as np

from drake_quad.vision.field import FieldConfig
from drake_quad.vision.projection import pixel_to_ground, world_to_pixel
from drake_quad.vision.scene import X_WB_from_state
from drake_quad.vision.vehicle_shadow import VehicleShadow, apply_shadow

_MAP_CACHE: dict = {}
_SCRATCH = threading.local()  # per-thread work arrays, reused from frame to frame


def _scratch(name: str, shape, dtype=np.float32) -> np.ndarray:
    """This thread's work array ``name`` of that shape (contents undefined): a camera's
    frames all have one size, so no frame pays for fresh pages of memory."""
    bufs = getattr(_SCRATCH, "bufs", None)
    if bufs is None:
        bufs = _SCRATCH.bufs = {}
    key = (name, tuple(shape), np.dtype(dtype).str)
    a = bufs.get(key)
    if a is None:
        if len(bufs) > 24:
            bufs.clear()
        a = bufs[key] = np.empty(shape, dtype)
    return a


@dataclasses.dataclass(frozen=True)
class ImageEffects:
    """Camera effects of a field (``from_field``); ranges are drawn per image."""

    exposure_gain: tuple[float, float] = (1.0, 1.0)  # [-] min, max
    read_noise: float = 0.0  # [DN]
    shot_noise: float = 0.0  # [DN^0.5]
    exposure_time: float = 0.0  # [s]
    dist: tuple[float, ...] | None = None  # OpenCV k1, k2, p1, p2, k3 (None: ideal lens)
    # the vehicle's shadow drawn on the frame (a renderer without the vehicle's solids)
    vehicle_shadow: VehicleShadow | None = None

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
    """The blur kernel of a motion (du, dv) [px]: ceil(4 |d|) (at least 2) points evenly
    spaced on the segment from -d/2 to +d/2 about the centre of an n x n grid, n = 2
    ceil(|d|) + 1, each splatted bilinearly onto its 4 neighbouring cells; sum 1 (float32)."""
    length = math.hypot(du, dv)
    n = int(math.ceil(length)) * 2 + 1
    c = n // 2
    s = np.linspace(-0.5, 0.5, max(2, int(math.ceil(length * 4))))
    x, y = c + s * du, c + s * dv
    x0, y0 = np.floor(x), np.floor(y)
    fx, fy = x - x0, y - y0
    xx = np.concatenate([x0, x0 + 1, x0, x0 + 1]).astype(int)
    yy = np.concatenate([y0, y0, y0 + 1, y0 + 1]).astype(int)
    w = np.concatenate([(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy])
    inside = (xx >= 0) & (xx < n) & (yy >= 0) & (yy < n)
    k = np.zeros((n, n))
    np.add.at(k, (yy[inside], xx[inside]), w[inside])
    return (k / k.sum()).astype(np.float32)


# OpenCV's filter2D correlates float32 images directly below this kernel area and through a
# DFT of the whole image above it (13-15 ms of CPU for a 512x512 RGB frame, against 0.3-0.9
# ms direct for a kernel up to 11 x 11).
_DFT_KERNEL_AREA = 130


def _motion_blur(img, kernel, dst):
    """``cv2.filter2D(img, -1, kernel, borderType=BORDER_REPLICATE)`` (a correlation about the
    kernel's centre) of a float32 image into ``dst``. A kernel of _DFT_KERNEL_AREA or more
    (a blur of 6 px or longer) is a line of a few dozen nonzero taps: the sum over those taps
    of the replicate-padded image shifted by each, times its weight (float32 rounding aside,
    the same correlation; 2.4-6.4 ms for 6-20 px where the DFT takes 14)."""
    import cv2

    n = kernel.shape[0]
    if n * n < _DFT_KERNEL_AREA:
        return cv2.filter2D(img, -1, kernel, dst=dst, borderType=cv2.BORDER_REPLICATE)
    h, w = img.shape[:2]
    c = n // 2
    pad = cv2.copyMakeBorder(img, c, c, c, c, cv2.BORDER_REPLICATE)
    dst[...] = 0.0
    for y, x in zip(*np.nonzero(kernel)):  # dst(v, u) += k(y, x) pad(v + y, u + x)
        cv2.scaleAdd(pad[y:y + h, x:x + w], float(kernel[y, x]), dst, dst=dst)
    return dst


def _standard_normal(rng: np.random.Generator, out: np.ndarray) -> np.ndarray:
    """Fills the contiguous float32 array ``out`` with standard normal draws and returns it:
    Box-Muller on rng's float32 uniforms in OpenCV's vectorised log, sqrt and polarToCart,
    z = sqrt(-2 ln(1 - u1)) (cos, sin)(2 pi u2) (the cosines fill the first half of ``out``,
    the sines the second). 1 - u1 lies in (0, 1] in steps of 2^-24, so |z| <= 5.77
    (P(|z| > 5.77) = 8e-9)."""
    import cv2

    flat = out.reshape(-1)
    n = flat.size
    h = (n + 1) // 2
    u = _scratch("uniform", (2 * h,))
    rng.random(dtype=np.float32, out=u)
    r, a = u[:h], u[h:]
    np.subtract(np.float32(1.0), r, out=r)
    cv2.log(r, r)
    r *= np.float32(-2.0)
    cv2.sqrt(r, r)
    a *= np.float32(2.0 * math.pi)
    z = flat if n == 2 * h else _scratch("normal", (2 * h,))
    cv2.polarToCart(r, a, z[:h], z[h:])
    if z is not flat:  # an odd count: the last sine is not used
        flat[...] = z[:n]
    return out


# [px] rows per band of the noise pass: a 512 px band's float32 arrays (0.4 MB each) stay in
# the core's cache from the clip to the rounding.
_BAND_ROWS = 64


def apply_image_effects(image_rgb, effects: ImageEffects, rng: np.random.Generator, *, K,
                        blur_px=(0.0, 0.0), shadow=None) -> np.ndarray:
    """A new (H, W, 3) RGB uint8 image: motion blur, distortion, exposure, noise (see above).

    ``shadow``: the vehicle's shadow mask in the rendered image
    (``effects.vehicle_shadow.mask(...)``; None: none), darkened into the scene first (it
    is part of the light the lens gathers: blurred and distorted with it).

    rng draws the exposure gain (one uniform, if the range is not a point), then the noise
    (``_standard_normal``, band after band of _BAND_ROWS rows): the same rng state gives the
    same image."""
    import cv2

    img = np.asarray(image_rgb)
    if img.ndim != 3 or img.shape[2] not in (3, 4) or img.dtype != np.uint8:
        raise ValueError(f"image_rgb must be (H, W, 3|4) uint8, got {img.shape} {img.dtype}")
    lo, hi = effects.exposure_gain
    gain = float(rng.uniform(lo, hi)) if hi > lo else float(lo)
    shape = img.shape[:2] + (3,)
    rgb = img
    if img.shape[2] == 4:
        rgb = cv2.cvtColor(img, cv2.COLOR_RGBA2RGB, dst=_scratch("rgb", shape, np.uint8))
    # the exposure gain first: blur and distortion are linear, so it commutes with both
    out = np.multiply(rgb, np.float32(gain), out=_scratch("a", shape), dtype=np.float32)
    if shadow is not None and effects.vehicle_shadow is not None:
        apply_shadow(out, shadow, effects.vehicle_shadow.shade_rgb)
    du, dv = float(blur_px[0]), float(blur_px[1])
    length = math.hypot(du, dv)
    if not math.isfinite(length):
        du = dv = length = 0.0  # a degenerate state (camera at the horizon): no blur model
    if length > MAX_BLUR_PX:  # a tumbling vehicle: the frame is a smear either way
        du, dv = du * MAX_BLUR_PX / length, dv * MAX_BLUR_PX / length
    if length >= 0.5:
        out = _motion_blur(out, _line_kernel(du, dv), _scratch("b", shape))
    if effects.dist is not None and any(abs(c) > 0 for c in effects.dist):
        mx, my = _distortion_maps(K, effects.dist, shape[1], shape[0])
        out = cv2.remap(out, mx, my, cv2.INTER_LINEAR, dst=_scratch("c", shape),
                        borderMode=cv2.BORDER_REPLICATE)
    noisy = effects.read_noise > 0 or effects.shot_noise > 0
    result = np.empty(shape, np.uint8)
    for y0 in range(0, shape[0], _BAND_ROWS):  # band after band: clip, noise, rounding
        y1 = min(shape[0], y0 + _BAND_ROWS)
        band = np.clip(out[y0:y1], 0.0, 255.0, out=out[y0:y1])
        if not noisy:
            cv2.convertScaleAbs(band, dst=result[y0:y1])  # rounded (half to even)
            continue
        sigma = cv2.addWeighted(band, effects.shot_noise**2, band, 0.0, effects.read_noise**2,
                                dst=_scratch("sigma", band.shape))
        cv2.sqrt(sigma, sigma)
        sigma *= _standard_normal(rng, _scratch("normal_band", band.shape))
        # signal + noise, rounded (half to even) and saturated to [0, 255] in one pass
        cv2.addWeighted(band, 1.0, sigma, 1.0, 0.0, dst=result[y0:y1], dtype=cv2.CV_8U)
    return result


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
