"""The camera of a batch is a width: AddCameraScene of n scene specs (one SceneGraph,
field and camera per sample, one CapsuleVision of width n) gives each sample, bit for bit,
what the same scene of width 1 (the single mission's camera) gives it alone; a disabled or
frozen sample renders nothing; each camera sees only its own sample's capsule; two
contexts of one width-2 diagram, interleaved, give what each gives alone."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import PassThrough

from drake_quad.vision.camera import HandCameraConfig
from drake_quad.vision.camera_scene import AddCameraScene, CameraSceneSpec
from drake_quad.vision.capsule_vision import CapsuleVision
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.scene import state_from_pose
from width import assert_width_matches, column, stack

TICKS = (0.0, 0.1, 0.2, 0.3)  # CapsuleVision's ticks at 10 Hz
OUTPUTS = ("capsule_position_W", "valid", "age", "confidence")


def _spec(site, seed, *, realistic=False, n_capsules=1, camera=HandCameraConfig()):
    return CameraSceneSpec(field=FieldConfig(realistic=realistic), seed=seed,
                           base=(0.0, 0.0), cap_sites=(tuple(site),), n_capsules=n_capsules,
                           release_height=2.0, capsule_mass=0.2, body_radius=0.02,
                           body_length=0.12, camera=camera)


def _camera(specs):
    """(diagram, scene): AddCameraScene of ``specs`` fed by exported inputs ``state``,
    ``estimated_state``, ``capsule_0_position``, ``enabled``, ``frozen`` (all of width
    len(specs)), CapsuleVision's outputs exported."""
    k = len(specs)
    b = DiagramBuilder()
    ports = {}
    for name, size in (("state", 12), ("estimated_state", 12), ("capsule_0_position", 3),
                       ("enabled", 1), ("frozen", 1)):
        p = b.AddNamedSystem(f"{name}_input", PassThrough(size * k))
        b.ExportInput(p.get_input_port(), name)
        ports[name] = p.get_output_port()
    scene = AddCameraScene(b, specs, state_port=ports["state"],
                           estimated_state_port=ports["estimated_state"],
                           capsule_pose_ports=[ports["capsule_0_position"]],
                           enabled_port=ports["enabled"], frozen_port=ports["frozen"])
    for name in OUTPUTS:
        b.ExportOutput(scene.vision.GetOutputPort(name), name)
    return b.Build(), scene


def _poses(site, k, *, z, yaw):
    """True and estimated state at tick k over ``site`` (moving, slightly tilted)."""
    s = state_from_pose(x=site[0] + 0.04 * k - 0.05, y=site[1] - 0.03 * k, z=z - 0.05 * k,
                        roll=0.01 * k, pitch=-0.015, yaw=yaw)
    s[9], s[11] = 0.3, -0.2
    e = s.copy()
    e[6] += 0.02  # the estimate is off by 2 cm in z and 1 cm in x
    e[8] -= 0.01
    return s, e


def _fix(diagram, context, tick):
    """tick: {input name: (k, size) per-sample values}."""
    for name, values in tick.items():
        diagram.GetInputPort(name).FixValue(context, stack(values))


def _record(diagram, scene, context):
    """(discrete state, *outputs) of the vision in ``context`` (copies)."""
    vc = scene.vision.GetMyContextFromRoot(context)
    return (vc.get_discrete_state(0).CopyToVector(),
            *(diagram.GetOutputPort(p).Eval(context).copy() for p in OUTPUTS))


def _run(diagram, scene, script, context=None):
    """The vision's record after each tick of ``script`` (one input dict per tick)."""
    sim = Simulator(diagram, context or diagram.CreateDefaultContext())
    out = []
    for t, tick in zip(TICKS, script):
        _fix(diagram, sim.get_mutable_context(), tick)
        sim.AdvanceTo(t + 0.05)
        out.append(_record(diagram, scene, sim.get_context()))
    return sim, out


