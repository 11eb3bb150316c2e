"""Projection of thesis 5.4.3 (Eq 5.2-5.7), camera intrinsics and the body pose; no rendering."""

import math

import cv2
import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw

from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
from drake_quad.vision.projection import pixel_to_ground, projection_matrix, world_to_pixel
from drake_quad.vision.scene import X_WB_from_state, look_at, state_from_pose


def _Rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0], [0, c, -s], [0, s, c]])


def _Ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]])


def _Rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_true_intrinsics_closed_form():
    K = camera_intrinsics(HandCameraConfig())
    f = 256.0 / math.tan(math.radians(30.0))  # 443.405 px
    assert K[0, 0] == pytest.approx(f, rel=1e-12)
    assert K[1, 1] == pytest.approx(f, rel=1e-12)
    assert K[0, 2] == pytest.approx(255.5) and K[1, 2] == pytest.approx(255.5)
    assert K[0, 1] == 0.0 and K[2, 2] == 1.0


def test_state_pose_is_zyx_euler_z_up():
    phi, theta, psi = 0.2, -0.3, 1.1
    s = state_from_pose(x=1.0, y=-2.0, z=3.0, roll=phi, pitch=theta, yaw=psi)
    assert s[[0, 2, 4, 6, 8, 10]].tolist() == [phi, theta, psi, 3.0, 1.0, -2.0]
    X = X_WB_from_state(s)
    np.testing.assert_allclose(X.rotation().matrix(), _Rz(psi) @ _Ry(theta) @ _Rx(phi), atol=1e-12)
    np.testing.assert_allclose(X.translation(), [1.0, -2.0, 3.0])
    with pytest.raises(ValueError, match="12 entries"):
        X_WB_from_state(np.zeros(6))


def test_camera_mount_looks_down_with_map_axes():
    cfg = HandCameraConfig()
    X_WC = X_WB_from_state(state_from_pose(z=2.0)) @ cfg.X_BC
    R = X_WC.rotation().matrix()
    np.testing.assert_allclose(R[:, 2], [0, 0, -1], atol=1e-12)  # optical axis down
    np.testing.assert_allclose(R[:, 0], [1, 0, 0], atol=1e-12)  # image right = +x_W
    np.testing.assert_allclose(R[:, 1], [0, -1, 0], atol=1e-12)  # image down = -y_W
    np.testing.assert_allclose(X_WC.translation(), [0, 0, 2.0 + cfg.p_BC[2]])


def test_level_camera_closed_form():
    K = camera_intrinsics()
    h = 1.7
    X_WC = RigidTransform(RollPitchYaw(math.pi, 0, 0), [0.4, -0.1, h])
    p = np.array([0.9, 0.3, 0.0])
    u, v = world_to_pixel(p, X_WC, K)
    # Eq 5.2: x = f X / Z with Z = h (R = I up to the axis flip of a downward camera)
    assert u == pytest.approx(K[0, 2] + K[0, 0] * (0.9 - 0.4) / h, abs=1e-9)
    assert v == pytest.approx(K[1, 2] - K[1, 1] * (0.3 + 0.1) / h, abs=1e-9)


def _random_poses(n, seed=0):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        rpy = RollPitchYaw(rng.uniform(-0.35, 0.35) + math.pi, rng.uniform(-0.35, 0.35),
                           rng.uniform(-math.pi, math.pi))
        yield RigidTransform(rpy, [rng.uniform(-5, 5), rng.uniform(-5, 5), rng.uniform(0.3, 6)])


def test_round_trip_pixel_world_pixel_and_world_pixel_world():
    K = camera_intrinsics()
    rng = np.random.default_rng(1)
    for X_WC in _random_poses(40):
        h = rng.uniform(-0.1, 0.2)
        uv = rng.uniform(0, 511, 2)
        p = pixel_to_ground(uv, X_WC, K, plane_height=h)
        assert p[2] == pytest.approx(h, abs=1e-12)
        np.testing.assert_allclose(world_to_pixel(p, X_WC, K), uv, atol=1e-8)
        # and world -> pixel -> world for a point seen by the camera
        p2 = p + np.r_[rng.uniform(-0.05, 0.05, 2), 0.0]
        np.testing.assert_allclose(
            pixel_to_ground(world_to_pixel(p2, X_WC, K), X_WC, K, plane_height=h), p2, atol=1e-9)


def test_matches_opencv_projectpoints_and_eq_5_7():
    K = camera_intrinsics()
    pts = np.array([[0.3, -0.2, 0.0], [1.0, 1.0, 0.1], [-0.5, 0.2, 0.05]])
    for X_WC in _random_poses(10, seed=3):
        X_CW = X_WC.inverse()
        rvec, _ = cv2.Rodrigues(X_CW.rotation().matrix())
        front = [p for p in pts if (X_CW @ p)[2] > 0.1]
        if not front:
            continue
        front = np.array(front)
        cv_uv, _ = cv2.projectPoints(front, rvec, X_CW.translation(), K, None)
        np.testing.assert_allclose(world_to_pixel(front, X_WC, K), cv_uv.reshape(-1, 2), atol=1e-8)
        P = projection_matrix(X_WC, K)  # Eq 5.7: x = P X
        xh = (P @ np.c_[front, np.ones(len(front))].T).T
        np.testing.assert_allclose(xh[:, :2] / xh[:, 2:3], cv_uv.reshape(-1, 2), atol=1e-8)


def test_bad_geometry_raises():
    K = camera_intrinsics()
    X_WC = RigidTransform(RollPitchYaw(math.pi, 0, 0), [0, 0, 2.0])
    with pytest.raises(ValueError, match="behind"):
        world_to_pixel([0, 0, 3.0], X_WC, K)
    with pytest.raises(ValueError, match="behind"):
        pixel_to_ground([255.5, 255.5], X_WC, K, plane_height=2.5)
    side = look_at([0, 0, 1.0], [1.0, 0, 1.0], up_W=[0, 0, 1])  # horizontal optical axis
    with pytest.raises(ValueError, match="parallel"):
        pixel_to_ground([K[0, 2], K[1, 2]], side, K, plane_height=0.0)
    with pytest.raises(ValueError, match="uv"):
        pixel_to_ground([1.0, np.nan], X_WC, K)
    with pytest.raises(ValueError, match="K must"):
        pixel_to_ground([1.0, 2.0], X_WC, np.eye(2))


def test_camera_config_validation():
    with pytest.raises(ValueError, match="fov_y_deg"):
        HandCameraConfig(fov_y_deg=0.0)
    with pytest.raises(ValueError, match="width"):
        HandCameraConfig(width=10)
    with pytest.raises(ValueError, match=r"HandCameraConfig\.clip_far = 1\.0 is outside "
                                         r"\(5\.0, inf\) m; beyond clip_near"):
        HandCameraConfig(clip_near=5.0, clip_far=1.0)
    with pytest.raises(ValueError, match=r"HandCameraConfig\.width = 10 is outside "
                                         r"\[16, 8192\] px"):
        HandCameraConfig(width=10)
    with pytest.raises(ValueError, match="rate_hz"):
        HandCameraConfig(rate_hz=0.0)
