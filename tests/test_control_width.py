"""The control blocks at width k give each sample what width 1 gives it
alone (tests/width.py: assert_width_matches): BacksteppingController,
AdrcController, ArmPdController and TransitController.

Each block is driven by a script of per-sample inputs that change with
time (different per sample, so a sampled controller samples new values at
every tick), in a small diagram that exports the block's outputs; the
diagram of width k and k diagrams of width 1 are advanced over several
ticks with fixed-step RK2, and the block's outputs, derivatives and state
are compared sample by sample. Configurations: the ones the mission and the
landing campaigns fly (resolved short mission), with every optional input
connected and disconnected.

Tolerance: bit for bit (0) for BacksteppingController, ArmPdController and
TransitController. AdrcController runs its ESO as one matrix product over
the (n_eso, k) estimates of all samples where width 1 takes a
matrix-vector product: BLAS sums those products in another order, so the
ESO and what follows from it may differ in the last bits. Measured here
over the cases below: at most 6e-14 relative to the value, 1.8e-12
absolute on ESO derivatives of up to 4e3 and 2.3e-13 on outputs and states
of up to 800; allowed |difference| <= ADRC_ATOL + ADRC_RTOL |value| with
both 1e-12.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from drake_quad.control.adrc import AdrcController
from drake_quad.control.arm_pd import ArmPdController
from drake_quad.control.backstepping import BacksteppingController
from drake_quad.control.eso import NoiseModifiedEsoGains
from drake_quad.control.gains import ArmPdGains, LandingAdrcGains
from drake_quad.mission.supervisor.modes import ControllerMode
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario
from drake_quad.mission.transit.controller import (
    TransitController, plan_transit_legs)
from drake_quad.mission.transit.section import TransitSection
from drake_quad.plants.parameters import ArmParams
from width import assert_width_matches, column, stack

ADRC_RTOL = ADRC_ATOL = 1e-12
PERIOD = 0.01
# 6-7 ticks of the mission's 10 ms controllers.
ADVANCE = 0.065


@pytest.fixture(scope="module")
def mission():
    return resolve_mission(short_scenario())


class _Script(LeafSystem):
    """Per-sample inputs: ``signals`` {port: (size, fn(t, j))}, stacked
    component-major for ``samples`` (tests/width.py: stack)."""

    def __init__(self, signals: dict, samples):
        super().__init__()
        for name, (size, fn) in signals.items():
            self.DeclareVectorOutputPort(
                name, size * len(samples),
                lambda c, o, fn=fn: o.SetFromVector(stack(
                    [fn(c.get_time(), j) for j in samples])),
                prerequisites_of_calc={self.time_ticket()})


def _scripted(block_of, signals):
    """``make(samples)`` for assert_width_matches: a diagram of the block
    (``block_of(samples)``, named "block") fed by the script of
    ``signals``, exporting every output of the block."""
    def make(samples):
        b = DiagramBuilder()
        block = b.AddNamedSystem("block", block_of(samples))
        script = b.AddNamedSystem("script", _Script(signals, samples))
        for name in signals:
            b.Connect(script.GetOutputPort(name), block.GetInputPort(name))
        for i in range(block.num_output_ports()):
            port = block.get_output_port(i)
            b.ExportOutput(port, port.get_name())
        return b.Build()
    return make


def _compare_block_state(rtol=0.0, atol=0.0):
    """compare_extra: the block's continuous and discrete state, sample
    by sample."""
    def compare(batch, bctx, single, sctx, j):
        kb = batch.GetSubsystemByName("block")
        ks = single.GetSubsystemByName("block")
        cb, cs = kb.GetMyContextFromRoot(bctx), ks.GetMyContextFromRoot(sctx)
        k = kb.n
        pairs = []
        if cs.num_continuous_states():
            pairs.append((cb.get_continuous_state_vector().CopyToVector(),
                          cs.get_continuous_state_vector().CopyToVector()))
        for i in range(cs.num_discrete_state_groups()):
            pairs.append((cb.get_discrete_state(i).CopyToVector(),
                          cs.get_discrete_state(i).CopyToVector()))
        for got, want in pairs:
            np.testing.assert_allclose(column(got, j, k), want, rtol=rtol,
                                       atol=atol, err_msg=f"block state of "
                                       f"sample {j} (width {k})")
    return compare


def _wave(seed, size, base, amp, rate=30.0):
    """fn(t, j): base + amp sin(rate_i t + phase_ij), per sample and entry
    its own phase and rate (a fixed table)."""
    rng = np.random.default_rng(seed)
    phase = rng.uniform(0.0, 2 * np.pi, (8, size))
    rates = rate * rng.uniform(0.5, 1.5, (8, size))
    offset = rng.normal(0.0, 1.0, (8, size))
    base, amp = np.broadcast_to(base, size), np.broadcast_to(amp, size)

    def fn(t, j):
        return (base + amp * offset[j] * 0.5
                + amp * np.sin(rates[j] * t + phase[j]))
    return fn


def _state_wave(seed):
    """Measured states about hover (tilts ~0.1 rad, rates, positions of
    metres); sample 0 low enough for the ground effect."""
    base = np.zeros(12)
    base[6] = 2.0
    amp = np.array([0.1, 0.3, 0.1, 0.3, 0.2, 0.3, 1.0, 0.5, 2.0, 0.5, 2.0,
                    0.5])
    wave = _wave(seed, 12, base, amp)

    def fn(t, j):
        x = wave(t, j)
        if j == 0:
            x[6] = 0.17 + 0.01 * math.sin(20.0 * t)
        return x
    return fn


def _reference_wave(seed):
    amp = np.full(18, 0.3)
    amp[[9, 12, 15]] = 2.0
    base = np.zeros(18)
    base[9] = 2.0
    return _wave(seed, 18, base, amp)


# ---------------------------------------------------------- backstepping
def _payload(t, j):
    # Every sample carries the capsule until 0.02 s and none after 0.05 s
    # (the flags agree, one model for all); in between each releases at
    # its own time and sample 2 grasps again (each its own model).
    if j == 2:
        return [1.0 if t < 0.025 or 0.035 <= t < 0.05 else 0.0]
    return [1.0 if t < (0.02, 0.045, None, 0.05)[j] else 0.0]


@pytest.mark.parametrize("period, connected", [
    (PERIOD, True), (PERIOD, False), (None, True)],
    ids=["sampled_all_inputs", "sampled_state_reference", "continuous"])
def test_backstepping_width(mission, period, connected):
    r = mission
    signals = {"state": (12, _state_wave(1)),
               "reference": (18, _reference_wave(2))}
    if connected:
        signals.update(wind=(6, _wave(3, 6, 0.0, 0.5)),
                       Omega_r=(1, _wave(4, 1, 0.0, 40.0)),
                       payload_attached=(1, _payload))

    def block(samples):
        return BacksteppingController(
            plant_config=r.plant, gains=r.controllers.flight, period=period,
            payload_attached=r.deploy, n=len(samples))
    assert_width_matches(_scripted(block, signals), 4, advance=ADVANCE,
                         compare_extra=_compare_block_state())


def test_backstepping_width_above_one_is_float_only(mission):
    ctrl = BacksteppingController(plant_config=mission.plant, n=2)
    with pytest.raises(Exception, match="does not support scalar conversion"):
        ctrl.ToAutoDiffXd()
    with pytest.raises(ValueError, match=r"BacksteppingController\.n"):
        BacksteppingController(n=0)


# ------------------------------------------------------------------ ADRC
def _adrc_cases(r):
    lc, ctrl = r.controllers.landing, r.controllers
    mission_kw = dict(plant_config=r.plant, gains=lc.gains,
                      landing=ctrl.landing_adrc, position_eso=lc.position_eso,
                      altitude_imu=lc.altitude_imu, period=ctrl.period)
    return {
        # The mission's landing controller (IMU-aided altitude, position
        # ESOs), driven by the applied U or by its own command (the landing
        # campaigns).
        "mission_applied": (mission_kw, True),
        "mission_own_command": (mission_kw, False),
        "continuous_applied": (dict(
            plant_config=r.plant, gains=lc.gains, landing=LandingAdrcGains(),
            position_eso=lc.position_eso, period=None), True),
        "continuous_own_command": (dict(
            plant_config=r.plant, roll_eso=NoiseModifiedEsoGains(),
            use_position_loop=False, period=None), False),
        "sampled_roll_eso": (dict(
            plant_config=r.plant, landing=LandingAdrcGains(),
            roll_eso=NoiseModifiedEsoGains(), period=0.005), False),
    }


@pytest.mark.parametrize("case", ["mission_applied", "mission_own_command",
                                  "continuous_applied",
                                  "continuous_own_command",
                                  "sampled_roll_eso"])
def test_adrc_width(mission, case):
    kw, applied = _adrc_cases(mission)[case]
    k = 5
    rng = np.random.default_rng(7)
    x0 = np.array([_state_wave(11)(0.0, j) for j in range(k)])
    d0 = np.column_stack([rng.normal(0.0, 0.5, (k, 3)),
                          -9.81 + rng.normal(0.0, 0.5, k)])
    signals = {"state": (12, _state_wave(12)),
               "reference": (18, _reference_wave(13))}
    if kw.get("altitude_imu") is not None:
        signals["acceleration"] = (3, _wave(14, 3, 0.0, 1.0))
    if applied:
        signals["U_applied"] = (4, _wave(15, 4, [17.0, 0.0, 0.0, 0.0],
                                         [3.0, 0.2, 0.2, 0.1]))

    def block(samples):
        return AdrcController(n=len(samples), **kw)

    def set_state(system, context, samples):
        system.GetSubsystemByName("block").SetInitialEstimate(
            context, x0[samples], d0[samples])
    assert_width_matches(
        _scripted(block, signals), k, set_state=set_state, advance=ADVANCE,
        rtol=ADRC_RTOL, atol=ADRC_ATOL,
        compare_extra=_compare_block_state(ADRC_RTOL, ADRC_ATOL))


def test_adrc_lazy_flag_and_initial_estimates_per_sample(mission):
    """The lazy-law flag is set per sample as at width 1 (U_applied
    connected: 1), initial estimates need one row per sample, and the
    constructor's initial state may be given per sample."""
    kw, _ = _adrc_cases(mission)["mission_applied"]
    ctrl = AdrcController(n=3, **kw)
    ctx = ctrl.CreateDefaultContext()
    with pytest.raises(ValueError, match=r"state has shape \(2, 12\); "
                                         r"needs \(3, 12\)"):
        ctrl.SetInitialEstimate(ctx, np.zeros((2, 12)))
    with pytest.raises(ValueError, match="total_disturbance has shape"):
        ctrl.SetInitialEstimate(ctx, np.zeros((3, 12)), np.zeros(4))
    starts = np.array([_state_wave(21)(0.0, j) for j in range(3)])
    batch = AdrcController(n=3, initial_state=starts, **kw)
    est = batch.GetOutputPort("estimated_state")
    bctx = batch.CreateDefaultContext()
    batch.GetInputPort("state").FixValue(bctx, stack(starts))
    for j in range(3):
        single = AdrcController(initial_state=starts[j], **kw)
        sctx = single.CreateDefaultContext()
        single.GetInputPort("state").FixValue(sctx, starts[j])
        assert np.array_equal(column(est.Eval(bctx), j, 3),
                              single.GetOutputPort("estimated_state")
                              .Eval(sctx))
    layout = batch.layout
    flag = 2 * layout.size + 36
    for name, value in (("state", stack(starts)),
                        ("reference", np.zeros(18 * 3)),
                        ("acceleration", np.zeros(9)),
                        ("U_applied", np.tile([17.0, 0.0, 0.0, 0.0], 3)
                         .reshape(3, 4).T.ravel())):
        batch.GetInputPort(name).FixValue(bctx, value)
    bctx.SetDiscreteState(batch.EvalUniquePeriodicDiscreteUpdate(bctx))
    held = bctx.get_discrete_state(0).CopyToVector().reshape(-1, 3)
    assert np.array_equal(held[flag], np.ones(3))
    with pytest.raises(Exception, match="does not support scalar conversion"):
        batch.ToAutoDiffXd()
    with pytest.raises(ValueError, match="initial_state"):
        AdrcController(n=3, initial_state=np.zeros((2, 12)), **kw)


