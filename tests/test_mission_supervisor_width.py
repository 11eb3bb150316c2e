"""The supervisor's blocks at a batch width k: each sample of a width-k
block gets exactly (bit for bit: every block runs the same float operations
per sample) what the width-1 block gives that sample alone
(tests/width.py: assert_width_matches, plus the abstract mission states per
sample).

- StateMonitor, MissionLogic, SetpointGenerator and Supervisor with
  per-sample fixed inputs, states and plans;
- the whole automaton: three different plans flown by scripted vehicles
  through take-off, transfers, release, descents with the flare, grasp, a
  planned TRANSIT_LQR leg and (one sample) the search, its retries and the
  abort: every output of every sample at every 20 ms, the final mission
  states, transition logs, events and filters equal its width-1
  supervisor's; a sample frozen through the diagram's ``sample_frozen``
  source holds its mission state while the others fly on;
- all run-time state in the Context: two contexts of one supervisor diagram
  simulated interleaved end where each alone ends.
"""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from drake_quad.control.landing_profile import LandingProfileParams
from drake_quad.mission.supervisor.logic import MissionLogic
from drake_quad.mission.supervisor.logic_state import MissionState, SampleStates
from drake_quad.mission.supervisor.modes import ControllerMode, Mode
from drake_quad.mission.supervisor.monitor import StateMonitor
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario
from drake_quad.mission.supervisor.setpoints import SetpointGenerator
from drake_quad.mission.supervisor.system import (
    LOGIC_INPUTS, SETPOINT_OUTPUTS, Supervisor)
from drake_quad.plants.width import (
    SAMPLE_MASK, AddSampleMask, FreezeSamples)
from width import assert_width_matches, column, stack
from scripted_mission import CAPSULES, ScriptedVehicles

R = resolve_mission(short_scenario())
# The short mission's supervisor, faster (quicker transfers and descents,
# a smaller search) to keep the test short.
P = dataclasses.replace(
    R.supervisor, cruise_speed=4.0, climb_speed=3.0, max_acceleration=3.0,
    min_segment_time=1.0, landing_beta=3.0, search_points=2, max_retries=1)
BASE = R.plan
PLANS = [
    BASE,
    # Two sorties per phase, another yaw, an optimised first leg (its
    # planned duration, TRANSIT_LQR in the transit modes).
    dataclasses.replace(
        BASE, deploy_points=((2.0, 1.5), (-1.5, 2.0)),
        retrieve_points=((1.6, 1.8), (-1.9, 2.3)), yaw=0.3,
        transit_legs=(((0.0, 0.0), (2.0, 1.5), 6.0, "deploy"),)),
    # Higher cruise, another point; its capsule is never in view.
    dataclasses.replace(
        BASE, deploy_points=((1.0, -2.0),), retrieve_points=((1.3, -2.2),),
        cruise_altitude=4.0, release_height=2.5),
]
K = len(PLANS)
FINAL = [Mode.DONE, Mode.DONE, Mode.ABORTED]


def _at(x, y, z, vz=0.0):
    s = np.zeros(12)
    s[6], s[7], s[8], s[10] = z, vz, x, y
    return s


def _states_equal(key):
    """compare_extra: sample j's abstract mission state in the batch is the
    width-1 system's (``key(system, context, j)`` reads it)."""
    def compare(batch, bctx, single, sctx, j):
        assert key(batch, bctx, j) == key(single, sctx, 0), j
    return compare


# ------------------------------------------------------------- monitor
def test_state_monitor_width_matches():
    rng = np.random.default_rng(11)
    x = rng.normal(0.0, 1.0, (K, 12))
    held = rng.normal(0.0, 1.0, (K, 12))

    def set_state(system, context, samples):
        # Sample 1's filter is initialised (held), the others start fresh.
        rows = np.zeros((len(samples), 13))
        for r, s in enumerate(samples):
            if s == 1:
                rows[r] = [*held[s], 1.0]
        context.SetDiscreteState(np.concatenate(
            [stack(rows[:, :12]), rows[:, 12]]))

    assert_width_matches(
        lambda s: StateMonitor(rate_hz=P.rate_hz,
                               time_constant=P.monitor_time_constant,
                               n=len(s)),
        K, inputs={"state": x}, set_state=set_state, advance=0.1)


