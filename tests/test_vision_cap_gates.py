"""The cap-coverage measures (drake_quad.vision.cap_gates) against their closed forms, on
shapes sampled at pixel centres (as the renderer does) on the field's soil, through the
camera's motion blur (a line kernel: it moves light, it keeps its sum)."""

import math

import numpy as np
import pytest

from drake_quad.vision.cap_gates import (blue_coverage, coverage_moments, coverage_outline,
                                         upsample_factor)
from drake_quad.vision.capsule_geometry import CAPSULE_BODY_RGB
from drake_quad.vision.optics import _line_kernel, _motion_blur
from drake_quad.vision.terrain import ground_texture

SOIL = ground_texture("soil", 128, seed=4)[:96, :96].astype(np.float32)
C = 48.0  # [px] where the shapes are drawn


def _mask(kind, d_px, rng, area_ratio=1.0, aspect=1.0, n=96):
    """Boolean mask of a shape of area_ratio x a disc d_px across, random angle and sub-pixel
    offset about C, sampled at pixel centres."""
    c = C + rng.uniform(-0.5, 0.5, 2)
    yy, xx = np.mgrid[0:n, 0:n].astype(float)
    a = rng.uniform(0.0, math.pi)
    x = (xx - c[0]) * math.cos(a) + (yy - c[1]) * math.sin(a)
    y = -(xx - c[0]) * math.sin(a) + (yy - c[1]) * math.cos(a)
    area = area_ratio * math.pi * d_px**2 / 4
    if kind == "disc":
        r = math.sqrt(area / math.pi)
        return np.hypot(x, y) <= r
    if kind == "box":
        s = math.sqrt(area / aspect)
        return (np.abs(x) <= aspect * s / 2) & (np.abs(y) <= s / 2)
    r = math.sqrt(area / (math.pi * (1 - aspect**2)))  # ring
    return (np.hypot(x, y) <= r) & (np.hypot(x, y) >= aspect * r)


def _image(mask, rng, blur_px=0.0, shade=1.0, body=None):
    """The soil with the mask in the cap's blue (shade x 255), optionally the capsule's grey
    body and its shadow beside it (``body``: a mask), then a motion blur of blur_px."""
    img = SOIL.copy()
    if body is not None:
        img[body] = 255.0 * np.asarray(CAPSULE_BODY_RGB) * rng.uniform(0.3, 1.0)
    img[mask] = (0.0, 0.0, 255.0 * shade)
    if blur_px >= 0.5:
        a = rng.uniform(0, 2 * math.pi)
        img = _motion_blur(img, _line_kernel(blur_px * math.cos(a), blur_px * math.sin(a)),
                           np.empty_like(img))
    return np.clip(img, 0, 255).astype(np.uint8)


def _coverage(img):
    blue = (img[..., 2].astype(int) - img[..., :2].astype(int).sum(axis=2) > 40)
    return blue_coverage(img, blue.astype(np.uint8))


@pytest.mark.parametrize("d_px", [4.0, 6.0, 10.0, 23.0])
@pytest.mark.parametrize("kind, aspect", [("disc", 1.0), ("box", 12 / 7), ("box", 1.0)])
def test_coverage_area_is_the_shape_s_pixel_count_through_blur_and_shade(d_px, kind, aspect):
    # a blur moves the cap's light between pixels and keeps its sum; the cap in shade (0.5)
    # hides the soil's red and green all the same. Rim pixels covered less than ~ 15 % fail
    # the blue-excess term (the grey floor B / (R + G) = 0.55 over the soil's ~ 0.32), so the
    # sum reads up to 16 % low at 4 px (a perimeter effect: 10 % at 6 px, 5 % at 23 px)
    rng = np.random.default_rng([1, int(d_px), int(10 * aspect)])
    for blur, shade in ((0.0, 1.0), (1.5, 1.0), (1.0, 0.5)):
        m = _mask(kind, d_px, rng, aspect=aspect)
        area, _, _ = coverage_moments(_coverage(_image(m, rng, blur, shade)))
        assert m.sum() * (1.0 - 0.65 / math.sqrt(m.sum())) <= area <= 1.03 * m.sum() + 0.5