def _script(sites, z, yaw, enabled, frozen, capsules=None):
    """Per-tick inputs of len(sites) samples; enabled/frozen: (ticks, k) 0/1."""
    capsules = [np.array([*s, 0.0]) for s in sites] if capsules is None else capsules
    script = []
    for k in range(len(TICKS)):
        poses = [_poses(s, k, z=z[j], yaw=yaw[j]) for j, s in enumerate(sites)]
        script.append({"state": [p[0] for p in poses],
                       "estimated_state": [p[1] for p in poses],
                       "capsule_0_position": capsules,
                       "enabled": [[e] for e in enabled[k]],
                       "frozen": [[f] for f in frozen[k]]})
    return script


def _sample_script(script, j):
    return [{name: [values[j]] for name, values in tick.items()} for tick in script]


def test_width_one_is_the_single_mission_camera():
    """Width 1 (one spec, or a sequence of one): the single mission's systems, names and
    ports; at width 2 one CapsuleVision of width 2 over two sub-diagram scenes."""
    for spec in (_spec((1.0, 1.0), 0, n_capsules=2), [_spec((1.0, 1.0), 0, n_capsules=2)]):
        b = DiagramBuilder()
        scene = AddCameraScene(b, spec)
        assert {s.get_name() for s in b.GetSystems()} == {
            "scene_graph", "quadrotor_geometry", "capsule_0_geometry", "capsule_1_geometry",
            "eye_in_hand_camera", "capsule_vision"}
        v = scene.vision
        assert v.n == 1 and len(scene.capsules) == 2
        assert [v.get_input_port(i).get_name() for i in range(v.num_input_ports())] == [
            "color_image", "state", "enabled", "frozen"]
        assert [v.get_output_port(i).size() for i in range(v.num_output_ports())] == [
            3, 1, 1, 1]
    diagram, scene = _camera([_spec((2.0, 1.5), 7), _spec((-3.0, 4.0), 8)])
    names = {s.get_name() for s in diagram.GetSystems()}
    assert {"scene_graph_0", "scene_graph_1", "eye_in_hand_camera_0", "eye_in_hand_camera_1",
            "quadrotor_geometry", "capsule_0_geometry", "capsule_vision"} <= names
    assert "scene_graph" not in names and "eye_in_hand_camera" not in names
    v = scene.vision
    assert [v.get_input_port(i).get_name() for i in range(v.num_input_ports())] == [
        "color_image_0", "color_image_1", "state", "enabled", "frozen"]
    assert [v.get_output_port(i).size() for i in range(v.num_output_ports())] == [
        6, 2, 2, 2]
    vg = scene.vehicle
    assert vg.get_input_port(0).size() == 24
    assert [vg.get_output_port(j).get_name() for j in range(2)] == [
        "geometry_pose_0", "geometry_pose_1"]
    assert scene.scene_graphs[1] is not scene.scene_graphs[0]
    with pytest.raises(ValueError, match="per-sample"):
        scene.sensor


def test_geometry_systems_pose_each_sample_in_its_scene_graph():
    """Width-2 VehicleGeometry and CapsuleGeometry (sample 1 buried): sample j's pose in
    SceneGraph j equals the width-1 system's for that sample (X_WB from the state's
    column j, the burial applied to sample 1 only)."""
    from pydrake.geometry import SceneGraph

    from drake_quad.vision.field import Burial
    from drake_quad.vision.capsule_geometry import CapsuleGeometry
    from drake_quad.vision.scene import VehicleGeometry, X_WB_from_state

    states = [state_from_pose(x=1.0, y=2.0, z=3.0, roll=0.1, yaw=0.7),
              state_from_pose(x=-4.0, z=1.5, pitch=-0.2)]
    burial = Burial(depth=0.02, tilt=0.1, azimuth=0.5)
    caps = [[0.5, -0.5, 0.0], [1.5, 2.5, 0.0]]
    vg = VehicleGeometry(scene_graph=[SceneGraph(), SceneGraph()])
    cg = CapsuleGeometry(scene_graph=[SceneGraph(), SceneGraph()], burial=[None, burial])
    vc, cc = vg.CreateDefaultContext(), cg.CreateDefaultContext()
    vg.get_input_port(0).FixValue(vc, stack(states))
    cg.get_input_port(0).FixValue(cc, stack(caps))
    for j in range(2):
        X = vg.get_output_port(j).Eval(vc).value(vg.body_frame_ids[j])
        assert X.IsExactlyEqualTo(X_WB_from_state(states[j]))
        one = CapsuleGeometry(scene_graph=SceneGraph(), burial=[None, burial][j])
        oc = one.CreateDefaultContext()
        one.get_input_port(0).FixValue(oc, caps[j])
        want = one.get_output_port(0).Eval(oc).value(one.frame_id)
        assert cg.get_output_port(j).Eval(cc).value(cg.frame_ids[j]).IsExactlyEqualTo(want)
    np.testing.assert_array_equal(  # sample 0 upright at its position, sample 1 buried
        cg.get_output_port(0).Eval(cc).value(cg.frame_ids[0]).translation(), caps[0])
    assert cg.get_output_port(1).Eval(cc).value(cg.frame_ids[1]).translation()[2] == \
        pytest.approx(-burial.depth)


