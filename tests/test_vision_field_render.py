"""The realistic field rendered (RgbdSensor + RenderEngineVtk, and RenderEngineGl where the
field's ``renderer`` says so): shadows, gates, temporal consistency and image effects inside
CapsuleVision. Few renders each."""


import numpy as np
import pytest
from pydrake.geometry import Box, SceneGraph
from pydrake.math import RigidTransform
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import detect_capsule, expected_cap_diameter_px
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.projection import world_to_pixel
from drake_quad.vision.capsule_geometry import CapsuleGeometry, CapsuleShape
from drake_quad.vision.scene import RegisterVehicle, VehicleGeometry, X_WB_from_state, _add_anchored, state_from_pose
from drake_quad.vision.terrain import AddField
from drake_quad.vision.testbed import MakeVisionTestbed

K = camera_intrinsics(HandCameraConfig())


@pytest.mark.parametrize("renderer", ["vtk", "gl"])
def test_a_pole_casts_its_shadow_away_from_the_sun(tmp_path, renderer):
    # sun from +x at 45 deg: a 0.5 m pole at (0.5, 1) shades the ground from x = 0.5 to 0.0
    # (the sky light opposite casts no shadow); all inside one 2 m texture tile.
    # RenderEngineGl has no shadows: the strip stays as bright as its neighbour.
    f = FieldConfig(seed=4, stone_density=0.0, tuft_density=0.0, decoys_per_site=0,
                    sun_elevation=[45.0, 45.0], sun_azimuth=[0.0, 0.0], exposure_gain=[1, 1],
                    renderer=renderer)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    layout = AddField(sg, f, sites=[(0.0, 0.0)], cache_dir=tmp_path)
    assert layout.sun.elevation_deg == pytest.approx(45.0)
    sid = sg.RegisterSource("pole")
    _add_anchored(sg, sid, RigidTransform([0.5, 1.0, 0.25]), Box(0.06, 0.06, 0.5), "pole",
                  (0.5, 0.5, 0.5))
    vehicle = VehicleGeometry.AddToBuilder(b, sg, None)
    cam = HandCameraConfig()
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, cam)
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    s = state_from_pose(x=0.5, y=1.8, z=3.0)  # vehicle (and its shadows) off the pole's
    vehicle.get_input_port(0).FixValue(vehicle.GetMyMutableContextFromRoot(ctx), s)
    rgb = np.array(sensor.color_image_output_port().Eval(
        sensor.GetMyContextFromRoot(ctx)).data[:, :, :3], copy=True)
    X_WC = X_WB_from_state(s) @ cam.X_BC

    def mean_lum(y):  # a 0.26 x 0.03 m strip on the sun's side of the pole's base
        uv = world_to_pixel(np.array([[0.12, y - 0.015, 0.0], [0.38, y + 0.015, 0.0]]), X_WC,
                            K)
        (ua, va), (ub, vb) = np.floor(uv.min(0)).astype(int), np.ceil(uv.max(0)).astype(int)
        return float(rgb[va:vb, ua:ub].mean())
    shade, lit = mean_lum(1.0), mean_lum(1.25)
    if renderer == "vtk":
        assert shade < 0.6 * lit
    else:
        assert 0.85 * lit < shade < 1.15 * lit


