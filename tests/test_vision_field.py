"""The realistic field: configuration, textures, burial model, image effects, rendered scene."""

import math

import numpy as np
import pytest

from drake_quad.scenario.loading import load_typed
from drake_quad.vision.camera import HandCameraConfig, camera_intrinsics
from drake_quad.vision.detection import DetectionParams, _hsv_mask
from drake_quad.vision.field import (FieldConfig, burial_depth, draw_burial, draw_sun,
                                     validate_field)
from drake_quad.vision.optics import ImageEffects, apply_image_effects, image_motion_px
from drake_quad.vision.scene import state_from_pose
from drake_quad.vision.terrain import (TEXTURE_KINDS, blend_noises, blend_texture,
                                       field_lights, ground_texture)

K = camera_intrinsics(HandCameraConfig())


@pytest.mark.parametrize("changes, message", [
    (dict(sun_elevation=[80.0, 20.0]), r"field\.sun_elevation = \[80.0, 20.0\]: high must be "
                                       r">= low"),
    (dict(sun_elevation=[2.0, 20.0]), r"field\.sun_elevation\[0\] = 2.0 is outside "
                                      r"\[5.0, 90.0\] deg"),
    (dict(texture_mix=[0.0, 0.0, 0.0]), r"field\.texture_mix .* sum must be > 0"),
    (dict(lens_distortion=[0.1, 0.0]), r"field\.lens_distortion has 2 entries; need 5 "
                                       r"\(k1, k2, p1, p2, k3\)"),
    (dict(texture_px=10), r"field\.texture_px = 10 is outside \[64, 4096\] px"),
    (dict(texture_px=256.0), r"field\.texture_px must be an integer; got 256.0"),
    (dict(shadows="yes"), r"field\.shadows must be true or false; got 'yes'"),
    (dict(keep_out_radius=6.0), r"field\.keep_out_radius = 6.0; must be below"),
    (dict(exposure_time=0.5), r"field\.exposure_time = 0.5"),
    (dict(renderer="egl"), r"field\.renderer = 'egl'; allowed: 'vtk', 'gl'"),
    (dict(renderer="GL"), r"field\.renderer = 'GL'; allowed: 'vtk', 'gl'"),
])
def test_bad_field_names_the_path_and_range(changes, message):
    with pytest.raises(ValueError, match=message):
        validate_field(FieldConfig(**changes))


def test_field_loads_from_yaml_with_unknown_keys_rejected():
    f = load_typed(FieldConfig, overrides="{realistic: false, sun_elevation: [30, 40]}",
                   root="field")
    assert f.realistic is False and f.sun_elevation == [30, 40]
    with pytest.raises(ValueError, match=r"field\.sun_elevaton: unknown field"):
        load_typed(FieldConfig, overrides="{sun_elevaton: [30, 40]}", root="field")


def test_a_mission_refuses_an_unknown_renderer_before_it_builds_anything():
    from drake_quad.mission.resolve import resolve_mission
    from drake_quad.mission.scenario import MissionScenario

    gl = load_typed(MissionScenario, overrides="{field: {renderer: gl}}", root="mission")
    assert gl.field.renderer == "gl" and MissionScenario().field.renderer == "vtk"
    bad = load_typed(MissionScenario, overrides="{field: {renderer: opengl}}",
                     root="mission")
    with pytest.raises(ValueError, match=r"mission\.field\.renderer = 'opengl'; allowed: "
                                         r"'vtk', 'gl'"):
        resolve_mission(bad)


