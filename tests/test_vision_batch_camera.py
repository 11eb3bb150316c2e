"""BatchCameraVision (vision.batch_camera) against the single mission's camera scene
(vision.camera_scene.AddCameraScene, as MakeMissionDiagram builds it): the same renders
and CapsuleVision updates per sample (exact equality: same renderer, same inputs), a
disabled sample renders nothing, each sample sees only its own capsule."""

import time

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_quad.vision.batch_camera import BatchCameraVision, capsule_positions_vector
from drake_quad.vision.camera import HandCameraConfig
from drake_quad.vision.camera_scene import AddCameraScene, CameraSceneSpec
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.scene import state_from_pose

TICKS = (0.0, 0.1, 0.2, 0.3)  # CapsuleVision's ticks at 10 Hz


def _spec(site, seed, *, realistic=False, n_capsules=1, camera=HandCameraConfig()):
    return CameraSceneSpec(field=FieldConfig(realistic=realistic), seed=seed, base=(0.0, 0.0),
                           cap_sites=(tuple(site),), n_capsules=n_capsules,
                           release_height=2.0, capsule_mass=0.2, body_radius=0.02,
                           body_length=0.12, camera=camera)


def _poses(site, k, *, z, yaw):
    """True and estimated state at tick k over ``site`` (moving, slightly tilted)."""
    s = state_from_pose(x=site[0] + 0.04 * k - 0.05, y=site[1] - 0.03 * k, z=z - 0.05 * k,
                        roll=0.01 * k, pitch=-0.015, yaw=yaw)
    s[9], s[11] = 0.3, -0.2
    e = s.copy()
    e[6] += 0.02  # the estimate is off by 2 cm in z and 1 cm in x
    e[8] -= 0.01
    return s, e


def _single_run(spec, inputs, enabled):
    """The single scene's CapsuleVision over TICKS; inputs[k] = (state, estimate, caps)."""
    b = DiagramBuilder()
    scene = AddCameraScene(b, spec)
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    vis = scene.vision
    v_ctx = vis.GetMyMutableContextFromRoot(ctx)
    out = []
    for k, t in enumerate(TICKS):
        s, e, caps = inputs[k]
        scene.vehicle.get_input_port(0).FixValue(scene.vehicle.GetMyMutableContextFromRoot(ctx),
                                                 s)
        for i, g in enumerate(scene.capsules):
            g.get_input_port(0).FixValue(g.GetMyMutableContextFromRoot(ctx),
                                         caps[3 * i:3 * i + 3])
        vis.GetInputPort("state").FixValue(v_ctx, e)
        vis.GetInputPort("enabled").FixValue(v_ctx, [float(enabled[k])])
        sim.AdvanceTo(t + 0.05)
        out.append((v_ctx.get_discrete_state(0).CopyToVector(),
                    *(vis.GetOutputPort(p).Eval(v_ctx).copy()
                      for p in ("capsule_position_W", "valid", "age"))))
    return out


def _batch_run(batch, inputs, enabled, after_tick=None):
    """inputs[k][j] = (state, estimate, caps) of sample j; enabled[k] (N,);
    after_tick(k) is called after tick k."""
    n = batch.num_samples
    sim = Simulator(batch)
    ctx = sim.get_mutable_context()
    out = []
    for k, t in enumerate(TICKS):
        cols = inputs[k]
        batch.GetInputPort("state").FixValue(ctx, np.stack([c[0] for c in cols], 1).ravel())
        batch.GetInputPort("estimated_state").FixValue(
            ctx, np.stack([c[1] for c in cols], 1).ravel())
        batch.GetInputPort("capsule_positions").FixValue(
            ctx, np.stack([c[2] for c in cols], 1).ravel())
        batch.GetInputPort("enabled").FixValue(ctx, np.asarray(enabled[k], float))
        sim.AdvanceTo(t + 0.05)
        if after_tick is not None:
            after_tick(k)
        out.append((ctx.get_discrete_state(0).CopyToVector().reshape(-1, n),
                    *(batch.GetOutputPort(p).Eval(ctx).reshape(-1, n).copy()
                      for p in ("capsule_position_W", "valid", "age"))))
    return sim, out