@pytest.mark.parametrize("renderer", ["vtk", "gl"])
def test_a_degraded_realistic_frame_shows_the_cap_from_2_m(tmp_path, renderer):
    # the camera 2 m up, 0.3 m off a resting capsule: the size-gated detector finds the cap
    # where the pinhole puts the centre of its top face, through the field's image effects
    # (noise, exposure, blur at 0.5 m/s, lens distortion, undistorted by the detector)
    site = (0.4, -0.3)
    f = FieldConfig(seed=2, renderer=renderer)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    AddField(sg, f, sites=[(0.0, 0.0), site], cap_sites=[site], cache_dir=tmp_path)
    vehicle = VehicleGeometry.AddToBuilder(
        b, sg, None, registered=[RegisterVehicle(sg, perception=False)])
    shape = CapsuleShape()
    CapsuleGeometry.AddToBuilder(b, sg, position=(*site, 0.0), shape=shape)
    cam = HandCameraConfig()
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, cam)
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    effects = ImageEffects.from_field(f)
    found = []
    for i, (dx, dy, yaw) in enumerate([(0.3, 0.0, 0.0), (-0.2, 0.25, 1.0), (0.0, -0.3, 2.5)]):
        s = state_from_pose(x=site[0] + dx, y=site[1] + dy, z=2.0, yaw=yaw)
        s[9] = 0.5  # [m/s]
        vehicle.get_input_port(0).FixValue(vehicle.GetMyMutableContextFromRoot(ctx), s)
        rgba = sensor.color_image_output_port().Eval(sensor.GetMyContextFromRoot(ctx)).data
        rgb = apply_image_effects(rgba, effects, np.random.default_rng([3, i]), K=K,
                                  blur_px=image_motion_px(s, cam.X_BC, K,
                                                          effects.exposure_time))
        X_WC = X_WB_from_state(s) @ cam.X_BC
        depth = 2.0 + cam.p_BC[2] - shape.cap_top_height
        det = detect_capsule(rgb, K, effects.dist_array,
                             expected_diameter_px=expected_cap_diameter_px(K, depth))
        assert det is not None, f"frame {i}: no cap found ({renderer})"
        uv = world_to_pixel(np.array([*site, shape.cap_top_height]), X_WC, K)
        found.append(np.hypot(*(np.asarray(det.centroid_px) - uv)))
    assert max(found) < 1.5, found


def _disc(img, centre, diameter, rgb):
    """Paints a disc ``diameter`` px across about ``centre`` (u, v) at the pixels whose
    centres it covers, as the renderer samples (cv2.circle's integer radius draws a disc up
    to half a pixel wider: 1.2 times the cap's area at 10 px)."""
    v, u = np.mgrid[0:img.shape[0], 0:img.shape[1]]
    img[np.hypot(u - centre[0], v - centre[1]) <= diameter / 2] = rgb


def test_size_gate_and_border_refuse_decoys_but_keep_the_cap():
    import cv2
    bg = np.full((512, 512, 3), (150, 120, 85), np.uint8)
    d = expected_cap_diameter_px(K, 1.77)  # cap seen from 2 m: 10 px
    big = bg.copy()
    cv2.circle(big, (300, 200), int(round(d)), (10, 30, 230), -1)  # a lid twice the cap
    assert detect_capsule(big, K) is not None  # no gate: the thesis pipeline takes it
    assert detect_capsule(big, K, expected_diameter_px=d) is None
    cap = big.copy()
    _disc(cap, (120, 380), d, (0, 0, 255))
    det = detect_capsule(cap, K, expected_diameter_px=d)
    assert det is not None and np.hypot(det.centroid_px[0] - 120, det.centroid_px[1] - 380) < 0.5
    assert 0.5 < det.confidence <= 1.0
    edge = bg.copy()
    _disc(edge, (2, 250), d, (0, 0, 255))  # cut by the border
    assert detect_capsule(edge, K, expected_diameter_px=d) is None
    with pytest.raises(ValueError, match="expected_diameter_px"):
        detect_capsule(cap, K, expected_diameter_px=0.0)


def test_a_jumping_blob_is_never_confirmed_a_still_cap_is():
    bed = MakeVisionTestbed(capsule_xy=(0.2, 0.1), with_vision=True)
    sim = Simulator(bed.diagram, bed.context)
    bed.set_state(state_from_pose(z=2.0))
    v = bed.vision
    for k, t in enumerate((0.05, 0.15, 0.25, 0.35)):  # frames at t = 0, 0.1, 0.2, 0.3
        bed.set_capsule((0.2, 0.1) if k % 2 == 0 else (-0.3, -0.2))  # 0.58 m apart
        sim.AdvanceTo(t)
        assert v.GetOutputPort("valid").Eval(v.GetMyContextFromRoot(bed.context))[0] == 0.0
    sim.AdvanceTo(0.45)  # frame 0.4 at (-0.3, -0.2) again: two consistent frames
    c = v.GetMyContextFromRoot(bed.context)
    assert v.GetOutputPort("valid").Eval(c)[0] == 1.0
    assert np.hypot(*(v.GetOutputPort("capsule_position_W").Eval(c)[:2] - (-0.3, -0.2))) < 0.01
    assert v.GetOutputPort("confidence").Eval(c)[0] > 0.5