def test_width_matches_the_shared_check():
    """tests/width.py's check on two flat scenes (different sites and seeds) held at fixed
    poses for four camera ticks: outputs and CapsuleVision's discrete state per sample."""
    sites = [(2.0, 1.5), (-3.0, 4.0)]
    specs = [_spec(sites[0], 7), _spec(sites[1], 913)]
    poses = [_poses(s, 1, z=1.6 + 0.4 * j, yaw=0.7 * j) for j, s in enumerate(sites)]

    def compare(batch, bctx, single, sctx, j):
        got = batch.GetSubsystemByName("capsule_vision").GetMyContextFromRoot(bctx)
        want = single.GetSubsystemByName("capsule_vision").GetMyContextFromRoot(sctx)
        np.testing.assert_array_equal(column(got.get_discrete_state(0).value(), j, 2),
                                      want.get_discrete_state(0).value())

    assert_width_matches(
        lambda samples: _camera([specs[j] for j in samples])[0], 2,
        inputs={"state": [p[0] for p in poses], "estimated_state": [p[1] for p in poses],
                "capsule_0_position": [[*s, 0.0] for s in sites], "enabled": [[1.0], [1.0]],
                "frozen": [[0.0], [0.0]]},
        advance=0.35, time_step=0.01, compare_extra=compare)


def test_each_sample_equals_its_scene_alone():
    """A flat and a realistic field (own sites, poses, seeds, image effects, burial);
    sample 1 off at tick 2, sample 0 frozen from tick 3: after every tick each sample's
    CapsuleVision state and outputs equal the width-1 scene's bit for bit (NaN == NaN),
    and a frame is counted only at an enabled, unfrozen tick."""
    sites = [(2.0, 1.5), (1.0, -2.5)]
    specs = [_spec(sites[0], 7), _spec(sites[1], 2026, realistic=True)]
    enabled = np.ones((len(TICKS), 2))
    enabled[2, 1] = 0.0
    frozen = np.zeros((len(TICKS), 2))
    frozen[3, 0] = 1.0
    script = _script(sites, z=(1.6, 1.2), yaw=(0.0, -1.9), enabled=enabled, frozen=frozen)
    diagram, scene = _camera(specs)
    sim, got = _run(diagram, scene, script)
    for j in range(2):
        d1, s1 = _camera([specs[j]])
        _, want = _run(d1, s1, _sample_script(script, j))
        for k in range(len(TICKS)):
            for what, a, b in zip(("state",) + OUTPUTS, got[k], want[k]):
                assert np.array_equal(column(a, j, 2), b, equal_nan=True), (j, k, what)
        ticks = int(((enabled[:, j] > 0.5) & (frozen[:, j] < 0.5)).sum())
        assert scene.vision.frames_processed(
            scene.vision.GetMyContextFromRoot(sim.get_context()), j) == ticks
    valid, position = got[2][2], got[2][1].reshape(3, 2)
    assert valid.tolist() == [1.0, 1.0]  # both caps were found: the comparison means it
    for j in range(2):
        assert np.hypot(*(position[:2, j] - sites[j])) < 0.05
    # sample 0 froze at tick 3: its state held; sample 1 rendered again
    assert np.array_equal(column(got[3][0], 0, 2), column(got[2][0], 0, 2), equal_nan=True)