def test_burial_depth_is_energy_over_resistance_times_area():
    # 0.2 kg from 3 m: ~5.8 J (mission 5.2.1); q = 1 MPa on a 0.02 m radius: 4.6 mm
    assert burial_depth(5.8, 1.0e6, 0.02) == pytest.approx(5.8 / (1e6 * math.pi * 4e-4))
    f = FieldConfig()
    draws = [draw_burial(f, np.random.default_rng(1), impact_energy=e, body_radius=0.02,
                         body_length=0.12) for e in (1.0, 4.0, 16.0)]
    # same soil draw (same seed): depth proportional to the energy, tilt smaller when deeper
    assert draws[1].depth == pytest.approx(4 * draws[0].depth)
    assert draws[2].depth == pytest.approx(16 * draws[0].depth)
    assert draws[0].tilt > draws[1].tilt > draws[2].tilt >= 0.0
    deep = draw_burial(f, np.random.default_rng(1), impact_energy=1e4, body_radius=0.02,
                       body_length=0.12)
    assert deep.depth == pytest.approx(0.8 * 0.12)  # capped: the cap always shows


def test_sun_draws_stay_in_range_and_light_travels_down():
    f = FieldConfig(sun_elevation=[30.0, 60.0], sun_azimuth=[10.0, 20.0])
    rng = np.random.default_rng(0)
    for _ in range(50):
        sun = draw_sun(f, rng)
        assert 30.0 <= sun.elevation_deg <= 60.0 and 10.0 <= sun.azimuth_deg <= 20.0
        d = sun.direction_W
        assert d[2] == pytest.approx(-math.sin(math.radians(sun.elevation_deg)))
        assert np.linalg.norm(d) == pytest.approx(1.0)
    lights = field_lights(f, sun, centre=(3.0, -2.0))
    assert len(lights) == 2 and all(lt.frame == "world" for lt in lights)
    # the sun is directional (casts the shadows); the sky a distant point light (no shadow)
    # opposite the sun's azimuth, at 55 deg elevation above the centre
    assert lights[0].type == "directional" and lights[1].type == "point"
    up = np.asarray(lights[1].position) - [3.0, -2.0, 0.0]
    assert np.dot(lights[0].direction[:2], up[:2]) > 0  # sun travels towards the sky side
    assert math.degrees(math.atan2(up[2], np.hypot(*up[:2]))) == pytest.approx(55.0)
    assert np.linalg.norm(up) > 100.0  # directional within 1 deg over a 20 m field


@pytest.mark.parametrize("kind", TEXTURE_KINDS)
def test_textures_are_tileable_seeded_and_never_blue(kind):
    a = ground_texture(kind, 256, seed=3)
    assert a.shape == (256, 256, 3) and a.dtype == np.uint8
    assert np.array_equal(a, ground_texture(kind, 256, seed=3))
    assert not np.array_equal(a, ground_texture(kind, 256, seed=4))
    assert a.std() > 5.0  # a texture, not a flat colour
    import cv2
    hsv = cv2.cvtColor(cv2.cvtColor(a, cv2.COLOR_RGB2BGR), cv2.COLOR_BGR2HSV)
    assert int(np.count_nonzero(_hsv_mask(hsv, DetectionParams()))) == 0
    # the wrap seam (last -> first column) is no rougher than neighbouring columns
    f = a.astype(float).mean(axis=2)
    seam = np.abs(f[:, -1] - f[:, 0]).mean()
    inner = np.abs(np.diff(f, axis=1)).mean()
    assert seam < 2.5 * inner