def test_capsule_vision_with_image_effects_still_finds_the_cap():
    fx = ImageEffects.from_field(FieldConfig(lens_distortion=[-0.15, 0.03, 0.0, 0.0, 0.0]))
    bed = MakeVisionTestbed(capsule_xy=(0.8, -0.6), with_vision=True,
                            vision_kwargs=dict(effects=fx, seed=3))
    sim = Simulator(bed.diagram, bed.context)
    s = state_from_pose(z=2.0)
    s[9] = 0.8  # 0.8 m/s: ~1.5 px of motion blur in 8 ms
    bed.set_state(s)
    sim.AdvanceTo(0.15)
    c = bed.vision.GetMyContextFromRoot(bed.context)
    assert bed.vision.GetOutputPort("valid").Eval(c)[0] == 1.0
    p = bed.vision.GetOutputPort("capsule_position_W").Eval(c)
    # uncorrected, k1 = -0.15 would move the fix by Z |k1| r^3 (r = 1.0 m / 1.77 m
    # normalised radius): 4.8 cm; the detector undistorts with the same coefficients
    assert 1.77 * 0.15 * (1.0 / 1.77) ** 3 > 0.04
    assert np.hypot(p[0] - 0.8, p[1] + 0.6) < 0.01


def test_detect_at_altitude_gates_by_the_height():
    from drake_quad.vision.capsule_vision import detect_at_altitude
    img = np.full((512, 512, 3), (150, 120, 85), np.uint8)
    d = expected_cap_diameter_px(K, 2.0 - 0.11 - 0.12)  # body at 2 m, camera 0.11 m lower
    _disc(img, (300, 200), d, (0, 0, 255))
    assert detect_at_altitude(img, 2.0) is not None
    assert detect_at_altitude(img, 6.0) is None  # 3.4x too large for a cap seen from 6 m


def _border_ratio(rgb, u_border, v_border):
    """Mean |brightness step| across the image column pair (u_border - 1, u_border) and the
    row pair (v_border - 1, v_border) over the mean step between neighbouring columns and
    rows elsewhere (8 px or more from those lines)."""
    g = rgb.astype(float).mean(axis=2)
    du, dv = np.abs(np.diff(g, axis=1)), np.abs(np.diff(g, axis=0))
    cols = np.abs(np.arange(du.shape[1]) - (u_border - 1)) >= 8
    rows = np.abs(np.arange(dv.shape[0]) - (v_border - 1)) >= 8
    return (du[:, u_border - 1].mean() / du[:, cols].mean(),
            dv[v_border - 1, :].mean() / dv[rows, :].mean())


@pytest.mark.parametrize("blend", [True, False])
def test_the_ground_shows_no_seam_along_tile_borders(tmp_path, blend):
    # level camera 2.5 m over a tile corner where the ground's kind changes across both
    # borders through it (they run along the image's centre column and row): blended, the
    # step across them is within 1.5x the texture's own steps elsewhere; one kind per tile
    # (ground_blend false), the seam shows
    f = FieldConfig(seed=3, stone_density=0.0, tuft_density=0.0, decoys_per_site=0,
                    shadows=False, sun_elevation=[80.0, 80.0], exposure_gain=[1, 1],
                    texture_px=256, ground_blend=blend)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    layout = AddField(sg, f, sites=[(0.0, 0.0)], cache_dir=tmp_path)
    x0, y0, t, k = layout.ground_corners
    # unblended, tile (i, j) is of the kind of its corner (i, j)
    i, j = next((i, j) for i in range(2, k.shape[0] - 2) for j in range(2, k.shape[1] - 2)
                if k[i - 1, j] != k[i, j] and k[i, j - 1] != k[i, j])
    vehicle = VehicleGeometry.AddToBuilder(b, sg, None)
    cam = HandCameraConfig()
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, cam)
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    corner = (x0 + i * t, y0 + j * t)
    s = state_from_pose(x=corner[0], y=corner[1], z=2.5 - cam.p_BC[2])
    vehicle.get_input_port(0).FixValue(vehicle.GetMyMutableContextFromRoot(ctx), s)
    rgb = np.array(sensor.color_image_output_port().Eval(
        sensor.GetMyContextFromRoot(ctx)).data[:, :, :3], copy=True)
    uv = world_to_pixel([*corner, 0.0], X_WB_from_state(s) @ cam.X_BC, K)
    u, v = int(round(uv[0] + 0.5)), int(round(uv[1] + 0.5))  # first column / row past it
    assert abs(u - 256) <= 1 and abs(v - 256) <= 1
    ratios = _border_ratio(rgb, u, v)
    if blend:
        assert max(ratios) < 1.5, ratios
    else:
        assert max(ratios) > 1.5, ratios
