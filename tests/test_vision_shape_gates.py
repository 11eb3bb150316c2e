"""The detector's shape gates on synthetic frames: the outline measures against their closed
forms, and through the camera model (point-sampled like the renderer, the field's gain,
noise, lens distortion and motion blur): discs of the cap's size at the mission's altitudes
and blur accepted; rectangles, squares, strips, rings and half-discs of the cap's blue and
about its area refused where the cap spans enough pixels to show its outline."""

import math

import cv2
import numpy as np
import pytest

from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import (DetectionParams, detect_capsule,
                                         expected_cap_diameter_px, outline_measures)
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.optics import ImageEffects, apply_image_effects
from drake_quad.vision.terrain import ground_texture

K = camera_intrinsics(HandCameraConfig())
FX = ImageEffects.from_field(FieldConfig())
SOIL = ground_texture("soil", 512, seed=2)
CAP_BELOW_CAMERA = 0.11 + 0.12  # [m] camera below the body origin + the cap's height


def _shape(kind, d_px, rng, area_ratio=1.0, aspect=1.0):
    """Boolean mask of a shape whose area is area_ratio x that of a disc d_px across, at a
    random angle and sub-pixel offset, sampled at pixel centres (the renderer has no
    anti-aliasing)."""
    n = int(3 * d_px * math.sqrt(area_ratio)) + 12
    c = n / 2 + rng.uniform(-0.5, 0.5, 2)
    yy, xx = np.mgrid[0:n, 0:n].astype(float)
    a = rng.uniform(0.0, math.pi)
    x = (xx - c[0]) * math.cos(a) + (yy - c[1]) * math.sin(a)
    y = -(xx - c[0]) * math.sin(a) + (yy - c[1]) * math.cos(a)
    area = area_ratio * math.pi * d_px**2 / 4
    if kind == "disc":  # a cap tilted by acos(aspect) from the optical axis: an ellipse
        r = math.sqrt(area / (math.pi * aspect))
        return (x / r) ** 2 + (y / (aspect * r)) ** 2 <= 1.0
    if kind == "box":  # long side : short side = aspect
        s = math.sqrt(area / aspect)
        return (np.abs(x) <= aspect * s / 2) & (np.abs(y) <= s / 2)
    if kind == "ring":  # inner / outer radius = aspect
        r = math.sqrt(area / (math.pi * (1 - aspect**2)))
        rr = np.hypot(x, y)
        return (rr <= r) & (rr >= aspect * r)
    r = math.sqrt(2 * area / math.pi)  # half_disc
    return (np.hypot(x, y) <= r) & (y >= 0)


def _frame(mask, rng, blur_px, shade):
    img = SOIL.copy()
    n = mask.shape[0]
    v0, u0 = rng.integers(80, 512 - n - 80, 2)
    patch = img[v0:v0 + n, u0:u0 + n]
    patch[mask] = (0, 0, int(round(255 * shade)))
    a = rng.uniform(0, 2 * math.pi)
    out = apply_image_effects(img, FX, rng, K=K,
                              blur_px=(blur_px * math.cos(a), blur_px * math.sin(a)))
    return out, (u0 + n / 2, v0 + n / 2)


def _view(altitude):
    """(expected cap diameter [px], longest motion blur [px]) at a body altitude [m]: the
    campaign's 1 m/s over the 8 ms exposure, seen at the ground."""
    d = expected_cap_diameter_px(K, altitude - CAP_BELOW_CAMERA)
    return d, 1.0 * FX.exposure_time * K[0, 0] / (altitude - 0.11)


def _half_disc_circularity():
    """4 pi A / P^2 of a half-disc mapped to isotropic second moments: a half-ellipse with
    semi-axes 1 / sigma_x = 2 (along the diameter) and 1 / sigma_y (across), sigma_y^2 =
    1/4 - (4 / 3 pi)^2 for the unit half-disc; Ramanujan's perimeter for the curved half."""
    a, b = 1.0 / math.sqrt(0.25 - (4.0 / (3.0 * math.pi)) ** 2), 2.0
    h = ((a - b) / (a + b)) ** 2
    perimeter = 0.5 * math.pi * (a + b) * (1 + 3 * h / (10 + math.sqrt(4 - 3 * h))) + 2 * b
    return 4 * math.pi * (math.pi * a * b / 2) / perimeter**2


def test_outline_measures_match_their_closed_forms():
    def draw(kind, **kw):
        return _shape(kind, 120.0, np.random.default_rng(1), **kw).astype(np.uint8)
    for aspect in (1.0, 0.7, 0.45):  # a disc at any tilt (an ellipse): 1
        c, s = outline_measures(draw("disc", aspect=aspect))
        assert c == pytest.approx(1.0, abs=0.02) and s == pytest.approx(1.0, abs=0.01)
    for aspect in (1.0, 12 / 7, 3.0):  # any rectangle: a square, pi / 4
        c, s = outline_measures(draw("box", aspect=aspect))
        assert c == pytest.approx(math.pi / 4, abs=0.02)
        assert s == pytest.approx(1.0, abs=0.02)
    c, _ = outline_measures(draw("half_disc"))
    assert c == pytest.approx(_half_disc_circularity(), abs=0.02)
    _, s = outline_measures(draw("ring", aspect=0.6))  # 1 - (r_i / r_o)^2
    assert s == pytest.approx(1 - 0.6**2, abs=0.02)


