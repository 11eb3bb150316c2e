"""CapsuleVision as a Drake system in a Simulator, and the scene's registered geometry."""

import math

import numpy as np
import pytest
from pydrake.geometry import Box, Cylinder, Role
from pydrake.systems.analysis import Simulator

from drake_quad.vision.camera import HandCameraConfig
from drake_quad.vision.capsule_vision import CapsuleVision
from drake_quad.plants.parameters import CapsuleParams, QuadrotorParams
from drake_quad.vision.capsule_geometry import CapsuleShape
from drake_quad.vision.scene import X_WB_from_state, state_from_pose
from drake_quad.vision.vehicle_shape import VehicleShape
from drake_quad.vision.testbed import MakeVisionTestbed

CAPSULE_XY = (0.35, -0.25)


@pytest.fixture(scope="module")
def bed():
    return MakeVisionTestbed(capsule_xy=CAPSULE_XY, with_vision=True)


def _outputs(bed):
    v = bed.vision
    c = v.GetMyContextFromRoot(bed.context)
    return (v.GetOutputPort("capsule_position_W").Eval(c).copy(),
            v.GetOutputPort("valid").Eval(c)[0], v.GetOutputPort("age").Eval(c)[0],
            v.frames_processed(c))


def _fresh(bed):
    context = bed.diagram.CreateDefaultContext()
    bed.context = context
    bed.set_capsule(CAPSULE_XY)
    return Simulator(bed.diagram, context)


def test_ports_and_no_direct_feedthrough(bed):
    v = bed.vision
    assert [v.get_input_port(i).get_name() for i in range(v.num_input_ports())] == [
        "color_image", "state", "enabled", "frozen"]
    assert [v.get_output_port(i).get_name() for i in range(v.num_output_ports())] == [
        "capsule_position_W", "valid", "age", "confidence"]
    for i in range(v.num_input_ports()):
        for o in range(v.num_output_ports()):
            assert not v.HasDirectFeedthrough(i, o)
    assert bed.diagram.GetSubsystemByName("capsule_vision") is v


def test_detects_at_camera_rate_with_age(bed):
    sim = _fresh(bed)
    bed.set_state(state_from_pose(x=0.1, y=0.05, z=2.0, roll=math.radians(6), yaw=0.4))
    p, valid, age, frames = _outputs(bed)
    assert valid == 0.0 and math.isinf(age) and frames == 0 and np.all(np.isnan(p))
    sim.AdvanceTo(0.35)  # updates at t = 0, 0.1, 0.2, 0.3 (10 Hz)
    p, valid, age, frames = _outputs(bed)
    assert frames == 4 and valid == 1.0
    assert age == pytest.approx(0.05, abs=1e-9)
    assert np.linalg.norm(p[:2] - CAPSULE_XY) < 0.01 and p[2] == 0.0
    sim.AdvanceTo(0.42)
    assert _outputs(bed)[2] == pytest.approx(0.02, abs=1e-9)  # age follows the clock


def test_disabled_means_no_frames_and_held_outputs(bed):
    sim = _fresh(bed)
    bed.set_state(state_from_pose(z=2.0))
    v = bed.vision
    vc = v.GetMyMutableContextFromRoot(sim.get_mutable_context())
    v.GetInputPort("enabled").FixValue(vc, [0.0])
    sim.AdvanceTo(0.55)
    p, valid, age, frames = _outputs(bed)
    assert frames == 0 and valid == 0.0 and math.isinf(age)  # nothing was rendered
    v.GetInputPort("enabled").FixValue(vc, [1.0])
    sim.AdvanceTo(0.65)  # update at 0.6: one frame is not yet a confirmed detection
    p, valid, age, frames = _outputs(bed)
    assert frames == 1 and valid == 0.0 and math.isinf(age)
    sim.AdvanceTo(0.75)  # update at 0.7: two consistent frames (confirm_frames = 2)
    p, valid, age, frames = _outputs(bed)
    assert frames == 2 and valid == 1.0 and age == pytest.approx(0.05, abs=1e-9)
    v.GetInputPort("enabled").FixValue(vc, [0.0])
    sim.AdvanceTo(1.15)
    p2, valid2, age2, frames2 = _outputs(bed)
    assert frames2 == 2 and valid2 == 1.0 and np.array_equal(p2, p)
    assert age2 == pytest.approx(0.45, abs=1e-9)


def test_lost_capsule_clears_valid_keeps_position_and_ages(bed):
    sim = _fresh(bed)
    bed.set_state(state_from_pose(z=1.5))
    sim.AdvanceTo(0.15)
    p, valid, _, _ = _outputs(bed)
    assert valid == 1.0
    bed.set_capsule((30.0, 30.0))  # out of view
    sim.AdvanceTo(0.55)
    p2, valid2, age2, frames2 = _outputs(bed)
    assert valid2 == 0.0 and np.array_equal(p2, p) and frames2 == 6
    assert age2 == pytest.approx(0.45, abs=1e-9)
    c = bed.vision.GetMyContextFromRoot(bed.context)
    assert bed.vision.GetOutputPort("confidence").Eval(c)[0] == 0.0