def test_the_capsule_s_body_and_shadow_are_not_cap():
    # a grey (0.55, 0.55, 0.57) body and a dark shadow beside a 6 px cap add < 10 % of its
    # area: the body fails the blue excess, the shadow both terms' minimum
    rng = np.random.default_rng(2)
    for _ in range(8):
        m = _mask("disc", 6.0, rng)
        yy, xx = np.mgrid[0:96, 0:96]
        body = (np.abs(yy - C) <= 3) & (xx > C) & (xx < C + 10) & ~m
        area, _, _ = coverage_moments(_coverage(_image(m, rng, 0.8, 1.0, body=body)))
        assert area == pytest.approx(m.sum(), rel=0.1)


@pytest.mark.parametrize("d_px, tol", [(10.0, 0.06), (23.0, 0.03)])
def test_roundness_is_the_side_ratio_of_a_rectangle_and_one_for_a_disc(d_px, tol):
    # the second moments of a rectangle are L^2 / 12 along each side: axis ratio 7 / 12
    rng = np.random.default_rng(3)
    _, r_box, _ = coverage_moments(_coverage(_image(_mask("box", d_px, rng, aspect=12 / 7),
                                                    rng)))
    _, r_disc, _ = coverage_moments(_coverage(_image(_mask("disc", d_px, rng), rng)))
    assert r_box == pytest.approx(7 / 12, abs=tol)
    assert r_disc == pytest.approx(1.0, abs=tol)


@pytest.mark.parametrize("d_px, tol", [(10.0, 0.1), (23.0, 0.04)])
def test_cornerness_is_three_sevenths_for_a_rectangle_and_zero_for_an_ellipse(d_px, tol):
    # the isotropising map turns any rectangle into a square (3/7) and any ellipse, i.e. the
    # cap at any tilt, into a disc (0); the pixel grid's staircase is the rest
    rng = np.random.default_rng(5)
    for aspect in (1.0, 12 / 7, 3.0):
        _, _, q = coverage_moments(_coverage(_image(_mask("box", d_px, rng, aspect=aspect),
                                                    rng)))
        assert q == pytest.approx(3 / 7, abs=tol)
    for aspect in (1.0, 0.7):
        m = _mask("disc", d_px, rng)
        if aspect < 1.0:  # an ellipse of the disc's area
            yy, xx = np.mgrid[0:96, 0:96].astype(float)
            r = d_px / 2
            m = ((xx - C) / (r / math.sqrt(aspect))) ** 2 + ((yy - C) / (r * math.sqrt(aspect))) ** 2 <= 1
        _, _, q = coverage_moments(_coverage(_image(m, rng)))
        assert q <= tol


def test_upsampled_outline_circularity_and_solidity():
    # disc 1 (0.93 at 10 px unblurred: the staircase); a square pi / 4 (its corners rounded by the upsampling at 23 px); a ring of
    # inner / outer radius 1/2 has solidity 1 - 1/4
    rng = np.random.default_rng(4)
    for d_px, c_disc in ((10.0, 0.93), (23.0, 0.96)):
        a = _coverage(_image(_mask("disc", d_px, rng), rng))
        c, s = coverage_outline(a, a.sum())
        assert c >= c_disc and s >= 0.96
        a = _coverage(_image(_mask("box", d_px, rng, aspect=1.0), rng))
        c, _ = coverage_outline(a, a.sum())
        assert math.pi / 4 - 0.01 <= c <= 0.93
    a = _coverage(_image(_mask("ring", 23.0, rng, area_ratio=1.6, aspect=0.5), rng))
    _, s = coverage_outline(a, a.sum())
    assert s == pytest.approx(0.75, abs=0.04)


def test_upsample_factor():
    assert [upsample_factor(d) for d in (3.7, 12.0, 16.0, 24.0, 48.0, 66.0)] == [4, 4, 3, 2,
                                                                                1, 1]


@pytest.mark.parametrize("tilt_deg, uv", [(0.0, (400.0, 120.0)), (5.0, (255.5, 255.5)),
                                          (5.0, (60.0, 300.0)), (12.0, (450.0, 450.0))])