def test_blended_tiles_meet_without_a_step_at_any_border():
    # a 5 x 5 mosaic of tiles with random corner kinds, laid out as the field lays them
    # (image rows run along -y): the steps across the tile borders are those of the textures
    size, seed = 96, 4
    bases = [ground_texture(k, size, seed) for k in TEXTURE_KINDS]
    noises = blend_noises(size, seed)
    corner = np.random.default_rng(2).integers(0, 3, (6, 6))  # kinds at x_i, y_j
    rows = []
    for j in reversed(range(5)):  # the top row of the image is the largest y
        rows.append(np.hstack([blend_texture(
            (corner[i, j + 1], corner[i + 1, j + 1], corner[i, j], corner[i + 1, j]), bases,
            noises) for i in range(5)]))
    g = np.vstack(rows).astype(float).mean(axis=2)
    du, dv = np.abs(np.diff(g, axis=1)), np.abs(np.diff(g, axis=0))
    border = np.arange(size - 1, 5 * size - 1, size)[:-1]
    inner = np.setdiff1d(np.arange(du.shape[1]), border)
    assert du[:, border].mean() < 1.3 * du[:, inner].mean()
    assert dv[border, :].mean() < 1.3 * dv[inner, :].mean()
    # the same mosaic with one kind per tile steps at its borders
    flat = np.vstack([np.hstack([bases[corner[i, j]] for i in range(5)])
                      for j in reversed(range(5))]).astype(float).mean(axis=2)
    assert np.abs(np.diff(flat, axis=1))[:, border].mean() > 1.5 * du[:, inner].mean()
    # four equal corners are that kind's texture; every blend stays a mix of the kinds
    assert np.array_equal(blend_texture((1, 1, 1, 1), bases, noises), bases[1])
    mixed = blend_texture((0, 1, 2, 0), bases, noises).astype(float)
    lo = np.minimum.reduce([b.astype(float) for b in bases])
    hi = np.maximum.reduce([b.astype(float) for b in bases])
    assert np.all(mixed >= lo - 0.5) and np.all(mixed <= hi + 0.5)


def test_lens_distortion_moves_a_dot_where_opencv_projects_it():
    import cv2
    img = np.zeros((512, 512, 3), np.uint8)
    u, v = 420.0, 130.0  # ideal-pinhole pixel of a bright dot
    cv2.circle(img, (int(u), int(v)), 3, (255, 255, 255), -1)
    dist = (-0.2, 0.05, 0.001, -0.002, 0.0)
    out = apply_image_effects(img, ImageEffects(dist=dist), np.random.default_rng(0), K=K)
    assert not np.shares_memory(out, img) and img[int(v), int(u)].max() == 255
    ys, xs = np.nonzero(out[:, :, 0] > 128)
    # forward model: normalised ray of the dot -> cv2.projectPoints with the coefficients
    ray = np.linalg.solve(K, [u, v, 1.0])
    uv_d, _ = cv2.projectPoints(ray.reshape(1, 1, 3), np.zeros(3), np.zeros(3), K,
                                np.array(dist))
    assert xs.mean() == pytest.approx(uv_d[0, 0, 0], abs=0.3)
    assert ys.mean() == pytest.approx(uv_d[0, 0, 1], abs=0.3)


def test_noise_and_exposure_follow_the_sensor_model():
    img = np.full((200, 200, 3), 100, np.uint8)
    fx = ImageEffects(exposure_gain=(1.5, 1.5), read_noise=2.0, shot_noise=0.5)
    out = apply_image_effects(img, fx, np.random.default_rng(0), K=K).astype(float)
    assert out.mean() == pytest.approx(150.0, abs=0.2)
    assert out.std() == pytest.approx(math.sqrt(2.0**2 + 0.5**2 * 150.0), rel=0.03)
    sat = apply_image_effects(np.full((8, 8, 3), 200, np.uint8),
                              ImageEffects(exposure_gain=(2.0, 2.0)), np.random.default_rng(0),
                              K=K)
    assert np.all(sat == 255)  # overexposed highlights clip