def test_each_sample_renders_its_scene_alone_pixel_for_pixel():
    """Two realistic fields (own seeds, sites, burials): at eight poses over each cap,
    every sample's colour image equals the width-1 scene's, pixel for pixel (the
    renderer's draw order, and with it the edge pixels, must not change with the
    width)."""
    sites = [(1.0, -2.5), (-2.0, 3.0)]
    specs = [_spec(sites[0], 2026, realistic=True), _spec(sites[1], 77, realistic=True)]
    rng = np.random.default_rng(3)
    poses = [[state_from_pose(x=s[0] + rng.uniform(-0.2, 0.2), y=s[1] + rng.uniform(-0.2, 0.2),
                              z=rng.uniform(0.6, 1.8), roll=rng.uniform(-0.1, 0.1),
                              yaw=rng.uniform(-3.0, 3.0)) for s in sites] for _ in range(8)]
    caps = [[*s, 0.0] for s in sites]

    def images(diagram, scene, samples):
        ctx = diagram.CreateDefaultContext()
        diagram.GetInputPort("capsule_0_position").FixValue(
            ctx, stack([caps[j] for j in samples]))
        out = []
        for states in poses:
            diagram.GetInputPort("state").FixValue(ctx, stack([states[j] for j in samples]))
            out.append([s.color_image_output_port().Eval(s.GetMyContextFromRoot(ctx)).data
                        .copy() for s in scene.sensors])
        return out

    batch = images(*_camera(specs), [0, 1])
    for j in range(2):
        alone = images(*_camera([specs[j]]), [j])
        for k in range(len(poses)):
            assert np.array_equal(batch[k][j], alone[k][0]), (j, k)


def test_each_camera_sees_only_its_own_capsule():
    """Sample 0's capsule lies under both vehicles; sample 1's is 20 m away: sample 0
    finds its capsule, sample 1's camera (same pose) sees bare ground; a sample never
    enabled renders no frame and keeps its initial outputs."""
    a = (2.0, 1.5)
    diagram, scene = _camera([_spec(a, 7), _spec(a, 8), _spec(a, 9)])
    capsules = [np.array([*a, 0.0]), np.array([a[0] + 20.0, a[1], 0.0]),
                np.array([*a, 0.0])]
    on = [[1.0, 1.0, 0.0]] * len(TICKS)
    sim, got = _run(diagram, scene, _script([a, a, a], z=(1.5,) * 3, yaw=(0.0,) * 3,
                                            enabled=on, frozen=np.zeros((4, 3)),
                                            capsules=capsules))
    vc = scene.vision.GetMyContextFromRoot(sim.get_context())
    assert [scene.vision.frames_processed(vc, j) for j in range(3)] == [4, 4, 0]
    _, pos, valid, age, _ = got[-1]
    assert valid.tolist() == [1.0, 0.0, 0.0]
    assert np.hypot(*(pos.reshape(3, 3)[:2, 0] - a)) < 0.05
    assert np.isinf(age[1:]).all() and np.isnan(pos.reshape(3, 3)[:, 2]).all()