def test_local_expected_diameter_is_the_projected_disc_s(tilt_deg, uv):
    # an independent model: a 0.04 m disc on the ground projected through the distorted
    # pinhole (cv2.projectPoints) at the ray through uv; its image's equivalent diameter
    # against f d / Z along the optical axis, scaled by local_expected_diameter_px
    import cv2

    from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
    from pydrake.math import RigidTransform, RotationMatrix

    from drake_quad.vision.detection import local_expected_diameter_px
    from drake_quad.vision.projection import ground_gate_view
    from drake_quad.vision.field import FieldConfig

    K = camera_intrinsics(HandCameraConfig())
    dist = np.asarray(FieldConfig().lens_distortion, float)
    t = math.radians(tilt_deg)
    # camera 3 m above the ground looking down (z_C = -z_W), pitched by t about x_W
    R_WC = np.array([[1, 0, 0], [0, -1, 0], [0, 0, -1]], float) @ np.array(
        [[1, 0, 0], [0, math.cos(t), -math.sin(t)], [0, math.sin(t), math.cos(t)]])
    p_WC = np.array([0.0, 0.0, 3.0])
    und = cv2.undistortPoints(np.array([[uv]], float), K, dist).reshape(2)
    ray_W = R_WC @ np.array([und[0], und[1], 1.0])
    centre = p_WC + ray_W * (-p_WC[2] / ray_W[2])
    a = np.linspace(0, 2 * math.pi, 720, endpoint=False)
    pts_W = centre + 0.02 * np.stack([np.cos(a), np.sin(a), 0 * a], axis=1)
    rvec, _ = cv2.Rodrigues(R_WC.T)
    img, _ = cv2.projectPoints(pts_W, rvec, -R_WC.T @ p_WC, K, dist)
    x, y = img.reshape(-1, 2).T
    area = 0.5 * abs(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    d0 = K[0, 0] * 0.04 / (p_WC[2] / -R_WC[2, 2])
    depth, expected, n_C = ground_gate_view(K, RigidTransform(RotationMatrix(R_WC), p_WC), 0.0)
    assert depth == pytest.approx(3.0 / math.cos(t), rel=1e-12)
    assert expected == pytest.approx(d0, rel=1e-12)
    np.testing.assert_allclose(n_C, R_WC.T @ [0.0, 0.0, 1.0], atol=1e-15)
    d = local_expected_diameter_px(expected, (x.mean(), y.mean()), K, dist, n_C)
    assert d == pytest.approx(math.sqrt(4 * area / math.pi), rel=0.005)
    if tilt_deg == 0.0:  # a level camera: the lens alone (it shrinks the image's edges)
        assert local_expected_diameter_px(d0, (x.mean(), y.mean()), K) == d0
        assert d < d0


def test_the_gates_know_nothing_of_a_ground_behind_or_edge_on():
    from pydrake.math import RigidTransform, RollPitchYaw

    from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
    from drake_quad.vision.detection import detect_capsule
    from drake_quad.vision.projection import ground_gate_view

    K = camera_intrinsics(HandCameraConfig())
    down = RollPitchYaw(math.pi, 0.0, 0.0)  # z_C = -z_W
    # below the plane: neither (the gates take a normal only with an expected size)
    _, expected, n_C = ground_gate_view(K, RigidTransform(down, [0.0, 0.0, -1.0]), 0.0)
    assert expected is None and n_C is None
    det = detect_capsule(np.zeros((8, 8, 3), np.uint8), K, expected_diameter_px=expected,
                         ground_normal_camera=n_C)
    assert det is None
    # tilted 85 deg from the vertical: |n_z| = cos 85 deg < 0.1, no normal
    edge_on = RollPitchYaw(math.pi - math.radians(85.0), 0.0, 0.0)
    depth, expected, n_C = ground_gate_view(K, RigidTransform(edge_on, [0.0, 0.0, 2.0]), 0.0)
    assert depth == pytest.approx(2.0 / math.cos(math.radians(85.0)))
    assert n_C is None
    assert expected == pytest.approx(K[0, 0] * 0.04 * math.cos(math.radians(85.0)) / 2.0)