# ---------------------------------------------------------------- arm PD
_ARMS = [ArmParams(), ArmParams(mass=0.3, stroke_max=0.12),
         ArmParams(mass=0.15, stroke_min=0.01, stroke_max=0.2)]
_GAINS = [ArmPdGains(), ArmPdGains(kp=2.0, kd=1.5), ArmPdGains(kp=0.9, kd=0.7)]
_TARGETS = [0.05, 0.1, 0.15]


@pytest.mark.parametrize("period, reference", [
    (PERIOD, True), (PERIOD, False), (None, True), (None, False)])
def test_arm_pd_width(period, reference):
    signals = {"arm_state": (2, _wave(31, 2, [0.05, 0.0], [0.03, 0.1]))}
    if reference:
        signals["arm_reference"] = (2, _wave(32, 2, [0.08, 0.0],
                                             [0.02, 0.05]))

    def block(samples):
        pick = (lambda seq: seq[samples[0]]) if len(samples) == 1 else (
            lambda seq: [seq[j] for j in samples])
        return ArmPdController(arm=pick(_ARMS), gains=pick(_GAINS),
                               target=pick(_TARGETS), period=period,
                               n=len(samples))
    assert_width_matches(_scripted(block, signals), 3, advance=ADVANCE,
                         compare_extra=_compare_block_state())