# ------------------------------------------------------------- logic
_CAP = (1.5, 1.2)
_STARTS = [
    MissionState(mode=Mode.EXTEND_ARM, phase="retrieve", cap=(*_CAP, 0.0),
                 approach_start=-1.0, p0=(*_CAP, 0.15), p1=(*_CAP, 0.15)),
    MissionState(mode=Mode.TAKEOFF, p0=(0.0, 0.0, 3.0), p1=(0.0, 0.0, 3.0)),
    MissionState(mode=Mode.IDLE)]
_X = np.stack([_at(*_CAP, 0.15), _at(0.0, 0.0, 3.0), _at(0.0, 0.0, 0.15)])
_FULL_INPUTS = {
    "U": np.array([[2.0, 0, 0, 0], [19.6, 0.1, 0, 0], [0.0, 0, 0, 0]]),
    "capsule_position_W": np.array([[*_CAP, 0.0], [2.0, 1.5, 0.0],
                                    [0.0, 0.0, 0.0]]),
    "capsule_valid": np.array([[1.0], [0.0], [1.0]]),
    "capsule_age": np.array([[0.05], [math.inf], [0.02]]),
    "arm_state": np.array([[0.1, 0.0], [0.0, 0.0], [0.0, 0.0]]),
    "holding": np.array([[1.0], [0.0], [0.0]])}


@pytest.mark.parametrize("connected", ["all", "state_only"])
def test_mission_logic_width_matches(connected):
    inputs = {"filtered_state": _X}
    if connected == "all":
        inputs.update(_FULL_INPUTS)

    def set_state(system, context, samples):
        system.set_mission_states(context, [_STARTS[s] for s in samples])

    def key(system, context, j):
        return system.mission_state(context, j)

    assert_width_matches(
        lambda s: MissionLogic(plan=[PLANS[i] for i in s], params=P,
                               n=len(s)),
        K, inputs=inputs, set_state=set_state, advance=3.0,
        compare_extra=_states_equal(key))


def test_mission_logic_frozen_samples_hold_and_one_plan_serves_all():
    logic = MissionLogic(plan=BASE, params=P, n=K)
    assert logic.plans == (BASE,) * K
    ctx = logic.CreateDefaultContext()
    logic.GetInputPort("filtered_state").FixValue(ctx, stack(_X))
    logic.GetInputPort("frozen").FixValue(ctx, [0.0, 1.0, 1.0])
    logic.set_mission_states(ctx, _STARTS)
    Simulator(logic, ctx).AdvanceTo(3.0)
    assert logic.mission_state(ctx, 0).mode == Mode.LIFT_OFF
    assert logic.mission_states(ctx)[1:] == tuple(_STARTS[1:])
    # Every sample frozen: the update does nothing (the state object stays).
    logic.GetInputPort("frozen").FixValue(ctx, np.ones(K))
    held = logic.mission_states(ctx)
    Simulator(logic, ctx).AdvanceTo(4.0)
    assert logic.mission_states(ctx) is held


# ------------------------------------------------------------- set-points
# A moving transfer, a hold (T = 0), a descent (Eq 4.85), a flare, a
# transit leg's mode (sample 1 plans legs) and the rest at base.
_SETPOINT_STATES = [
    MissionState(mode=Mode.FLY_TO_SURVEY, p0=(0.0, 0.0, 2.0),
                 p1=(3.0, -1.0, 2.5), t0=1.0, T=2.0),
    MissionState(mode=Mode.HOVER_CAMERA, p0=(1.0, 1.0, 2.0),
                 p1=(1.0, 1.0, 2.0), t0=0.5, T=0.0),
    MissionState(mode=Mode.DESCEND, p0=(2.0, 0.5, 3.0), p1=(2.0, 0.5, 3.0),
                 landing=LandingProfileParams(start_time=0.5)),
    MissionState(mode=Mode.LAND, p0=(0.0, 0.0, 0.5), p1=(0.0, 0.0, 0.3),
                 T=1.5, flare=(2.0, 15.0)),
    MissionState(mode=Mode.RETURN_TO_BASE, phase="retrieve",
                 p0=(2.0, 1.5, 3.0), p1=(0.0, 0.0, 3.0), t0=0.2, T=4.0),
    MissionState(mode=Mode.ON_GROUND, phase="deploy")]