@pytest.mark.parametrize("altitude", [0.5, 1.0, 2.0, 3.0, 5.0])
def test_discs_of_the_cap_pass_at_the_mission_s_sizes_and_blur(altitude):
    rng = np.random.default_rng([3, int(10 * altitude)])
    d, blur = _view(altitude)
    for _ in range(12):
        tilt = min(abs(rng.normal(0.0, math.radians(20.0))), math.radians(55.0))
        out, uv = _frame(_shape("disc", d, rng, aspect=math.cos(tilt)), rng,
                         rng.uniform(0, blur), rng.uniform(0.45, 1.0))
        det = detect_capsule(out, K, FX.dist_array, expected_diameter_px=d)
        assert det is not None, f"cap {d:.1f} px at {altitude} m refused"
        # the centroid is where the disc was drawn (distortion moves it by < 1 px here)
        assert math.hypot(det.centroid_px[0] - uv[0], det.centroid_px[1] - uv[1]) < 2.0


# (kind, area / cap's, aspect, body altitude [m]): where the cap spans 14 px or more (from
# 1.5 m down); a square's outline (circularity 0.79) is told from a disc's from 1 m down (23 px)
DECOYS = [(kind, ratio, aspect, altitude) for altitude in (0.5, 1.0, 1.5)
          for kind, ratio, aspect in (("box", 1.0, 12 / 7), ("box", 1.5, 12 / 7),
                                      ("box", 2.5, 12 / 7), ("box", 1.5, 3.0),
                                      ("ring", 1.3, 0.5), ("ring", 1.6, 0.65),
                                      ("half_disc", 1.5, 1.0), ("half_disc", 2.5, 1.0))]
DECOYS += [("box", 1.5, 1.0, 0.5), ("box", 1.0, 1.0, 1.0), ("box", 1.5, 1.0, 1.0)]


@pytest.mark.parametrize("kind, area_ratio, aspect, altitude", DECOYS)
def test_shapes_of_the_cap_s_colour_and_size_are_refused(kind, area_ratio, aspect, altitude):
    rng = np.random.default_rng([5, int(10 * altitude), int(10 * area_ratio)])
    d, blur = _view(altitude)
    for _ in range(6):
        out, _ = _frame(_shape(kind, d, rng, area_ratio=area_ratio, aspect=aspect), rng,
                        rng.uniform(0, blur), rng.uniform(0.45, 1.0))
        assert detect_capsule(out, K, FX.dist_array, expected_diameter_px=d) is None, \
            f"{kind} {area_ratio}x {aspect:.2f} taken for the cap at {altitude} m"


def test_the_gates_are_what_refuses_them():
    # the 12:7 rectangle at 1.5x the cap's area passes the axis-ratio gate (0.58 > 0.45) and
    # the size gate; only the outline gates refuse it, and a ring only the solidity gate
    rng = np.random.default_rng(8)
    d, _ = _view(0.75)
    off = DetectionParams(min_circularity=0.0, min_solidity=0.0)
    for kind, ratio, aspect, gate in (("box", 1.5, 12 / 7, "min_circularity"),
                                      ("ring", 1.3, 0.5, "min_solidity")):
        out, _ = _frame(_shape(kind, d, rng, area_ratio=ratio, aspect=aspect), rng, 0.0, 1.0)
        assert detect_capsule(out, K, params=off, expected_diameter_px=d) is not None
        one = DetectionParams(**{gate: getattr(DetectionParams(), gate),
                                 **{g: 0.0 for g in ("min_circularity", "min_solidity")
                                    if g != gate}})
        assert detect_capsule(out, K, params=one, expected_diameter_px=d) is None


def test_small_blobs_skip_the_outline_gates():
    # below shape_min_diameter_px an outline has too few pixels to tell a disc from a box
    rng = np.random.default_rng(9)
    box = _shape("box", 6.0, rng, area_ratio=1.0, aspect=12 / 7).astype(np.uint8)
    c, _ = outline_measures(box)
    assert math.sqrt(4 * box.sum() / math.pi) < DetectionParams().shape_min_diameter_px
    img = SOIL.copy()
    img[200:200 + box.shape[0], 300:300 + box.shape[1]][box > 0] = (0, 0, 255)
    assert detect_capsule(img, K, expected_diameter_px=6.0) is not None
    assert cv2.countNonZero(box) > 0 and c < 1.0


def test_bad_shape_parameters_name_the_field_and_range():
    with pytest.raises(ValueError, match=r"DetectionParams\.min_circularity = 1\.5 is "
                                         r"outside \[0\.0, 1\.0\]"):
        DetectionParams(min_circularity=1.5)
    with pytest.raises(ValueError, match=r"DetectionParams\.shape_min_diameter_px = 1\.0 is "
                                         r"outside \[3\.0, 1000\.0\] px"):
        DetectionParams(shape_min_diameter_px=1.0)
