"""Cap detection (thesis 5.4.4) + projection (5.4.3) on rendered eye-in-hand images.

One diagram for the module (ground, capsule, red and green objects, vehicle, cameras under
three lightings); the vehicle and the capsule are moved by fixing input ports. The truth is
where the capsule was placed in the world; the camera's K is Drake's CameraInfo.
"""

import math

import cv2
import numpy as np
import pytest
from pydrake.geometry import LightParameter, Rgba

from drake_quad.vision.camera import camera_intrinsics
from drake_quad.vision.detection import DetectionParams, detect_capsule, draw_detection
from drake_quad.vision.projection import pixel_to_ground, world_to_pixel
from drake_quad.vision.capsule_geometry import CAP_RGB
from drake_quad.vision.scene import SOIL_RGB, state_from_pose
from drake_quad.vision.testbed import MakeVisionTestbed

FAR = (40.0, 40.0)  # a place no camera here can see

LIGHTINGS = {
    "dim": [LightParameter(type="directional", frame="camera", intensity=0.4,
                           direction=[0, 0, 1], color=Rgba(1, 1, 1, 1))],
    "sun": [LightParameter(type="directional", frame="world", intensity=1.0,
                           direction=[0.7, 0.35, -0.65], color=Rgba(1, 0.97, 0.9, 1))],
}


@pytest.fixture(scope="module")
def bed():
    # red and green objects sit at fixed places; tests move the vehicle over them as needed
    return MakeVisionTestbed(capsule_xy=FAR, red_xy=(10.3, 0.0), green_xy=(9.7, 0.0),
                             extra_lightings=LIGHTINGS)


def _K(bed):
    return camera_intrinsics(bed.camera_config)


def _place_at_pixel(bed, state, uv):
    """World (x, y) of the capsule base that puts the cap centre at pixel uv."""
    p = pixel_to_ground(uv, bed.X_WC(state), _K(bed), plane_height=bed.capsule_shape.cap_top_height)
    return p[:2]


def _world_error(bed, state, capsule_xy, camera="main", image_op=None):
    rgb = bed.render(state, capsule_xy, camera=camera)
    if image_op is not None:
        rgb = image_op(rgb)
    det = detect_capsule(rgb, _K(bed))
    assert det is not None, f"cap not found (state {state[[0, 2, 4, 6, 8, 10]]}, at {capsule_xy})"
    p = pixel_to_ground(det.centroid_px, bed.X_WC(state), _K(bed),
                        plane_height=bed.capsule_shape.cap_top_height)
    return float(np.linalg.norm(p[:2] - np.asarray(capsule_xy))), det


def _tolerance(z):
    return 0.01 if z == 2.0 else 0.005 * z  # target: 1 cm at 2 m, else 0.5 % of altitude


ATTITUDES = [  # (roll, pitch, yaw) in degrees
    (0, 0, 0), (10, 0, 0), (0, -10, 0), (-10, 10, 30), (7, 7, -120)]
PIXELS = [(255.5, 255.5), (60, 70), (450, 120), (120, 440), (430, 420)]


@pytest.mark.parametrize("z", [0.5, 1.0, 2.0, 3.0, 5.0])
def test_world_position_error_over_altitudes_offsets_attitudes(bed, z):
    worst = 0.0
    for k, (r, p, y) in enumerate(ATTITUDES):
        state = state_from_pose(x=0.3, y=-0.2, z=z, roll=math.radians(r), pitch=math.radians(p),
                                yaw=math.radians(y))
        for uv in PIXELS[k % 2::2] if k else PIXELS:
            xy = _place_at_pixel(bed, state, uv)
            err, _ = _world_error(bed, state, xy)
            worst = max(worst, err)
            assert err <= _tolerance(z), \
                f"z {z}: error {1e3 * err:.2f} mm at pixel {uv}, rpy {r, p, y}"
    assert worst > 0.0  # real measurements, not an identity


def test_cap_and_soil_render_with_their_diffuse_colours(bed):
    state = state_from_pose(z=1.0)
    xy = _place_at_pixel(bed, state, (255.5, 255.5))
    rgb = bed.render(state, xy)
    uv = world_to_pixel([*xy, bed.capsule_shape.cap_top_height], bed.X_WC(state), _K(bed))
    u, v = (int(round(c)) for c in uv)
    # headlight along the optical axis, intensity 1, normal incidence: colour = diffuse
    np.testing.assert_array_equal(rgb[v, u], (np.array(CAP_RGB) * 255).round())
    np.testing.assert_allclose(rgb[20, 20], np.array(SOIL_RGB) * 255, atol=1.0)


def test_no_capsule_returns_none(bed):
    assert detect_capsule(bed.render(state_from_pose(z=2.0), FAR), _K(bed)) is None
    # red and green objects in view, no cap: still nothing
    state = state_from_pose(x=10.0, z=1.5)
    rgb = bed.render(state, FAR)
    assert (rgb[:, :, 0] > 240).sum() > 30 and (rgb[:, :, 1] > 240).sum() > 30  # both visible
    assert detect_capsule(rgb, _K(bed)) is None
    # an all-blue frame is not a cap (too large), a tiny speck is not one either
    blue = np.zeros((512, 512, 3), np.uint8)
    blue[:, :, 2] = 255
    assert detect_capsule(blue) is None
    speck = np.full((512, 512, 3), 150, np.uint8)
    speck[100:102, 100] = (0, 0, 255)
    assert detect_capsule(speck) is None


def test_red_and_green_objects_are_not_taken(bed):
    state = state_from_pose(x=10.0, z=1.5)
    for xy in [(10.0, 0.25), (10.05, -0.2)]:
        err, det = _world_error(bed, state, xy)
        assert err < 0.0075
        assert det.roundness > 0.8