def test_motion_blur_is_the_image_motion_during_the_exposure():
    # level camera 2 m up moving +x at 1 m/s for 10 ms: the ground slides f v T / Z to -u
    cfg = HandCameraConfig()
    s = state_from_pose(z=2.0)
    s[9] = 1.0
    du, dv = image_motion_px(s, cfg.X_BC, K, 0.01)
    Z = 2.0 - 0.11  # camera 0.11 m below the body origin
    assert du == pytest.approx(-K[0, 0] * 1.0 * 0.01 / Z, rel=1e-6) and dv == pytest.approx(0.0, abs=1e-9)
    # the blurred image of a dot is a streak of that length
    img = np.zeros((64, 64, 3), np.uint8)
    img[32, 32] = 255
    out = apply_image_effects(img, ImageEffects(), np.random.default_rng(0), K=K,
                              blur_px=(10.0, 0.0))
    row = out[32, :, 0].astype(float)
    assert np.count_nonzero(out[:, :, 0]) == np.count_nonzero(row)  # horizontal only
    assert 9 <= np.count_nonzero(row) <= 12
    assert (np.arange(64) * row).sum() / row.sum() == pytest.approx(32.0, abs=0.3)
    # a tumble's 61000 px (camera near the horizon) is clipped to a MAX_BLUR_PX streak;
    # a non-finite motion is not blurred
    from drake_quad.vision.optics import MAX_BLUR_PX
    big = np.zeros((200, 200, 3), np.uint8)
    big[100, 100] = 255
    out = apply_image_effects(big, ImageEffects(), np.random.default_rng(0), K=K,
                              blur_px=(61000.0, 0.0))
    assert np.count_nonzero(out[:, :, 0]) == np.count_nonzero(out[100, :, 0])
    assert MAX_BLUR_PX - 2 <= np.count_nonzero(out[100, :, 0]) <= MAX_BLUR_PX + 2
    out = apply_image_effects(big, ImageEffects(), np.random.default_rng(0), K=K,
                              blur_px=(math.inf, 0.0))
    assert np.array_equal(out, big)


def test_replay_camera_looks_at_the_vehicle_from_the_given_distance_and_elevation():
    from drake_quad.vision.replay_view import replay_camera_pose
    cam, target = replay_camera_pose([15.0, 20.0, 0.15], distance=5.0, elevation_deg=30.0)
    d = cam - target
    assert np.array_equal(target, [15.0, 20.0, 0.15])
    assert np.linalg.norm(d) == pytest.approx(5.0)
    assert math.degrees(math.asin(d[2] / 5.0)) == pytest.approx(30.0)
    with pytest.raises(ValueError, match="distance"):
        replay_camera_pose([0, 0, 0], distance=0.0)
    with pytest.raises(ValueError, match="p_W_vehicle"):
        replay_camera_pose([0, 0])


def test_no_site_clutters_another_sites_clear_disc(tmp_path):
    # The base and a survey point 2.8 m apart (a short mission): each one's clutter radius
    # (5 m) covers the other. Dense decoys and stones; none may lie in the other's clear
    # disc (decoys with their whole extent): a tarp of the base's clutter once covered a
    # capsule and hid it for a whole mission (seed 4036834112).
    from pydrake.geometry import SceneGraph

    from drake_quad.vision.terrain import AddField
    f = FieldConfig(seed=3, decoys_per_site=40, stone_density=2.0, tuft_density=1.0,
                    keep_out_radius=0.5, textured_margin=2.0)
    base, cap = (0.0, 0.0), (2.0, 1.96)
    for layout_seed in range(3):
        layout = AddField(SceneGraph(), f, sites=[base, cap], cap_sites=[cap],
                          cache_dir=tmp_path, layout_seed=layout_seed)
        assert len(layout.decoys) > 60  # few draws skipped: the discs are small
        for kind, x, y, size in layout.decoys:
            assert math.hypot(x - cap[0], y - cap[1]) > 0.5 + size / 2, kind
            assert math.hypot(x - base[0], y - base[1]) > 1.0 + size / 2, kind
        # stones and tufts: centres outside both clear discs
        for x, y, _ in layout.footprints:
            assert math.hypot(x - cap[0], y - cap[1]) > 0.5
            assert math.hypot(x - base[0], y - base[1]) > 1.0


def test_missions_fly_the_realistic_field_unless_a_campaign_asks_for_flat():
    from drake_quad.campaigns.mc_schema import load_montecarlo
    from drake_quad.mission.scenario import MissionScenario, short_scenario

    assert MissionScenario().field.realistic and short_scenario().field.realistic
    for name in ("mc_mission_thesis_wind_imu_aided",
                 "mc_mission_dryden_light_imu_aided"):
        assert load_montecarlo(name).scenario.field.realistic, name
    flat = load_montecarlo("mc_mission_thesis_conditions_imu_aided")
    assert flat.scenario.field == FieldConfig(realistic=False)
