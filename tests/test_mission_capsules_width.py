"""SensorCapsules at a batch width k: each sample of a width-k block gets
exactly (bit for bit) what the width-1 block gives that sample alone
(tests/width.py: assert_width_matches, plus the capsule records per
sample), through release, fall, impact, grasp, coupled, breakout, reload
and unload (three layouts, capsule parameters and worlds); a frozen
sample's capsules hold mid-fall while the others go on; two contexts of one
capsule block simulated interleaved end where each alone ends (all
run-time state in the Context).
"""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder

from drake_quad.mission.capsules.sensor_capsules import SensorCapsules
from drake_quad.mission.capsules.physics import (
    CapsuleLayout, CapsuleStatus, CapsuleWorld, hand_position)
from drake_quad.plants.parameters import CapsuleParams
from width import assert_width_matches, column
from scripted_mission import ScriptedSignals

_CAPSULE_PARAMS = [CapsuleParams(),
                   CapsuleParams(mass=0.3, drag_coefficient=1.2),
                   CapsuleParams(mass=0.15, attach_depth=0.3)]
_WORLDS = [CapsuleWorld(), CapsuleWorld(breakout_height=0.1),
           CapsuleWorld(breakout_height=0.2, coupling_force=1.5)]
# Sample 2 has capsule 1 on the ground from the start.
_GROUND_2 = (0.8, -0.5)
_LAYOUTS = [
    CapsuleLayout(count=3, in_hand=1, rack_xy=(-1.0, -1.0)),
    CapsuleLayout(count=3, in_hand=1, rack_xy=(2.0, 0.5)),
    CapsuleLayout(count=3, initial_positions=(None, _GROUND_2, None),
                  in_hand=1, rack_xy=(0.0, 3.0))]
_HOVER = [dict(z=2.0, x=0.5, y=0.2, phi=0.0, vx=0.0),
          dict(z=2.5, x=-1.0, y=1.0, phi=0.06, vx=0.0),
          dict(z=3.0, x=1.5, y=-0.5, phi=-0.03, vx=0.3)]
_SKID = 0.15
# The width: one sample per layout.
K = len(_LAYOUTS)


def _hover_state(j):
    h = _HOVER[j]
    x = np.zeros(12)
    x[0], x[6], x[8], x[10], x[9] = h["phi"], h["z"], h["x"], h["y"], h["vx"]
    return x


def _landing_xy(j):
    """Where sample j lands to grasp: 3 cm off the capsule it dropped
    (straight below the hand: zero horizontal velocity), or next to the
    capsule lying there from the start (sample 2)."""
    if j == 2:
        return _GROUND_2[0] + 0.05, _GROUND_2[1]
    hx, hy, _ = hand_position(_hover_state(j),
                              _CAPSULE_PARAMS[j].attach_depth)
    return hx + 0.03, hy - 0.02


def _vehicle(t, j):
    if t < 1.2:                       # hover, release at 0.2 s
        return _hover_state(j)
    x = np.zeros(12)
    if t < 2.0:                       # landed at the capsule
        x[6], (x[8], x[10]) = _SKID, _landing_xy(j)
    elif t < 3.0:                     # climb at 0.5 m/s
        x[6], (x[8], x[10]) = _SKID + 0.5 * (t - 2.0), _landing_xy(j)
        x[7] = 0.5
    else:                             # landed at the base
        x[6], x[8], x[10] = _SKID, 0.0, 0.0
    return x


def _step(t, t0):
    return 1.0 if t >= t0 else 0.0


def _gripper(t, j):
    # Closed, opened to land over the capsule, closed at 1.5 s; sample 2
    # (arm still retracted then) opens and closes again at 1.8 s.
    if j == 2:
        return [1.0 - _step(t, 1.3) + _step(t, 1.5) - _step(t, 1.7)
                + _step(t, 1.8)]
    return [1.0 - _step(t, 1.3) + _step(t, 1.5)]