@pytest.mark.parametrize("lighting", ["dim", "sun"])
def test_lighting_changes(bed, lighting):
    for z, uv in [(2.0, (300, 200)), (2.0, (100, 420)), (5.0, (380, 300))]:
        state = state_from_pose(x=-1.0, z=z, roll=math.radians(5))
        xy = _place_at_pixel(bed, state, uv)
        err, _ = _world_error(bed, state, xy, camera=lighting)
        assert err <= _tolerance(z), f"{lighting}: {1e3 * err:.2f} mm at z {z}"


@pytest.mark.parametrize("sigma", [1.0, 2.0])
def test_extra_blur(bed, sigma):
    # defocus: a Gaussian blur of the camera image before detection
    def op(img):
        return cv2.GaussianBlur(img, (0, 0), sigma)

    for z, uv in [(1.0, (200, 300)), (2.0, (350, 150)), (3.0, (150, 180))]:
        state = state_from_pose(y=1.0, z=z, pitch=math.radians(-6))
        xy = _place_at_pixel(bed, state, uv)
        err, _ = _world_error(bed, state, xy, image_op=op)
        assert err <= _tolerance(z), f"blur {sigma}: {1e3 * err:.2f} mm at z {z}"


def test_undistorts_a_distorted_image(bed):
    K = _K(bed)
    dist = np.array([-0.12, 0.03, 0.0, 0.0, 0.0])
    state = state_from_pose(x=2.0, z=2.0)
    xy = _place_at_pixel(bed, state, (430, 110))  # far off-axis, where distortion is large
    rgb = bed.render(state, xy)
    # synthesise the distorted image: pixel p_d shows the ideal image at undistort(p_d)
    u, v = np.meshgrid(np.arange(512, dtype=np.float32), np.arange(512, dtype=np.float32))
    und = cv2.undistortPoints(np.stack([u.ravel(), v.ravel()], 1).reshape(-1, 1, 2), K, dist, P=K)
    mx = und[:, 0, 0].reshape(512, 512).astype(np.float32)
    my = und[:, 0, 1].reshape(512, 512).astype(np.float32)
    distorted = cv2.remap(rgb, mx, my, cv2.INTER_LINEAR)
    det_raw = detect_capsule(distorted, K)
    det = detect_capsule(distorted, K, dist)
    p = pixel_to_ground(det.centroid_px, bed.X_WC(state), K,
                        plane_height=bed.capsule_shape.cap_top_height)
    p_raw = pixel_to_ground(det_raw.centroid_px, bed.X_WC(state), K,
                            plane_height=bed.capsule_shape.cap_top_height)
    err, err_raw = np.linalg.norm(p[:2] - xy), np.linalg.norm(p_raw[:2] - xy)
    assert err <= 0.01, f"{1e3 * err:.1f} mm"
    assert err_raw > 0.02 and err_raw > 4 * err  # ignoring the distortion would be wrong


def test_detection_fields_and_debug_stages(bed):
    K = _K(bed)
    state = state_from_pose(z=1.2)
    xy = _place_at_pixel(bed, state, (330, 200))
    rgb = bed.render(state, xy)
    det = detect_capsule(rgb, K, debug=True)
    assert np.array_equal(rgb, bed.render(state, xy))
    d_px = K[0, 0] * 0.04 / (1.2 + bed.camera_config.p_BC[2] - bed.capsule_shape.cap_top_height)
    assert det.area_px == pytest.approx(math.pi * d_px**2 / 4, rel=0.15)
    assert det.roundness > 0.8 and 0.5 < det.confidence <= 1.0  # ~13 deg off-axis: an ellipse
    assert det.vector_from_centre_px[0] == pytest.approx(det.centroid_px[0] - K[0, 2])
    assert det.vector_from_centre_px[1] == pytest.approx(det.centroid_px[1] - K[1, 2])
    # sigma = 5 px (thesis 5.4.4.2), reduced to half the blob radius for small caps
    assert det.blur_sigma_px == pytest.approx(min(5.0, 0.5 * math.sqrt(det.area_px / math.pi)))
    big = detect_capsule(bed.render(state_from_pose(z=0.6), _place_at_pixel(
        bed, state_from_pose(z=0.6), (255.5, 255.5))), K)
    assert big.blur_sigma_px == 5.0
    for key in ("image", "blurred", "segmented", "binary"):
        assert det.stages[key].shape[:2] == (512, 512)
    assert det.stages["search_mask"].sum() / 255 == det.area_px  # the only blue blob
    assert det.stages["binary"].sum() / 255 >= det.area_px  # blur + threshold widens it
    drawn = draw_detection(rgb, det, K)
    assert drawn.shape == rgb.shape and not np.array_equal(drawn, rgb)
    assert np.array_equal(rgb, bed.render(state, xy))  # neither call modified the caller's image


def test_bad_input_raises():
    with pytest.raises(ValueError, match="image_rgb"):
        detect_capsule(np.zeros((10, 10), np.uint8))
    with pytest.raises(ValueError, match="image_rgb"):
        detect_capsule(np.zeros((10, 10, 3), np.float32))
    with pytest.raises(ValueError, match="dist given without K"):
        detect_capsule(np.zeros((10, 10, 3), np.uint8), dist=np.zeros(5))
    with pytest.raises(ValueError, match=r"DetectionParams\.hue_max = 120 is outside "
                                         r"\[141, 179\]"):
        DetectionParams(hue_min=140, hue_max=120)
    with pytest.raises(ValueError, match="min_roundness"):
        DetectionParams(min_roundness=1.5)
