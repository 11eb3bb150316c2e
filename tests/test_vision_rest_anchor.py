"""A resting capsule drawn as anchored geometry (CapsuleGeometry.AnchorAtRest,
vision.rest_anchor): the camera sees the same capsule, the swap follows the capsule's
state of rest in each context alone, and a grasp gives the frame its geometry back."""

import numpy as np
import pytest
from pydrake.geometry import Role, SceneGraph
from pydrake.systems.framework import DiagramBuilder

from drake_quad.vision.camera import AddEyeInHandCamera, AddVtkRenderer, HandCameraConfig
from drake_quad.vision.field import Burial
from drake_quad.vision.rest_anchor import anchored_copies, is_anchored
from drake_quad.vision.capsule_geometry import CapsuleGeometry
from drake_quad.vision.scene import AddGround, RegisterVehicle, VehicleGeometry, state_from_pose

BURIAL = Burial(depth=0.02, tilt=0.2, azimuth=0.7)


def _scene():
    b = DiagramBuilder()
    sg = b.AddNamedSystem("scene_graph", SceneGraph())
    AddVtkRenderer(sg, HandCameraConfig().renderer_name)
    AddGround(sg)
    vehicle = VehicleGeometry.AddToBuilder(
        b, sg, None, registered=[RegisterVehicle(sg, perception=False)])
    capsule = CapsuleGeometry.AddToBuilder(b, sg, name="capsule_0", burial=BURIAL)
    sensor = AddEyeInHandCamera(b, sg, vehicle.body_frame_id, HandCameraConfig())
    diagram = b.Build()
    return diagram, sg, vehicle, capsule, sensor


def _render(diagram, vehicle, sensor, ctx):
    vehicle.get_input_port(0).FixValue(vehicle.GetMyMutableContextFromRoot(ctx),
                                       state_from_pose(x=0.05, y=-0.03, z=0.8, yaw=0.3))
    return sensor.color_image_output_port().Eval(
        sensor.GetMyContextFromRoot(ctx)).data[..., :3].astype(int)


def test_the_anchored_capsule_looks_like_the_one_on_its_frame():
    diagram, sg, vehicle, capsule, sensor = _scene()
    moving, fixed = diagram.CreateDefaultContext(), diagram.CreateDefaultContext()
    for ctx in (moving, fixed):
        capsule.get_input_port(0).FixValue(capsule.GetMyMutableContextFromRoot(ctx),
                                           [0.1, 0.05, 0.0])
    assert capsule.AnchorAtRest(fixed) == 0  # the pose not yet seen twice
    assert capsule.AnchorAtRest(fixed) == 1
    a, b = _render(diagram, vehicle, sensor, moving), _render(diagram, vehicle, sensor, fixed)
    blue = (a[..., 2] > 150) & (a[..., 0] < 60)
    assert blue.sum() > 200  # the cap is in view
    # the same pixels up to the rasteriser's rounding on a few edge pixels
    assert np.mean(np.abs(a - b).max(axis=2) > 40) < 1e-3
    assert np.array_equal(blue, (b[..., 2] > 150) & (b[..., 0] < 60)) or \
        np.sum(blue ^ ((b[..., 2] > 150) & (b[..., 0] < 60))) <= 3


def test_the_swap_follows_rest_and_grasp_in_each_context_alone():
    diagram, sg, vehicle, capsule, sensor = _scene()
    ctx, other = diagram.CreateDefaultContext(), diagram.CreateDefaultContext()
    c_ctx = capsule.GetMyMutableContextFromRoot(ctx)
    sg_ctx = sg.GetMyContextFromRoot(ctx)
    fid = capsule.frame_id
    port = capsule.get_input_port(0)
    port.FixValue(c_ctx, [0.0, 0.0, 0.4])  # carried: on its frame
    assert capsule.AnchorAtRest(ctx) == 0 and not is_anchored(sg, sg_ctx, fid)
    port.FixValue(c_ctx, [0.0, 0.0, -0.1])  # below the ground but moving (carried at the
    for k in range(3):  # base): never anchored
        port.FixValue(c_ctx, [0.01 * k, 0.0, -0.1])
        assert capsule.AnchorAtRest(ctx) == 0 and not is_anchored(sg, sg_ctx, fid)
    port.FixValue(c_ctx, [0.3, -0.2, 0.0])  # at rest: anchored at its (buried) pose once
    assert capsule.AnchorAtRest(ctx) == 0 and not is_anchored(sg, sg_ctx, fid)  # seen twice
    assert capsule.AnchorAtRest(ctx) == 1 and is_anchored(sg, sg_ctx, fid)
    assert capsule.AnchorAtRest(ctx) == 0  # nothing changed: nothing swapped
    X_WS = capsule.get_output_port(0).Eval(c_ctx).value(fid)
    model = sg.model_inspector()
    gids = model.GetGeometries(fid, Role.kPerception)
    copies = anchored_copies(sg, sg_ctx, fid)
    assert len(copies) == len(gids) == 2
    for gid, (_, X_WG) in zip(gids, copies):
        np.testing.assert_allclose(X_WG.GetAsMatrix34(),
                                   (X_WS @ model.GetPoseInFrame(gid)).GetAsMatrix34(),
                                   atol=1e-12)
    assert X_WS.translation()[2] == pytest.approx(-BURIAL.depth)
    inspector = sg.get_query_output_port().Eval(sg_ctx).inspector()
    assert all(inspector.GetPerceptionProperties(g) is None for g in gids)
    assert all(inspector.GetIllustrationProperties(g) is not None for g in gids)
    assert not is_anchored(sg, sg.GetMyContextFromRoot(other), fid)  # its own context only
    port.FixValue(c_ctx, [0.5, -0.2, 0.0])  # at rest elsewhere: released, then anchored
    assert capsule.AnchorAtRest(ctx) == 1 and not is_anchored(sg, sg_ctx, fid)
    assert capsule.AnchorAtRest(ctx) == 1 and is_anchored(sg, sg_ctx, fid)
    X_WS = capsule.get_output_port(0).Eval(c_ctx).value(fid)
    assert X_WS.translation()[0] == pytest.approx(0.5)
    for gid, (_, X_WG) in zip(gids, anchored_copies(sg, sg_ctx, fid)):
        np.testing.assert_allclose(X_WG.GetAsMatrix34(),
                                   (X_WS @ model.GetPoseInFrame(gid)).GetAsMatrix34(),
                                   atol=1e-12)
    port.FixValue(c_ctx, [0.5, -0.2, 0.02])  # grasped: released, perceived again
    assert capsule.AnchorAtRest(ctx) == 1 and not is_anchored(sg, sg_ctx, fid)
    inspector = sg.get_query_output_port().Eval(sg_ctx).inspector()
    assert all(inspector.GetPerceptionProperties(g) is not None for g in gids)
    assert anchored_copies(sg, sg_ctx, fid) == []