_CAPSULE_SIGNALS = {
    "state": (12, _vehicle),
    "release": (1, lambda t, j: [_step(t, 0.2 + 0.01 * j)]),
    "gripper_command": (1, _gripper),
    "arm_state": (2, lambda t, j: [0.1 * _step(t, 1.75 if j == 2 else 1.4),
                                   0.0]),
    "unload": (1, lambda t, j: [_step(t, 3.3 + 0.02 * j)]),
    "reload": (1, lambda t, j: [_step(t, 3.6)]),
}
_CAPSULE_OUTPUTS = ("payload_attached", "external_force", "holding",
                    "status", "capsule_0_position", "capsule_1_position",
                    "capsule_2_position")


def _capsule_block(samples):
    """The capsules of ``samples`` driven by the scripted signals: a
    diagram exporting every capsule output and the ``frozen`` input."""
    b = DiagramBuilder()
    script = b.AddSystem(ScriptedSignals(_CAPSULE_SIGNALS, samples))
    caps = b.AddNamedSystem("capsules", SensorCapsules(
        layout=[_LAYOUTS[s] for s in samples],
        params=[_CAPSULE_PARAMS[s] for s in samples],
        world=[_WORLDS[s] for s in samples], n=len(samples)))
    for name in _CAPSULE_SIGNALS:
        b.Connect(script.GetOutputPort(name), caps.GetInputPort(name))
    b.ExportInput(caps.GetInputPort("frozen"), "frozen")
    for name in _CAPSULE_OUTPUTS:
        b.ExportOutput(caps.GetOutputPort(name), name)
    return b.Build()


def _capsule_records_equal(batch, bctx, single, sctx, j):
    bc, sc = (d.GetSubsystemByName("capsules") for d in (batch, single))
    bcx, scx = bc.GetMyContextFromRoot(bctx), sc.GetMyContextFromRoot(sctx)
    assert bc.records(bcx, j) == sc.records(scx)
    np.testing.assert_array_equal(
        column(bcx.get_discrete_state(0).get_value(), j, K),
        scx.get_discrete_state(0).get_value())


# The phases of the capsule each sample works with: falling, on the
# ground, grasped (coupled), broken out and carried, unloaded; then (4 s)
# the next one reloaded from the rack.
_PHASES = {0.5: CapsuleStatus.FALLING, 1.45: CapsuleStatus.ON_GROUND,
           1.9: CapsuleStatus.COUPLED, 3.2: CapsuleStatus.IN_HAND,
           3.5: CapsuleStatus.AT_BASE, 4.0: None}


@pytest.mark.parametrize("t", sorted(_PHASES))
def test_sensor_capsules_width_matches_through_a_whole_sortie(t):
    assert_width_matches(_capsule_block, K, advance=t,
                         compare_extra=_capsule_records_equal)
    for j in range(K):
        d = _capsule_block([j])
        sim = Simulator(d)
        sim.AdvanceTo(t)
        caps = d.GetSubsystemByName("capsules")
        st = caps.statuses(caps.GetMyContextFromRoot(sim.get_context()))
        # Sample 2 grasps the capsule lying there from the start.
        worked = 1 if j == 2 and t > 1.45 else 0
        if _PHASES[t] is not None:
            assert st[worked] == _PHASES[t], (t, j, st)
        elif j < 2:
            assert st[:2] == [CapsuleStatus.AT_BASE, CapsuleStatus.IN_HAND]


def test_sensor_capsules_records_and_the_soil_pull():
    sim = Simulator(_capsule_block(list(range(K))))
    diagram = sim.get_system()
    force = []
    while sim.get_context().get_time() < 4.0 - 1e-9:
        sim.AdvanceTo(sim.get_context().get_time() + 0.02)
        force.append(diagram.GetOutputPort("external_force").Eval(
            sim.get_context()).reshape(3, K)[2])
    force = np.array(force)
    caps = diagram.GetSubsystemByName("capsules")
    ctx = caps.GetMyContextFromRoot(sim.get_context())
    for j in range(K):
        # Coupled with its own Eq 6.1 pull, then broken out.
        assert force[:, j].min() == -_WORLDS[j].coupling_force
        assert force[-1, j] == 0.0
    for j in range(2):   # dropped, grasped back, delivered; next loaded
        r = caps.records(ctx, j)
        assert [c["status"] for c in r] == ["AT_BASE", "IN_HAND", "AT_BASE"]
        assert 0.2 < r[0]["impact_time"] < 1.2
        assert r[0]["grasp_time"] == pytest.approx(1.5, abs=0.006)
        assert r[0]["delivered_time"] is not None
    # Sample 2: the first closing (arm retracted) grasped nothing.
    assert caps.records(ctx, 2)[1]["grasp_time"] == pytest.approx(
        1.8, abs=0.006)