def test_batch_equals_single_scenes():
    """Three samples (two flat fields, one realistic; different sites, poses, seeds; sample
    1 off at tick 2; sample 0's scene released after tick 1 and rebuilt): every tick's CapsuleVision state and outputs equal the single
    scene's bit for bit (np.array_equal, NaN == NaN)."""
    sites = [(2.0, 1.5), (-3.0, 4.0), (1.0, -2.5)]
    specs = [_spec(sites[0], 7), _spec(sites[1], 913), _spec(sites[2], 2026, realistic=True)]
    z, yaw = (1.6, 2.2, 1.2), (0.0, 0.7, -1.9)
    enabled = np.ones((len(TICKS), 3))
    enabled[2, 1] = 0.0
    per = [[(*_poses(sites[j], k, z=z[j], yaw=yaw[j]), np.array([*sites[j], 0.0]))
            for j in range(3)] for k in range(len(TICKS))]
    batch = BatchCameraVision(specs)
    sim, got = _batch_run(batch, per, enabled,
                          after_tick=lambda k: batch.release_scene(0) if k == 1 else None)
    for j in range(3):
        ref = _single_run(specs[j], [per[k][j] for k in range(len(TICKS))], enabled[:, j])
        for k in range(len(TICKS)):
            for a, b in zip(got[k], ref[k]):
                assert np.array_equal(a[:, j], b, equal_nan=True), (j, k, a[:, j], b)
        assert batch.frames_rendered(sim.get_context(), j) == int(enabled[:, j].sum())
        assert got[-1][2][0, j] == 1.0  # the capsule was found (the comparison means it)
        assert np.hypot(*(got[-1][1][:2, j] - sites[j])) < 0.05


def test_disabled_sample_renders_nothing():
    """Sample 1 never enabled: no scene built, no frame, outputs at their initial values."""
    sites = [(2.0, 1.5), (-1.0, 0.5)]
    batch = BatchCameraVision([_spec(s, 7 + j) for j, s in enumerate(sites)])
    per = [[(*_poses(s, k, z=1.5, yaw=0.0), np.array([*s, 0.0])) for s in sites]
           for k in range(len(TICKS))]
    sim, got = _batch_run(batch, per, [[1.0, 0.0]] * len(TICKS))
    ctx = sim.get_context()
    assert batch.frames_rendered(ctx, 0) == len(TICKS)
    assert batch.frames_rendered(ctx, 1) == 0
    assert batch.scene_built(0) and not batch.scene_built(1)
    _, pos, valid, age = got[-1]
    assert valid[0].tolist() == [1.0, 0.0]
    assert np.all(np.isnan(pos[:, 1])) and age[0, 1] == np.inf


def test_each_sample_sees_only_its_own_capsule():
    """Sample 0's capsule lies under both vehicles; sample 1's is 20 m away: sample 0 finds
    its capsule, sample 1's camera (same pose) sees bare ground."""
    a = (2.0, 1.5)
    batch = BatchCameraVision([_spec(a, 7), _spec(a, 8)])
    per = [[(*_poses(a, k, z=1.5, yaw=0.0), np.array([*a, 0.0])),
            (*_poses(a, k, z=1.5, yaw=0.0), np.array([a[0] + 20.0, a[1], 0.0]))]
           for k in range(len(TICKS))]
    sim, got = _batch_run(batch, per, [[1.0, 1.0]] * len(TICKS))
    assert [batch.frames_rendered(sim.get_context(), j) for j in (0, 1)] == [4, 4]
    _, pos, valid, age = got[-1]
    assert valid[0].tolist() == [1.0, 0.0]
    assert np.hypot(*(pos[:2, 0] - a)) < 0.05 and age[0, 1] == np.inf


def test_construction_is_lazy_and_checked():
    """64 samples build no scene until a tick enables them (cheap to construct); the
    layout helper and the constructor's checks."""
    t0 = time.perf_counter()
    batch = BatchCameraVision([_spec((0.1 * j, 1.0), j) for j in range(64)])
    assert time.perf_counter() - t0 < 2.0
    assert not any(batch.scene_built(j) for j in range(64))
    assert batch.GetInputPort("capsule_positions").size() == 3 * 64
    # (N, n_caps, 3) -> entry 3 i + k of sample j at (3 i + k) N + j.
    p = np.arange(2 * 2 * 3, dtype=float).reshape(2, 2, 3)
    v = capsule_positions_vector(p)
    assert v[(3 * 1 + 2) * 2 + 1] == p[1, 1, 2]
    b = DiagramBuilder()
    scene = AddCameraScene(b, _spec((1.0, 1.0), 0, n_capsules=2))
    assert {s.get_name() for s in b.GetSystems()} == {
        "scene_graph", "quadrotor_geometry", "capsule_0_geometry", "capsule_1_geometry",
        "eye_in_hand_camera", "capsule_vision"}
    assert scene.vision.get_name() == "capsule_vision" and len(scene.capsules) == 2
    with pytest.raises(ValueError, match="rate_hz"):
        BatchCameraVision([_spec((0, 0), 0), _spec((0, 0), 1, camera=HandCameraConfig(rate_hz=5.0))])
    with pytest.raises(ValueError, match="n_capsules"):
        BatchCameraVision([_spec((0, 0), 0), _spec((0, 0), 1, n_capsules=2)])
    with pytest.raises(ValueError, match="specs"):
        BatchCameraVision([])