def test_arm_pd_per_sample_arguments_are_checked():
    with pytest.raises(ValueError, match="target"):
        ArmPdController(arm=_ARMS, target=0.13, n=3)   # past arm 1's stop
    with pytest.raises(ValueError, match="gains"):
        ArmPdController(arm=_ARMS, gains=_GAINS[:2], n=3)
    with pytest.raises(ValueError, match=r"ArmPdController\.n"):
        ArmPdController(n=0)


# --------------------------------------------------------------- transit
@pytest.fixture(scope="module")
def two_legs():
    """(transit, planned leg) of two missions whose first legs differ
    (base -> (3, 2) and base -> (-2, 3) at the cruise altitude)."""
    out = []
    for point in ([3.0, 2.0], [-2.0, 3.0]):
        r = resolve_mission(short_scenario(
            survey_points=[point],
            transit=TransitSection(enabled=True, num_segments=12)))
        t = dataclasses.replace(r.transit, legs=r.transit.legs[:1])
        out.append((t, plan_transit_legs(t)[0], r.plan.cruise_altitude))
    return out


def test_transit_width_flies_two_different_legs(two_legs):
    """Samples 0 and 1 fly their own planned leg (TV-LQR) from t = 0 with
    a state offset from the plan; sample 2 flies the flight controller
    until 0.03 s, then holds (p0 = p1: the flight command passes)."""
    legs = [two_legs[0][1], two_legs[1][1], two_legs[0][1]]
    transit = [two_legs[0][0], two_legs[1][0], two_legs[0][0]]
    h = two_legs[0][2]
    offset = _wave(41, 12, 0.0, 0.05)

    def state(t, j):
        traj = legs[j].result.state_trajectory
        return traj.value(min(t, traj.end_time())).ravel() + offset(t, j)

    def segment(t, j):
        leg = legs[j].leg
        if j == 2:
            return [*leg.start, h, *leg.start, h, 0.03, 1.0]
        return [*leg.start, h, *leg.goal, h, 0.0,
                legs[j].result.final_time]

    def mode(t, j):
        flying = j < 2 or t >= 0.03
        return [float(ControllerMode.TRANSIT_LQR if flying
                      else ControllerMode.FLIGHT)]
    signals = {"state": (12, state), "segment": (8, segment),
               "controller_mode": (1, mode),
               "U_flight": (4, _wave(42, 4, [17.0, 0.0, 0.0, 0.0],
                                     [1.0, 0.1, 0.1, 0.1])),
               "payload_attached": (1, lambda t, j: [1.0])}

    def block(samples):
        if len(samples) == 1:
            j = samples[0]
            return TransitController(transit=transit[j], legs=(legs[j],),
                                     period=PERIOD)
        return TransitController(transit=[transit[j] for j in samples],
                                 legs=[(legs[j],) for j in samples],
                                 period=PERIOD, n=len(samples))

    def events(batch, bctx, single, sctx, j):
        kb = batch.GetSubsystemByName("block")
        ks = single.GetSubsystemByName("block")
        assert kb.events(kb.GetMyContextFromRoot(bctx), j) == ks.events(
            ks.GetMyContextFromRoot(sctx))
        assert kb.planned_legs(j) == ks.legs
    make = _scripted(block, signals)
    assert_width_matches(make, 3, advance=ADVANCE, compare_extra=events)
    # What was compared: two planned legs flown, one hold.
    d = make([0, 1, 2])
    ctx = d.CreateDefaultContext()
    Simulator(d, ctx).AdvanceTo(ADVANCE)
    ctrl = d.GetSubsystemByName("block")
    kinds = [[(e["kind"], e["source"]) for e in ctrl.events(
        ctrl.GetMyContextFromRoot(ctx), j)] for j in range(3)]
    assert kinds == [[("leg_start", "planned")]] * 2 + [
        [("leg_start", "flight")]]
    U = d.GetOutputPort("U_command").Eval(ctx).reshape(4, 3)
    flight = d.GetSubsystemByName("script").GetOutputPort("U_flight") \
        .Eval(d.GetSubsystemByName("script").GetMyContextFromRoot(ctx)) \
        .reshape(4, 3)
    assert not np.array_equal(U[:, 0], flight[:, 0])   # the TV-LQR flies
    assert np.array_equal(U[:, 2], flight[:, 2])       # the hold passes
    with pytest.raises(ValueError, match="planned_legs"):
        ctrl.legs


