"""The vehicle's shadow as an image effect (vision.vehicle_shadow) against the same shadow
rendered by RenderEngineVtk (the vehicle's solids given to the renderer, a fine shadow
map): the same pixels (intersection over union) and the same darkening, at 1, 2 and 5 m;
and the eye-in-hand camera never sees the vehicle itself (only its shadow)."""

import dataclasses

import numpy as np
import pytest
from pydrake.geometry import Role, SceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig, camera_intrinsics
from drake_quad.vision.field import FieldConfig, Sun
from drake_quad.vision.scene import VehicleGeometry, X_WB_from_state, state_from_pose
from drake_quad.vision.terrain import AddField
from drake_quad.vision.vehicle_shadow import VehicleShadow, apply_shadow

CAM = HandCameraConfig()
SUN = Sun(elevation_deg=70.0, azimuth_deg=30.0)


@pytest.fixture(scope="module")
def scene():
    # the realistic field's textured ground without clutter, the sun at 70 deg (the shadow
    # in view at 5 m) and a fine map over a 20 m ground (2.4 mm texels: the reference's
    # edges are sharp)
    f = FieldConfig(sun_elevation=[70.0, 70.0], stone_density=0.0, tuft_density=0.0,
                    decoys_per_site=0, shadow_map_size=8192)
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    sun = AddField(sg, f, sites=[(0.0, 0.0)], ground_size=20.0).sun
    vehicle = VehicleGeometry.AddToBuilder(b, sg, None)
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, CAM)
    diagram = b.Build()
    shadowed, plain = diagram.CreateDefaultContext(), diagram.CreateDefaultContext()
    sg_ctx = sg.GetMyMutableContextFromRoot(plain)
    for gid in sg.model_inspector().GetGeometries(vehicle.body_frame_id, Role.kPerception):
        sg.RemoveRole(sg_ctx, vehicle.source_id, gid, Role.kPerception)
    K = camera_intrinsics(CAM)
    return dict(f=f, vehicle=vehicle, sensor=sensor, sg=sg, contexts=(shadowed, plain), K=K,
                shadow=VehicleShadow.from_field(f, sun))


def _state(h):
    return state_from_pose(x=0.2, y=-0.1, z=h, roll=0.03, pitch=-0.04, yaw=0.5)


def _render(scene, ctx, s, image="color"):
    v = scene["vehicle"]
    v.get_input_port(0).FixValue(v.GetMyMutableContextFromRoot(ctx), s)
    port = (scene["sensor"].color_image_output_port() if image == "color"
            else scene["sensor"].label_image_output_port())
    return port.Eval(scene["sensor"].GetMyContextFromRoot(ctx)).data.copy()


def _full_mask(scene, s):
    X_WB = X_WB_from_state(s)
    m = scene["shadow"].mask(X_WB, X_WB @ CAM.X_BC, scene["K"], CAM.width, CAM.height)
    full = np.zeros((CAM.height, CAM.width), np.float32)
    if m is not None:
        mm, y0, x0 = m
        full[y0:y0 + mm.shape[0], x0:x0 + mm.shape[1]] = mm
    return full


# The least intersection over union at each height (at 5 m the arms' and struts' shadows
# are 1.3-2.6 px wide: one pixel row along an edge is a fifth of an arm's area).
MIN_IOU = {1.0: 0.9, 2.0: 0.9, 5.0: 0.9}


@pytest.mark.parametrize("height", [1.0, 2.0, 5.0])
def test_the_drawn_shadow_covers_the_rendered_one(scene, height):
    s = _state(height)
    shadowed, plain = (_render(scene, c, s)[..., :3].astype(float) for c in scene["contexts"])
    ratio = (shadowed + 1.0) / (plain + 1.0)
    mask = _full_mask(scene, s)
    shade = np.asarray(scene["shadow"].shade_rgb)
    rendered = ratio.mean(axis=2) < 0.5 * (1.0 + shade.mean())  # half-way into the shadow
    drawn = mask > 0.5
    assert rendered.sum() > 150  # the shadow is in view
    iou = (rendered & drawn).sum() / (rendered | drawn).sum()
    assert iou >= MIN_IOU[height], f"IoU {iou:.3f} at {height} m"
    core = mask > 0.99
    for c in range(3):  # the darkening inside the shadow, channel by channel (the rendered
        # one varies by +-0.05 with the height: the map's filtering)
        assert np.median(ratio[..., c][core & rendered]) == pytest.approx(shade[c], abs=0.06)
    # the effect applied to the unshadowed frame gives the rendered frame inside the shadow
    img = plain.astype(np.float32)
    apply_shadow(img, (mask, 0, 0), shade)
    err = np.abs(img - shadowed).max(axis=2)[core & rendered]
    assert np.median(err) <= 8.0  # [DN] of 255