def test_two_contexts_interleaved_equal_each_alone():
    """One width-2 diagram (a flat and a realistic field), two contexts with different
    flights stepped tick by tick in turn: each gives, bit for bit, what a fresh context of
    the same diagram gives alone."""
    sites = [(2.0, 1.5), (1.0, -2.5)]
    diagram, scene = _camera([_spec(sites[0], 7), _spec(sites[1], 2026, realistic=True)])
    on = np.ones((len(TICKS), 2))
    off = np.zeros((len(TICKS), 2))
    scripts = [_script(sites, z=(1.6, 1.2), yaw=(0.0, -1.9), enabled=on, frozen=off),
               _script(sites, z=(1.3, 1.5), yaw=(0.4, 0.9), enabled=on, frozen=off)]
    sims = [Simulator(diagram, diagram.CreateDefaultContext()) for _ in scripts]
    interleaved = [[], []]
    for k, t in enumerate(TICKS):
        for i, sim in enumerate(sims):
            _fix(diagram, sim.get_mutable_context(), scripts[i][k])
            sim.AdvanceTo(t + 0.05)
            interleaved[i].append(_record(diagram, scene, sim.get_context()))
    for i, script in enumerate(scripts):
        _, alone = _run(diagram, scene, script)
        for k in range(len(TICKS)):
            for what, a, b in zip(("state",) + OUTPUTS, interleaved[i][k], alone[k]):
                assert np.array_equal(a, b, equal_nan=True), (i, k, what)
    # the two flights differ (the comparison is not of equal runs)
    assert not np.array_equal(interleaved[0][-1][0], interleaved[1][-1][0], equal_nan=True)


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="rate_hz|camera"):
        AddCameraScene(DiagramBuilder(), [_spec((0, 0), 0),
                                          _spec((0, 0), 1, camera=HandCameraConfig(rate_hz=5.0))])
    with pytest.raises(ValueError, match="n_capsules"):
        AddCameraScene(DiagramBuilder(), [_spec((0, 0), 0), _spec((0, 0), 1, n_capsules=2)])
    with pytest.raises(ValueError, match="spec"):
        AddCameraScene(DiagramBuilder(), [])
    with pytest.raises(ValueError, match="CapsuleVision.n"):
        CapsuleVision(n=0)
    with pytest.raises(ValueError, match="seed"):
        CapsuleVision(n=2, seed=[1, 2, 3])
    with pytest.raises(ValueError, match="burial_depth"):
        CapsuleVision(n=2, burial_depth=[0.0, 1.0])
    with pytest.raises(ValueError, match="sample index"):
        CapsuleVision(n=2).frames_processed(CapsuleVision(n=2).CreateDefaultContext(), 2)


def test_resting_capsules_are_anchored_in_their_own_sample_scene():
    """AnchorRestingCapsules anchors a resting capsule in its own sample's SceneGraph
    context only, releases it when it leaves the ground; the vehicles are out of the
    renderer and each realistic sample draws its own sun's vehicle shadow."""
    from pydrake.geometry import Role

    from drake_quad.vision.camera_scene import AnchorRestingCapsules
    from drake_quad.vision.rest_anchor import is_anchored

    sites = [(2.0, 1.5), (1.0, -2.5)]
    diagram, scene = _camera([_spec(sites[0], 7, realistic=True),
                              _spec(sites[1], 2026, realistic=True)])
    ctx = diagram.CreateDefaultContext()
    cap = scene.capsules[0]

    def anchored():
        return [is_anchored(sg, sg.GetMyContextFromRoot(ctx), cap.frame_ids[j])
                for j, sg in enumerate(scene.scene_graphs)]

    port = diagram.GetInputPort("capsule_0_position")
    port.FixValue(ctx, stack([[*sites[0], 0.0], [*sites[1], 0.4]]))
    assert AnchorRestingCapsules(diagram, ctx) == 0  # a resting pose is seen twice first
    assert AnchorRestingCapsules(diagram, ctx) == 1 and anchored() == [True, False]
    port.FixValue(ctx, stack([[*sites[0], 0.3], [*sites[1], 0.0]]))
    assert AnchorRestingCapsules(diagram, ctx) == 1 and anchored() == [False, False]
    assert AnchorRestingCapsules(diagram, ctx) == 1 and anchored() == [False, True]
    for j, sg in enumerate(scene.scene_graphs):
        assert not sg.model_inspector().GetGeometries(scene.vehicle.body_frame_ids[j],
                                                      Role.kPerception)
    shadows = [e.vehicle_shadow for e in scene.vision._effects]
    assert all(s is not None for s in shadows)
    assert shadows[0].direction_W != shadows[1].direction_W  # each field's own sun