_SETPOINT_PLANS = [PLANS[j % K] for j in range(len(_SETPOINT_STATES))]


@pytest.mark.parametrize("t", [0.0, 1.0, 2.5, 3.0, 3.7, 10.0])
def test_setpoint_generator_width_matches(t):
    k = len(_SETPOINT_STATES)

    def set_state(system, context, samples):
        states = [_SETPOINT_STATES[s] for s in samples]
        system.GetInputPort("mission_state").FixValue(
            context, states[0] if len(states) == 1 else SampleStates(states))

    assert_width_matches(
        lambda s: SetpointGenerator(plan=[_SETPOINT_PLANS[i] for i in s],
                                    params=P, n=len(s)),
        k, set_state=set_state, advance=t)


# ------------------------------------------------------------- supervisor
def test_supervisor_width_matches_with_fixed_inputs():
    def set_state(system, context, samples):
        system.set_supervisor_states(context, [_STARTS[s] for s in samples])

    def key(system, context, j):
        return (system.supervisor_state(context, j),
                system.transition_log(context, j), system.events(context, j))

    assert_width_matches(
        lambda s: Supervisor(plan=[PLANS[i] for i in s], params=P, n=len(s)),
        K, inputs={"state": _X, **_FULL_INPUTS}, set_state=set_state,
        advance=3.0, compare_extra=_states_equal(key))


def test_supervisor_ports_initial_position_and_bad_input():
    batch = Supervisor(plan=PLANS, params=P, n=K)
    single = Supervisor(plan=BASE, params=P)
    assert {s.get_name() for s in batch.GetSystems()} == {
        "state_monitor", "mission_logic", "setpoint_generator"}
    for kind in ("input", "output"):
        assert getattr(batch, f"num_{kind}_ports")() == \
            getattr(single, f"num_{kind}_ports")()
        for i in range(getattr(single, f"num_{kind}_ports")()):
            bp = getattr(batch, f"get_{kind}_port")(i)
            sp = getattr(single, f"get_{kind}_port")(i)
            assert (bp.get_name(), bp.size()) == (sp.get_name(),
                                                  K * sp.size())
    ctx = batch.CreateDefaultContext()
    xyz = np.array([[0.0, 0.0, 0.15], [1.0, 2.0, 0.15], [-1.0, 0.5, 0.2]])
    batch.set_initial_position(ctx, xyz)
    seg = batch.GetOutputPort("segment").Eval(ctx).reshape(8, K)
    for j in range(K):
        assert batch.supervisor_state(ctx, j).p1 == tuple(xyz[j])
        assert list(seg[:3, j]) == list(xyz[j])
    with pytest.raises(ValueError, match="Supervisor.plan"):
        Supervisor(plan=[BASE, "x", BASE], params=P, n=K)
    with pytest.raises(ValueError, match="Supervisor.plan"):
        Supervisor(plan=PLANS[:2], params=P, n=K)
    with pytest.raises(ValueError, match="Supervisor.n"):
        Supervisor(params=P, n=0)
    with pytest.raises(ValueError, match="params"):
        Supervisor(plan=BASE, params=None)
    # Per-sample params differ only in the descent offset.
    Supervisor(plan=BASE, params=[P, dataclasses.replace(
        P, descent_offset=(0.3, 0.0))], n=2)
    with pytest.raises(ValueError, match=r"Supervisor\.params\[1\] differs "
                       r"from params\[0\] in more than descent_offset"):
        Supervisor(plan=BASE, params=[P, dataclasses.replace(
            P, landing_beta=P.landing_beta + 1.0)], n=2)
    with pytest.raises(ValueError, match="xyz"):
        batch.set_initial_position(ctx, np.zeros(3))
    with pytest.raises(ValueError, match="sample j"):
        batch.transition_log(ctx, K)