def test_transit_frozen_sample_is_left_alone(two_legs):
    (transit, leg, h), _ = two_legs
    ctrl = TransitController(transit=transit, legs=(leg,), period=PERIOD,
                             n=2)
    ctx = ctrl.CreateDefaultContext()
    x = leg.result.state_trajectory.value(0.0).ravel()
    seg = [*leg.leg.start, h, *leg.leg.goal, h, 0.0, leg.result.final_time]
    mode = float(ControllerMode.TRANSIT_LQR)
    for name, per_sample in (("state", [x, x]), ("segment", [seg, seg]),
                             ("controller_mode", [[mode], [mode]]),
                             ("U_flight", [np.zeros(4)] * 2),
                             ("frozen", [[0.0], [1.0]])):
        ctrl.GetInputPort(name).FixValue(ctx, stack(per_sample))
    Simulator(ctrl, ctx).AdvanceTo(0.5 * PERIOD)   # the tick at t = 0
    assert [len(ctrl.events(ctx, j)) for j in range(2)] == [1, 0]
    U = ctrl.GetOutputPort("U_command").Eval(ctx).reshape(4, 2)
    assert U[0, 0] > 10.0 and np.array_equal(U[:, 1], np.zeros(4))
    with pytest.raises(ValueError, match="legs"):
        TransitController(transit=transit, legs=[(leg,)], period=PERIOD,
                          n=2)