def test_the_camera_never_sees_the_vehicle(scene):
    # labels of the vehicle's solids (perceived in the first context)
    sg, v = scene["sg"], scene["vehicle"]
    inspector = sg.model_inspector()
    labels = {int(inspector.GetPerceptionProperties(g).GetProperty("label", "id"))
              for g in inspector.GetGeometries(v.body_frame_id, Role.kPerception)}
    assert labels
    rng = np.random.default_rng(4)
    for h in (0.3, 1.0, 3.0):
        s = state_from_pose(z=h, roll=rng.uniform(-0.5, 0.5), pitch=rng.uniform(-0.5, 0.5),
                            yaw=rng.uniform(-3, 3))
        seen = set(np.unique(_render(scene, scene["contexts"][0], s, "label")).tolist())
        assert not (seen & labels)


def test_no_sun_or_no_shadows_draws_nothing():
    assert VehicleShadow.from_field(FieldConfig(), None) is None
    assert VehicleShadow.from_field(FieldConfig(shadows=False), SUN) is None
    assert VehicleShadow.from_field(FieldConfig(realistic=False), SUN) is None


def _ground_shadow(shadow, X_WB, d):
    """The drawn shadow seen by a camera straight above the ground at 10 m (f = 1000 px),
    and the pixel -> ground (x, y) scale [m/px]."""
    from pydrake.math import RigidTransform, RollPitchYaw
    K = np.array([[1000.0, 0, 400], [0, 1000.0, 400], [0, 0, 1]])
    X_WC = RigidTransform(RollPitchYaw(np.pi, 0, 0), [0.0, 0.0, 10.0])
    m = shadow.mask(X_WB, X_WC, K, 800, 800)
    full = np.zeros((800, 800), np.float32)
    mm, y0, x0 = m
    full[y0:y0 + mm.shape[0], x0:x0 + mm.shape[1]] = mm
    return full, 10.0 / 1000.0


@pytest.mark.parametrize("elevation", [40.0, 70.0])
def test_the_shadow_falls_away_from_the_sun_at_the_size_of_the_vehicle(elevation):
    # parallel rays: the level vehicle's shadow on the ground is its own plan view, shifted
    # by z / tan(e) away from the sun's azimuth, the same size at every height
    from pydrake.math import RigidTransform, RollPitchYaw
    sun = Sun(elevation_deg=elevation, azimuth_deg=30.0)
    shadow = dataclasses.replace(VehicleShadow.from_field(FieldConfig(), sun),
                                 sun_diameter_rad=0.0)
    d = sun.direction_W
    a = d[:2] / np.hypot(d[0], d[1])
    areas = []
    for h in (1.0, 3.0):
        X_WB = RigidTransform(RollPitchYaw(0, 0, 0.3), [0.0, 0.0, h])
        full, scale = _ground_shadow(shadow, X_WB, d)
        ys, xs = np.nonzero(full > 0.5)
        areas.append(full.sum() * scale**2)
        # the hub's shadow (its centre at the body's height, the mask's densest part) lies
        # along the sun's travel direction a, h / tan(e) from below the body
        gx, gy = (xs + 0.5 - 400) * scale, -(ys + 0.5 - 400) * scale  # image right +x, up +y
        hub = (np.abs(gx - h / np.tan(np.radians(elevation)) * a[0]) < 0.05) & (
            np.abs(gy - h / np.tan(np.radians(elevation)) * a[1]) < 0.05)
        assert hub.sum() * scale**2 == pytest.approx(0.1**2, rel=0.05)  # within the 0.14 m hub
        # the arm along body x, yawed by 0.3: its shadow's extent along that axis is 0.9 m
        along = gx * np.cos(0.3) + gy * np.sin(0.3)
        across = -gx * np.sin(0.3) + gy * np.cos(0.3)
        c_along, c_across = (h / np.tan(np.radians(elevation))
                             * np.array([a[0] * np.cos(0.3) + a[1] * np.sin(0.3),
                                         -a[0] * np.sin(0.3) + a[1] * np.cos(0.3)]))
        on_arm = np.abs(across - c_across) < 0.01
        extent = (along[on_arm] - c_along)
        assert extent.max() == pytest.approx(0.45, abs=0.02)
        assert extent.min() == pytest.approx(-0.45, abs=0.02)
    assert areas[0] == pytest.approx(areas[1], rel=0.01)  # the same size at 1 and 3 m