def test_constructor_validation():
    with pytest.raises(ValueError, match="ground_height"):
        CapsuleVision(ground_height=math.nan)
    with pytest.raises(ValueError, match="K must"):
        CapsuleVision(K=np.eye(2))
    with pytest.raises(ValueError, match="cap_diameter"):
        CapsuleShape(cap_diameter=0.0)


def test_vehicle_geometry_pose_and_dimensions(bed):
    s = state_from_pose(x=1.0, y=2.0, z=3.0, roll=0.1, pitch=-0.2, yaw=0.7)
    bed.set_state(s)
    vg = bed.vehicle
    poses = vg.get_output_port(0).Eval(vg.GetMyContextFromRoot(bed.context))
    X = poses.value(vg.body_frame_id)
    assert X.IsNearlyEqualTo(X_WB_from_state(s), 1e-12)
    inspector = bed.scene_graph.model_inspector()
    z_min, x_max, rotor_r = 0.0, 0.0, []
    for gid in inspector.GetGeometries(vg.body_frame_id, Role.kIllustration):
        shape, X_BG = inspector.GetShape(gid), inspector.GetPoseInFrame(gid)
        if isinstance(shape, Box):
            z_min = min(z_min, X_BG.translation()[2] - shape.height() / 2)
            x_max = max(x_max, X_BG.translation()[0] + shape.width() / 2)
        elif isinstance(shape, Cylinder) and "_rotor" in inspector.GetName(gid):
            rotor_r.append(shape.radius())
            assert np.hypot(*X_BG.translation()[:2]) == pytest.approx(0.45)
    assert z_min == pytest.approx(-0.15)  # skid bottoms 0.15 m below the body origin
    assert x_max == pytest.approx(0.45)  # cross arms reach the rotor axes, l = 0.45 m
    assert rotor_r == [pytest.approx(0.1905)] * 4
    # every geometry but the four (see-through, spinning) rotor discs is also perceived
    perceived = inspector.GetGeometries(vg.body_frame_id, Role.kPerception)
    assert len(inspector.GetGeometries(vg.body_frame_id, Role.kIllustration)) == len(
        perceived) + 4
    assert not any("_rotor" in inspector.GetName(g) for g in perceived)


def test_depth_image_gives_camera_height(bed):
    # an independent check of the mount and the ground plane: depth along the optical axis
    z = 1.8
    bed.set_state(state_from_pose(x=-3.0, z=z))
    cam = bed.cameras["main"]
    depth = cam.depth_image_32F_output_port().Eval(cam.GetMyContextFromRoot(bed.context)).data
    expected = z + HandCameraConfig().p_BC[2]
    assert float(depth[255, 255, 0]) == pytest.approx(expected, abs=2e-3)
    # off-axis pixels see the ground at the same depth Z (planar ground, level camera)
    assert float(depth[40, 470, 0]) == pytest.approx(expected, abs=2e-3)


def test_rendered_dimensions_match_the_plant_parameters():
    assert VehicleShape.from_params(QuadrotorParams()) == VehicleShape()
    a, b = CapsuleShape.from_params(CapsuleParams()), CapsuleShape()
    for f in ("cap_diameter", "cap_thickness", "body_radius", "body_height"):
        assert getattr(a, f) == pytest.approx(getattr(b, f), abs=1e-12), f
    assert CapsuleShape().cap_top_height == pytest.approx(CapsuleParams().body_length)


def test_capsule_geometry_pose_inputs():
    from pydrake.geometry import SceneGraph
    from pydrake.math import RollPitchYaw

    from drake_quad.vision.capsule_geometry import CapsuleGeometry

    sg = SceneGraph()
    fixed = CapsuleGeometry(scene_graph=sg, position=(1.0, 2.0, 0.0), name="c_fixed")
    c = fixed.CreateDefaultContext()
    X = fixed.get_output_port(0).Eval(c).value(fixed.frame_id)
    np.testing.assert_allclose(X.translation(), [1.0, 2.0, 0.0])  # disconnected: fixed position
    fixed.get_input_port(0).FixValue(c, [0.5, -0.5, 0.3])  # a falling capsule
    np.testing.assert_allclose(
        fixed.get_output_port(0).Eval(c).value(fixed.frame_id).translation(), [0.5, -0.5, 0.3])
    tumbling = CapsuleGeometry(scene_graph=sg, pose_size=7, name="c_free")
    c7 = tumbling.CreateDefaultContext()
    q = RollPitchYaw(0.3, -0.2, 1.0).ToQuaternion()
    tumbling.get_input_port(0).FixValue(c7, [q.w(), q.x(), q.y(), q.z(), 1.0, 2.0, 3.0])
    X7 = tumbling.get_output_port(0).Eval(c7).value(tumbling.frame_id)
    np.testing.assert_allclose(X7.rotation().matrix(),
                               RollPitchYaw(0.3, -0.2, 1.0).ToRotationMatrix().matrix(), atol=1e-12)
    np.testing.assert_allclose(X7.translation(), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="pose_size"):
        CapsuleGeometry(scene_graph=sg, pose_size=4, name="c_bad")