_PERIOD = ScriptedVehicles.PERIOD
_VEHICLE_INPUTS = ("reference", "arm_command", "gripper_command",
                   "camera_enabled", "controller_mode", "thrust_limit",
                   "unload")
_OUTPUTS = (*SETPOINT_OUTPUTS, "mode")


def _close_loop(b, sup, vehicles, loggers):
    for name in _VEHICLE_INPUTS:
        b.Connect(sup.GetOutputPort(name), vehicles.GetInputPort(name))
    b.Connect(vehicles.GetOutputPort("state"), sup.GetInputPort("state"))
    for name in LOGIC_INPUTS[:-1]:           # all but ``frozen``
        b.Connect(vehicles.GetOutputPort(name), sup.GetInputPort(name))
    for name in _OUTPUTS:
        loggers[name] = LogVectorOutput(sup.GetOutputPort(name), b, _PERIOD)


def _scripted_diagram():
    """One diagram: the width-K supervisor with its K scripted vehicles and
    the diagram's sample mask, and K width-1 supervisors each with its own
    vehicle (the same event times for all)."""
    b = DiagramBuilder()
    batch = b.AddNamedSystem("batch", Supervisor(plan=PLANS, params=P, n=K))
    mask = AddSampleMask(b, K)
    b.Connect(mask.get_output_port(), batch.GetInputPort("frozen"))
    logs = {"batch": {}}
    _close_loop(b, batch, b.AddSystem(ScriptedVehicles(K, CAPSULES, P)),
                logs["batch"])
    singles = []
    for j, plan in enumerate(PLANS):
        sup = b.AddNamedSystem(f"single_{j}", Supervisor(plan=plan, params=P))
        logs[j] = {}
        _close_loop(b, sup, b.AddSystem(ScriptedVehicles(
            1, [CAPSULES[j]], P)), logs[j])
        singles.append(sup)
    return b.Build(), batch, singles, logs


@pytest.fixture(scope="module")
def flown():
    diagram, batch, singles, logs = _scripted_diagram()
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    bctx = batch.GetMyContextFromRoot(root)
    t = 0.0
    while not batch.finished(bctx).all() and t < 400.0:
        t += 5.0
        sim.AdvanceTo(t)
    return batch, singles, logs, root


def test_the_scripted_missions_cover_the_automaton(flown):
    batch, _, logs, root = flown
    ctx = batch.GetMyContextFromRoot(root)
    assert batch.modes(ctx) == FINAL
    visited = [{e["to"] for e in batch.transition_log(ctx, j)}
               for j in range(K)]
    for j in range(K):
        assert {"TAKEOFF", "FLY_TO_SURVEY", "ALTITUDE_ADJUST",
                "HOVER_RELEASE", "RELEASE", "CLIMB", "RETURN_TO_BASE",
                "LAND", "ON_GROUND", "FLY_TO_STORED",
                "HOVER_CAMERA"} <= visited[j], j
    for j in (0, 1):
        assert {"ALIGN", "ATTITUDE_LOCK", "DESCEND", "TOUCHDOWN",
                "EXTEND_ARM", "GRASP", "LIFT_OFF"} <= visited[j], j
    assert {"SEARCH_CLIMB", "SEARCH_PATTERN"} <= visited[2]
    kinds = [e["kind"] for e in batch.events(ctx, 1)]
    assert kinds.count("release") == 2 and kinds.count("grasp") == 2
    assert {"retry", "abort"} <= {e["kind"] for e in batch.events(ctx, 2)}
    # Every sample flared (a finite, positive thrust ceiling); sample 1
    # flew its planned leg under TRANSIT_LQR, the others did not.
    limit = logs["batch"]["thrust_limit"].FindLog(root).data()
    assert ((limit > 0) & np.isfinite(limit)).any(axis=1).all()
    lqr = (logs["batch"]["controller_mode"].FindLog(root).data()
           == float(ControllerMode.TRANSIT_LQR)).any(axis=1)
    assert list(lqr) == [False, True, False]


