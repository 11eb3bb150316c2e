"""The camera's image effects against closed forms: noise statistics, exposure gain, the
motion-blur kernel and its correlation (scipy as the independent model), reproducibility."""

import math

import numpy as np
import pytest
from scipy import ndimage, stats

from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
from drake_quad.vision.optics import (_DFT_KERNEL_AREA, ImageEffects, _line_kernel,
                                      _standard_normal, apply_image_effects)

K = camera_intrinsics(HandCameraConfig())


def test_standard_normal_draws_are_gaussian_independent_and_reproducible():
    n = 1_000_001  # odd: the last Box-Muller pair is cut
    z = _standard_normal(np.random.default_rng(3), np.empty(n, np.float32)).astype(float)
    assert z.shape == (n,) and np.all(np.isfinite(z))
    se = 1.0 / math.sqrt(n)
    assert abs(z.mean()) < 5 * se
    assert z.var() == pytest.approx(1.0, abs=5 * math.sqrt(2.0) * se)
    assert stats.kurtosis(z, fisher=False) == pytest.approx(3.0, abs=5 * math.sqrt(24.0) * se)
    for a in (1.0, 2.0, 3.0):  # tail fractions of the normal law
        p = 2.0 * stats.norm.sf(a)
        assert np.mean(np.abs(z) > a) == pytest.approx(p, abs=5 * math.sqrt(p * (1 - p) * se**2))
    # the cos and sin halves come from the same uniforms: uncorrelated and independent
    h = (n + 1) // 2
    c, s = z[:h - 1], z[h:]
    assert abs(np.corrcoef(c, s)[0, 1]) < 5 / math.sqrt(h)
    assert abs(np.corrcoef(c**2, s**2)[0, 1]) < 5 / math.sqrt(h)
    assert abs(np.corrcoef(z[:-1], z[1:])[0, 1]) < 5 * se
    again = _standard_normal(np.random.default_rng(3), np.empty(n, np.float32))
    assert np.array_equal(again, z.astype(np.float32))
    assert not np.array_equal(_standard_normal(np.random.default_rng(4), again), z)


def _grey_levels(levels, rows=512, cols=64):
    return np.concatenate([np.full((rows, cols, 3), v, np.uint8) for v in levels], axis=1)


def test_noise_variance_follows_read_and_shot_noise_at_every_level():
    levels = (20, 60, 100, 140, 170, 200)
    read, shot = 2.0, 0.4
    fx = ImageEffects(read_noise=read, shot_noise=shot)
    out = apply_image_effects(_grey_levels(levels), fx, np.random.default_rng(7), K=K)
    for j, level in enumerate(levels):
        block = out[:, 64 * j:64 * (j + 1)].astype(float).ravel()
        var = read**2 + shot**2 * level + 1.0 / 12.0  # + the rounding to integers
        se = var * math.sqrt(2.0 / block.size)
        assert block.mean() == pytest.approx(level, abs=5 * math.sqrt(var / block.size))
        assert block.var() == pytest.approx(var, abs=5 * se)


def test_noise_histogram_is_the_rounded_gaussian_of_the_sensor_model():
    img = np.full((512, 512, 3), 100, np.uint8)
    fx = ImageEffects(exposure_gain=(1.5, 1.5), read_noise=2.0, shot_noise=0.5)
    out = apply_image_effects(img, fx, np.random.default_rng(11), K=K).ravel()
    s = 150.0
    sigma = math.sqrt(2.0**2 + 0.5**2 * s)
    k = np.arange(256)
    p = stats.norm.cdf((k + 0.5 - s) / sigma) - stats.norm.cdf((k - 0.5 - s) / sigma)
    expected = p / p.sum() * out.size
    observed = np.bincount(out, minlength=256).astype(float)
    keep = expected >= 20  # bins far in the tails merged into one
    obs = np.append(observed[keep], observed[~keep].sum())
    exp = np.append(expected[keep], expected[~keep].sum())
    chi2 = float(((obs - exp) ** 2 / exp).sum())
    assert chi2 < stats.chi2.ppf(1 - 1e-4, obs.size - 1), chi2
    # neighbouring pixels and channels carry independent noise
    e = out.reshape(512, 512, 3).astype(float) - s
    for a, b in ((e[:, :-1], e[:, 1:]), (e[:-1], e[1:]), (e[..., 0], e[..., 1])):
        assert abs(np.corrcoef(a.ravel(), b.ravel())[0, 1]) < 0.01


