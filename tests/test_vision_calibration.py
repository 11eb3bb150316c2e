"""Checkerboard calibration of the rendered camera (thesis 5.4.2) recovers its true intrinsics."""

import json
import math

import cv2
import numpy as np
import pytest

from drake_quad.cli import main as cli_main
from drake_quad.vision.calibration import (
    CalibrationConfig, CheckerboardSpec, calibrate, calibration_poses)
from drake_quad.vision.camera import camera_intrinsics
from drake_quad.vision.projection import world_to_pixel


@pytest.fixture(scope="module")
def calibrated():
    config = CalibrationConfig()
    result, images = calibrate(config)
    return config, result, images


def test_views_and_reprojection(calibrated):
    config, result, images = calibrated
    assert len(images) == 20 and images[0].shape == (512, 512, 3)
    assert len(result.accepted) + len(result.rejected) == 20
    assert len(result.accepted) >= 15, f"only {len(result.accepted)} views accepted"
    assert result.rms_px < 0.5


def test_intrinsics_within_half_percent_of_truth(calibrated):
    config, result, _ = calibrated
    f_true = 256.0 / math.tan(math.radians(30.0))  # closed form, 443.4 px
    K_true = camera_intrinsics(config.camera)  # Drake's CameraInfo: principal point 255.5
    assert K_true[0, 0] == pytest.approx(f_true)
    for name, (i, j) in {"fx": (0, 0), "fy": (1, 1), "cx": (0, 2), "cy": (1, 2)}.items():
        rel = abs(result.K[i, j] / K_true[i, j] - 1)
        assert rel < 0.005, f"{name} = {result.K[i, j]:.3f}, true {K_true[i, j]:.3f} ({rel:.2%})"
    assert abs(result.K[0, 1]) < 1e-9  # no skew estimated


def test_distortion_is_negligible(calibrated):
    _, result, _ = calibrated
    # the largest pixel shift the estimated distortion model applies anywhere in the image
    u, v = np.meshgrid(np.linspace(0, 511, 17), np.linspace(0, 511, 17))
    pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    und = cv2.undistortPoints(pts, result.K, result.dist, P=result.K)
    shift = np.linalg.norm(und - pts, axis=2).max()
    assert shift < 1.0, f"distortion moves a pixel by {shift:.2f} px"


def test_views_keep_the_whole_board_in_the_image():
    config = CalibrationConfig(n_views=8, seed=11)
    K = camera_intrinsics(config.camera)
    corners = CheckerboardSpec().corner_points_F()
    poses = calibration_poses(config)
    assert len(poses) == 8
    for X_WC in poses:
        uv = world_to_pixel(corners, X_WC, K)
        assert np.all((uv >= 0) & (uv <= 511))


def test_calibrate_cli_writes_json_and_png(tmp_path):
    assert cli_main(["calibrate", "--out", str(tmp_path)]) == 0
    data = json.loads((tmp_path / "intrinsics.json").read_text())
    assert len(data["accepted_views"]) + len(data["rejected_views"]) == 20
    for k in ("fx", "fy", "cx", "cy"):
        assert abs(data["relative_error"][k]) < 0.005
    img = cv2.imread(str(tmp_path / "corners.png"))
    assert img is not None and img.shape == (512, 512, 3)
    # drawChessboardCorners paints coloured corner markers on the grey/white/black board
    hsv = cv2.cvtColor(img, cv2.COLOR_BGR2HSV)
    assert (hsv[:, :, 1] > 150).sum() > 200


def test_bad_arguments():
    assert cli_main(["calibrate", "--views", "1", "--out", "/nonexistent/never"]) == 2
    with pytest.raises(ValueError, match="max_tilt_deg"):
        CalibrationConfig(max_tilt_deg=80.0)
