"""The detector's shape gates on synthetic frames: the outline measures against their closed
forms, and through the camera model (point-sampled like the renderer, the field's gain,
noise, lens distortion and motion blur): discs of the cap's size at the mission's altitudes
and blur accepted; rectangles, squares, strips, rings and half-discs of the cap's blue and
about its area refused where the cap spans enough pixels to show its outline."""

import math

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
    # tilts of the field's |N(0, 15 deg)| up to 35 deg (2.3 sigma)
    rng = np.random.default_rng([3, int(10 * altitude)])
    d, blur = _view(altitude)
    for _ in range(12):
        tilt = min(abs(rng.normal(0.0, math.radians(15.0))), math.radians(35.0))
        out, uv = _frame(_shape("disc", d, rng, aspect=math.cos(tilt)), rng,
                         rng.uniform(0, blur), rng.uniform(0.45, 1.0))
        det = detect_capsule(out, K, FX.dist_array, expected_diameter_px=d)
        assert det is not None, f"cap {d:.1f} px at {altitude} m refused"
        # the centroid is where the disc was drawn (distortion moves it by < 1 px here)
        assert math.hypot(det.centroid_px[0] - uv[0], det.centroid_px[1] - uv[1]) < 2.0


# (kind, area / cap's, aspect, body altitude [m]): from 3 m down (the cap 6.4 px across or
# more) every plate of the cap's blue is refused
PLATES = (("box", 1.0, 12 / 7), ("box", 1.5, 12 / 7), ("box", 2.5, 12 / 7), ("box", 1.5, 3.0),
          ("box", 1.5, 1.0), ("ring", 1.3, 0.5), ("ring", 1.6, 0.65), ("half_disc", 1.5, 1.0),
          ("half_disc", 2.5, 1.0))
DECOYS = [(kind, ratio, aspect, altitude) for altitude in (0.5, 1.0, 2.0, 3.0)
          for kind, ratio, aspect in PLATES]


@pytest.mark.parametrize("kind, area_ratio, aspect, altitude", DECOYS)
def test_shapes_of_the_cap_s_colour_and_size_are_refused(kind, area_ratio, aspect, altitude):
    rng = np.random.default_rng([5, int(10 * altitude), int(10 * area_ratio)])
    d, blur = _view(altitude)
    for _ in range(6):
        out, _ = _frame(_shape(kind, d, rng, area_ratio=area_ratio, aspect=aspect), rng,
                        rng.uniform(0, blur), rng.uniform(0.45, 1.0))
        assert detect_capsule(out, K, FX.dist_array, expected_diameter_px=d) is None, \
            f"{kind} {area_ratio}x {aspect:.2f} taken for the cap at {altitude} m"


OFF = dict(soft_area_ratio_max=400.0, min_soft_roundness=0.0, soft_roundness_slack_px=0.0,
           max_cornerness=1.0, cornerness_slack_px=0.0, min_circularity=0.0,
           circularity_slack_px=0.0, min_solidity=0.0, solidity_slack_px=0.0)
ON = {"size": dict(soft_area_ratio_max=DetectionParams().soft_area_ratio_max),
      "roundness": {g: getattr(DetectionParams(), g)
                    for g in ("min_soft_roundness", "soft_roundness_slack_px")},
      "cornerness": {g: getattr(DetectionParams(), g)
                     for g in ("max_cornerness", "cornerness_slack_px")},
      "circularity": {g: getattr(DetectionParams(), g)
                      for g in ("min_circularity", "circularity_slack_px")},
      "solidity": {g: getattr(DetectionParams(), g)
                   for g in ("min_solidity", "solidity_slack_px")}}


@pytest.mark.parametrize("kind, area_ratio, aspect, gate, altitude", [
    ("disc", 1.5, 1.0, "size", 1.0), ("box", 1.0, 12 / 7, "roundness", 3.0),
    ("box", 1.0, 1.0, "cornerness", 2.0), ("box", 1.0, 1.0, "circularity", 1.0),
    ("ring", 1.0, 0.5, "solidity", 1.0)])
def test_each_gate_refuses_what_the_others_pass(kind, area_ratio, aspect, gate, altitude):
    # with every coverage gate off the plate is taken; the one gate on alone refuses it and
    # passes the cap's disc (the axis ratio gates blobs under 14 px: the cap 6.4 px at 3 m)
    d, _ = _view(altitude)
    rng = np.random.default_rng(8)
    plate, _ = _frame(_shape(kind, d, rng, area_ratio=area_ratio, aspect=aspect), rng, 0.0, 1.0)
    cap, _ = _frame(_shape("disc", d, rng), rng, 0.0, 1.0)
    off, one = DetectionParams(**OFF), DetectionParams(**{**OFF, **ON[gate]})
    assert detect_capsule(plate, K, params=off, expected_diameter_px=d) is not None
    assert detect_capsule(plate, K, params=one, expected_diameter_px=d) is None
    assert detect_capsule(cap, K, params=one, expected_diameter_px=d) is not None


def test_a_steeply_tilted_cap_passes_where_its_outline_is_resolved():
    # a disc tilted 50 deg (axis ratio 0.64) 23 px across: its isotropised outline is a disc;
    # 6.4 px across only the axis ratio tells it from a 12:7 rectangle, and refuses both
    rng = np.random.default_rng(10)
    for altitude, taken in ((1.0, True), (3.0, False)):
        d, _ = _view(altitude)
        out, _ = _frame(_shape("disc", d, rng, aspect=math.cos(math.radians(50.0))), rng, 0.0,
                        1.0)
        det = detect_capsule(out, K, FX.dist_array, expected_diameter_px=d)
        assert (det is not None) == taken, f"50 deg cap at {altitude} m"


def test_bad_shape_parameters_name_the_field_and_range():
    with pytest.raises(ValueError, match=r"DetectionParams\.min_circularity = 1\.5 is "
                                         r"outside \[0\.0, 1\.0\]"):
        DetectionParams(min_circularity=1.5)
    with pytest.raises(ValueError, match=r"DetectionParams\.soft_area_ratio_max = 0\.9 is "
                                         r"outside \(1\.0, 400\.0\]"):
        DetectionParams(soft_area_ratio_max=0.9)