def test_the_exposure_gain_is_the_rng_s_first_uniform_draw_and_replays():
    img = np.full((128, 128, 3), 120, np.uint8)
    fx = ImageEffects(exposure_gain=(0.75, 1.35), read_noise=2.0, shot_noise=0.4)
    for seed in range(5):
        gain = np.random.default_rng(seed).uniform(0.75, 1.35)
        out = apply_image_effects(img, fx, np.random.default_rng(seed), K=K).astype(float)
        sigma = math.sqrt(4.0 + 0.16 * 120 * gain)
        assert out.mean() == pytest.approx(120 * gain, abs=5 * sigma / 128 / math.sqrt(3))
        again = apply_image_effects(img, fx, np.random.default_rng(seed), K=K)
        assert np.array_equal(again, out.astype(np.uint8))
    rng = np.random.default_rng(0)
    first, second = (apply_image_effects(img, fx, rng, K=K) for _ in range(2))
    assert not np.array_equal(first, second)  # the generator advances


@pytest.mark.parametrize("du, dv", [(3.0, 0.0), (0.0, -2.2), (1.7, 1.1), (14.0, -9.0),
                                    (-30.0, 4.0)])
def test_line_kernel_sums_to_one_centred_along_the_motion(du, dv):
    k = _line_kernel(du, dv).astype(float)
    n = k.shape[0]
    length = math.hypot(du, dv)
    assert n == 2 * math.ceil(length) + 1 and np.all(k >= 0)
    assert k.sum() == pytest.approx(1.0, abs=1e-6)
    y, x = np.mgrid[0:n, 0:n] - n // 2
    assert (k * x).sum() == pytest.approx(0.0, abs=1e-5)  # bilinear splats keep the centroid
    assert (k * y).sum() == pytest.approx(0.0, abs=1e-5)
    t = np.array([du, dv]) / length  # along and across the motion
    along = (k * (x * t[0] + y * t[1]) ** 2).sum()
    across = (k * (-x * t[1] + y * t[0]) ** 2).sum()
    steps = max(2, math.ceil(4 * length))
    segment = length**2 * (steps + 1) / (12.0 * (steps - 1))  # evenly spaced points
    assert segment <= along <= segment + 0.5  # + the splat's spread, <= 1/4 per axis
    assert across <= 0.5


@pytest.mark.parametrize("du, dv", [(2.5, 1.0), (9.0, 7.0), (-40.0, 25.0)])
def test_motion_blur_is_the_kernel_s_correlation_with_replicated_borders(du, dv):
    n = _line_kernel(du, dv).shape[0]
    assert (n * n < _DFT_KERNEL_AREA) == (du == 2.5)  # a direct and two shifted-sum cases
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (96, 128, 3), dtype=np.uint8)
    img[40:50, 60:70] = 255  # a bright block near the centre
    out = apply_image_effects(img, ImageEffects(), rng, K=K, blur_px=(du, dv))
    k = _line_kernel(du, dv).astype(float)
    ref = np.stack([ndimage.correlate(img[..., c].astype(float), k, mode="nearest")
                    for c in range(3)], axis=2)
    assert np.abs(out - ref).max() <= 0.5 + 1e-3  # rounding only
    # a point's energy (the kernel sums to 1) spreads along the motion
    dot = np.zeros((160, 160, 3), np.uint8)
    dot[80, 80] = 255
    lit = apply_image_effects(dot, ImageEffects(), rng, K=K, blur_px=(du, dv))
    assert lit[..., 0].astype(float).sum() == pytest.approx(
        255.0, abs=0.5 * np.count_nonzero(k))  # each lit pixel rounded by <= 0.5
    ys, xs = np.nonzero(lit[..., 0])
    scale = min(1.0, 64.0 / math.hypot(du, dv))  # MAX_BLUR_PX clips the longest streak
    for x, y in zip(xs, ys):  # every lit pixel lies within a pixel of the segment
        p = np.array([x - 80.0, y - 80.0])
        d = scale * np.array([du, dv])
        s = np.clip(p @ d / (d @ d), -0.5, 0.5)
        assert np.hypot(*(p - s * d)) <= 1.5