def test_every_output_of_every_sample_equals_its_single_supervisor(flown):
    batch, _, logs, root = flown
    for name in _OUTPUTS:
        blog = logs["batch"][name].FindLog(root)
        data = blog.data()                       # (size K, log samples)
        for j in range(K):
            slog = logs[j][name].FindLog(root)
            np.testing.assert_array_equal(blog.sample_times(),
                                          slog.sample_times())
            np.testing.assert_array_equal(
                data[j::K], slog.data(), err_msg=f"{name}[{j}]")


def test_final_states_transition_logs_and_filters_are_identical(flown):
    batch, singles, _, root = flown
    ctx = batch.GetMyContextFromRoot(root)
    mon = batch.GetSubsystemByName("state_monitor")
    held = mon.GetMyContextFromRoot(root).get_discrete_state(0).get_value()
    for j, sup in enumerate(singles):
        sctx = sup.GetMyContextFromRoot(root)
        assert batch.supervisor_state(ctx, j) == sup.supervisor_state(sctx)
        assert batch.mission_state(ctx, j) is batch.supervisor_state(ctx, j)
        assert batch.transition_log(ctx, j) == sup.transition_log(sctx)
        assert batch.events(ctx, j) == sup.events(sctx)
        assert batch.get_mode(ctx, j) == sup.get_mode(sctx)
        smon = sup.GetSubsystemByName("state_monitor")
        np.testing.assert_array_equal(
            column(held, j, K), smon.GetMyContextFromRoot(
                root).get_discrete_state(0).get_value())


def test_a_frozen_sample_holds_its_mission_state_while_the_others_fly():
    diagram, batch, singles, _ = _scripted_diagram()
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    ctx = batch.GetMyContextFromRoot(root)
    sim.AdvanceTo(5.0)
    held = batch.supervisor_state(ctx, 1)
    assert held.mode != Mode.IDLE
    FreezeSamples(diagram, root, [1])
    sim.AdvanceTo(12.0)
    assert batch.supervisor_state(ctx, 1) is held
    for j in (0, 2):
        sctx = singles[j].GetMyContextFromRoot(root)
        assert batch.supervisor_state(ctx, j) == \
            singles[j].supervisor_state(sctx)
    assert batch.supervisor_state(ctx, 0).log != held.log
    assert diagram.HasSubsystemNamed(SAMPLE_MASK)


def test_two_contexts_of_one_supervisor_diagram_share_nothing():
    """One scripted diagram, two contexts simulated interleaved (the second
    freezes sample 1 at 5 s): each ends exactly where its own diagram
    flown alone ends."""
    diagram, batch, _, _ = _scripted_diagram()
    sims = [Simulator(diagram), Simulator(diagram)]
    for k in range(1, 25):
        for which, sim in enumerate(sims):
            if which == 1 and k == 11:            # at 5 s
                FreezeSamples(diagram, sim.get_mutable_context(), [1])
            sim.AdvanceTo(0.5 * k)
    for which, sim in enumerate(sims):
        alone_diagram, alone, _, _ = _scripted_diagram()
        alone_sim = Simulator(alone_diagram)
        alone_sim.AdvanceTo(5.0)
        if which == 1:
            FreezeSamples(alone_diagram, alone_sim.get_mutable_context(), [1])
        alone_sim.AdvanceTo(12.0)
        got = batch.supervisor_states(batch.GetMyContextFromRoot(
            sim.get_context()))
        want = alone.supervisor_states(alone.GetMyContextFromRoot(
            alone_sim.get_context()))
        assert got == want, which
        ctx, alone_ctx = sim.get_context(), alone_sim.get_context()
        for i in range(ctx.num_discrete_state_groups()):
            np.testing.assert_array_equal(
                ctx.get_discrete_state(i).get_value(),
                alone_ctx.get_discrete_state(i).get_value())
    first, second = (batch.supervisor_state(
        batch.GetMyContextFromRoot(sim.get_context()), 1) for sim in sims)
    assert first != second   # the freeze acted on the second context only