def test_frozen_capsules_hold_mid_fall_while_the_others_go_on():
    diagram = _capsule_block(list(range(K)))
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    diagram.GetInputPort("frozen").FixValue(root, np.zeros(K))
    sim.AdvanceTo(0.5)
    caps = diagram.GetSubsystemByName("capsules")
    ctx = caps.GetMyContextFromRoot(root)
    assert caps.statuses(ctx, 1)[0] == CapsuleStatus.FALLING

    def held(j):
        return (column(ctx.get_continuous_state_vector().CopyToVector(),
                       j, K).copy(),
                column(ctx.get_discrete_state(0).get_value(), j, K).copy())

    before = held(1)
    diagram.GetInputPort("frozen").FixValue(root, [0.0, 1.0, 0.0])
    sim.AdvanceTo(3.0)
    for got, want in zip(held(1), before):
        np.testing.assert_array_equal(got, want)
    for j in (0, 2):
        alone = _capsule_block([j])
        s = Simulator(alone)
        s.AdvanceTo(3.0)
        c = alone.GetSubsystemByName("capsules")
        assert caps.records(ctx, j) == c.records(
            c.GetMyContextFromRoot(s.get_context()))


def test_two_contexts_of_one_capsule_block_share_nothing():
    """One capsule block, two contexts simulated interleaved (the second
    freezes sample 1 mid-fall): each ends where the block alone ends."""
    diagram = _capsule_block(list(range(K)))
    sims = [Simulator(diagram), Simulator(diagram)]
    alone = [_capsule_block(list(range(K))) for _ in sims]
    alone_sims = [Simulator(d) for d in alone]

    def fix(d, sim, flags):
        d.GetInputPort("frozen").FixValue(sim.get_mutable_context(), flags)

    for d, sim in [*zip(alone, alone_sims), *((diagram, s) for s in sims)]:
        fix(d, sim, np.zeros(K))
    # The same steps for all (an error-controlled integrator's steps end
    # where AdvanceTo stops); the interleaved pair share one diagram.
    for k in range(1, 61):
        for which in range(2):
            for d, sim in ((diagram, sims[which]),
                           (alone[which], alone_sims[which])):
                if which == 1 and k == 11:            # at 0.5 s
                    fix(d, sim, [0.0, 1.0, 0.0])
                sim.AdvanceTo(0.05 * k)
    for sim, alone_sim in zip(sims, alone_sims):
        for get in (lambda c: c.get_continuous_state_vector(),
                    lambda c: c.get_discrete_state_vector()):
            np.testing.assert_array_equal(
                get(sim.get_context()).CopyToVector(),
                get(alone_sim.get_context()).CopyToVector())
    assert not np.array_equal(*(
        s.get_context().get_continuous_state_vector().CopyToVector()
        for s in sims))   # the freeze acted on the second context only


def test_sensor_capsules_bad_input():
    with pytest.raises(ValueError, match="SensorCapsules.layout"):
        SensorCapsules(layout=_LAYOUTS[:2], n=K)
    with pytest.raises(ValueError, match=r"layout\[1\].count"):
        SensorCapsules(layout=[_LAYOUTS[0], CapsuleLayout(count=2)], n=2)
    with pytest.raises(ValueError, match="rate_hz"):
        SensorCapsules(world=[CapsuleWorld(), CapsuleWorld(rate_hz=100.0)],
                       n=2)
    with pytest.raises(ValueError, match="SensorCapsules.params"):
        SensorCapsules(params=_CAPSULE_PARAMS[:2], n=K)
    with pytest.raises(ValueError, match="CapsuleLayout.count"):
        CapsuleLayout(count=0)
    with pytest.raises(ValueError, match="sample j"):
        caps = SensorCapsules(n=2)
        caps.records(caps.CreateDefaultContext(), 2)
