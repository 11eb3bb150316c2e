"""BatchSupervisor (N supervisors in one diagram) against N single
Supervisors: the same scripted vehicles fly three different plans of the
resolved short mission through take-off, transfers, release, descents
with the flare, grasp, a planned TRANSIT_LQR leg and (one sample) the
search, its retries and the abort; every output of every sample is
compared at every 20 ms log sample, and the final mission states
(transition logs, events, timers) and filters. All comparisons are EXACT
(tolerance 0: the batch runs the single systems' functions on the same
floats). Also: a frozen sample holds, the ports are the single's N-fold,
the disconnected optional inputs mean what they mean alone, bad input."""

import dataclasses
import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import BasicVector, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import LogVectorOutput

from drake_quad.mission.batch_supervisor import BatchSupervisor
from drake_quad.mission.logic_state import MissionState
from drake_quad.mission.modes import ControllerMode, Mode
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import short_scenario
from drake_quad.mission.supervisor import (
    LOGIC_INPUTS, SETPOINT_OUTPUTS, Supervisor)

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
# Where each sample's vehicle sees its capsule (x, y) during retrieval,
# per retrieval sortie: near the stored points, except sample 2's.
CAPSULES = [[(2.0, 1.5)], [(2.0, 1.5), (-1.5, 2.0)], [(6.3, -2.2)]]
FINAL = [Mode.DONE, Mode.DONE, Mode.ABORTED]

_PERIOD = 0.02       # [s] the vehicles' update (offset half a period)
_VIEW = 2.0          # [m] horizontal range at which the camera sees
_HOVER_U1 = 2.0 * 9.81
_GROUND_U1 = 2.0     # [N] below the touchdown thrust: the ground carries it
_SKID = P.skid_height


class _ScriptedVehicles(LeafSystem):
    """n scripted vehicles, component-major like the batch: each follows
    its supervisor's reference with a first-order lag on its skids, its
    arm follows the arm command, the hand holds while the fingers are
    closed, and the camera sees the capsule of the current retrieval
    sortie within _VIEW while enabled. Elementwise arithmetic only, so
    n = 1 and n = 3 give the same floats per sample."""

    def __init__(self, n, capsules):
        super().__init__()
        self.n = n
        # (sortie, sample) capsule coordinates; a sample's last one repeats.
        k = max(len(c) for c in capsules)
        caps = np.array([[c[min(i, len(c) - 1)] for c in capsules]
                         for i in range(k)])
        self._cx, self._cy = caps[..., 0], caps[..., 1]
        self._last = np.array([len(c) - 1 for c in capsules])
        self._cols = np.arange(n)
        self._ref = self.DeclareVectorInputPort("reference", 18 * n)
        self._arm_cmd = self.DeclareVectorInputPort("arm_command", 2 * n)
        self._grip = self.DeclareVectorInputPort("gripper_command", n)
        self._cam = self.DeclareVectorInputPort("camera_enabled", n)
        self._mode = self.DeclareVectorInputPort("controller_mode", n)
        self._limit = self.DeclareVectorInputPort("thrust_limit", n)
        self._sortie = self.DeclareVectorInputPort("unload", n)
        x0 = np.zeros((12, n))
        x0[6] = _SKID
        # state 12, U 4, arm 2, holding 1, capsule p 3, valid 1, age 1,
        # retrieval sorties counted 1, unload seen 1.
        self._layout = dict(state=12, U=4, arm_state=2, holding=1,
                            capsule_position_W=3, capsule_valid=1,
                            capsule_age=1, count=1, seen=1)
        init = dict(state=x0, capsule_age=np.full((1, n), math.inf))
        rows, self._slices, k = [], {}, 0
        for name, size in self._layout.items():
            rows.append(init.get(name, np.zeros((size, n))))
            self._slices[name] = slice(k * n, (k + size) * n)
            k += size
        self._rows = k
        self._x = self.DeclareDiscreteState(BasicVector(
            np.vstack(rows).ravel()))
        self.DeclarePeriodicDiscreteUpdateEvent(_PERIOD, _PERIOD / 2,
                                                self._update)
        for name in ("state", "U", "arm_state", "holding",
                     "capsule_position_W", "capsule_valid", "capsule_age"):
            sl = self._slices[name]
            self.DeclareVectorOutputPort(
                name, sl.stop - sl.start,
                lambda c, o, sl=sl: o.SetFromVector(
                    c.get_discrete_state(self._x).get_value()[sl]),
                prerequisites_of_calc={self.discrete_state_ticket(self._x)})

    def _update(self, context, discrete_state):
        n = self.n
        old = context.get_discrete_state(self._x).get_value().reshape(
            self._rows, n)
        new = old.copy()
        ref = self._ref.Eval(context).reshape(18, n)
        x = old[:12]
        xn = new[:12]
        for i_pos, i_ref in ((6, 9), (8, 12), (10, 15)):    # z, x, y
            p = x[i_pos] + 0.1 * (ref[i_ref] - x[i_pos])
            if i_pos == 6:
                p = np.maximum(p, _SKID)
            xn[i_pos] = p
            xn[i_pos + 1] = (p - x[i_pos]) / _PERIOD
        xn[4] = ref[6]                                       # psi
        grounded = (xn[6] <= _SKID) & (ref[9] < _SKID)
        mode = self._mode.Eval(context)
        U1 = np.where(grounded, _GROUND_U1, _HOVER_U1)
        U1 = np.where(mode == float(ControllerMode.MOTORS_OFF), 0.0, U1)
        new[12] = np.minimum(U1, self._limit.Eval(context))
        q = old[16] + 0.1 * (self._arm_cmd.Eval(context)[:n] - old[16])
        new[17] = (q - old[16]) / _PERIOD
        new[16] = q
        new[18] = self._grip.Eval(context)
        # The retrieval sortie: counted on each rising edge of unload.
        unload = self._sortie.Eval(context)
        new[24] = old[24] + ((unload > 0.5) & (old[25] < 0.5))
        new[25] = unload
        sortie = np.minimum(new[24], self._last).astype(int)
        cx, cy = self._cx[sortie, self._cols], self._cy[sortie, self._cols]
        dx, dy = xn[8] - cx, xn[10] - cy
        seen = (self._cam.Eval(context) > 0.5) & (
            dx * dx + dy * dy < _VIEW * _VIEW)
        new[19], new[20], new[21] = cx, cy, 0.0
        new[22] = np.where(seen, 1.0, 0.0)
        new[23] = np.where(seen, 0.05, math.inf)
        discrete_state.get_mutable_vector(self._x).SetFromVector(new.ravel())


_VEHICLE_INPUTS = ("reference", "arm_command", "gripper_command",
                   "camera_enabled", "controller_mode", "thrust_limit",
                   "unload")
_OUTPUTS = (*SETPOINT_OUTPUTS, "mode")


def _close_loop(b, sup, vehicles, loggers):
    for name in _VEHICLE_INPUTS:
        b.Connect(sup.GetOutputPort(name), vehicles.GetInputPort(name))
    b.Connect(vehicles.GetOutputPort("state"), sup.GetInputPort("state"))
    for name in LOGIC_INPUTS:
        b.Connect(vehicles.GetOutputPort(name), sup.GetInputPort(name))
    for name in _OUTPUTS:
        loggers[name] = LogVectorOutput(sup.GetOutputPort(name), b, _PERIOD)


def _build(plans=PLANS, capsules=CAPSULES):
    """One diagram: the batch with its n vehicles, and n single supervisors
    each with its own vehicle (same event times for all)."""
    b = DiagramBuilder()
    batch = b.AddNamedSystem("batch", BatchSupervisor(plans=plans, params=P))
    logs = {"batch": {}}
    _close_loop(b, batch, b.AddSystem(_ScriptedVehicles(
        len(plans), capsules)), logs["batch"])
    singles = []
    for j, plan in enumerate(plans):
        sup = b.AddNamedSystem(f"single_{j}", Supervisor(plan=plan, params=P))
        logs[j] = {}
        _close_loop(b, sup, b.AddSystem(_ScriptedVehicles(
            1, [capsules[j]])), logs[j])
        singles.append(sup)
    return b.Build(), batch, singles, logs


@pytest.fixture(scope="module")
def flown():
    diagram, batch, singles, logs = _build()
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    bctx = batch.GetMyContextFromRoot(root)
    t = 0.0
    while not batch.finished(bctx).all() and t < 400.0:
        t += 5.0
        sim.AdvanceTo(t)
    return diagram, batch, singles, logs, root


def test_the_scripted_missions_cover_the_automaton(flown):
    _, batch, _, logs, root = flown
    ctx = batch.GetMyContextFromRoot(root)
    assert batch.modes(ctx) == FINAL
    visited = [{e["to"] for e in batch.transition_log(ctx, j)}
               for j in range(batch.n)]
    for j in range(batch.n):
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
    _, batch, _, logs, root = flown
    n = batch.n
    for name in _OUTPUTS:
        blog = logs["batch"][name].FindLog(root)
        data = blog.data()                       # (size n, samples)
        size = data.shape[0] // n
        for j in range(n):
            slog = logs[j][name].FindLog(root)
            np.testing.assert_array_equal(blog.sample_times(),
                                          slog.sample_times())
            np.testing.assert_array_equal(
                data[j::n][:size], slog.data(), err_msg=f"{name}[{j}]")


def test_final_states_transition_logs_and_filters_are_identical(flown):
    _, batch, singles, _, root = flown
    ctx = batch.GetMyContextFromRoot(root)
    mon = batch.GetSubsystemByName("state_monitor")
    held = mon.GetMyContextFromRoot(root).get_discrete_state(
        0).get_value().reshape(13, batch.n)
    for j, sup in enumerate(singles):
        sctx = sup.GetMyContextFromRoot(root)
        assert batch.supervisor_state(ctx, j) == sup.supervisor_state(sctx)
        assert batch.mission_state(ctx, j) is batch.supervisor_state(ctx, j)
        assert batch.transition_log(ctx, j) == sup.transition_log(sctx)
        assert batch.events(ctx, j) == sup.events(sctx)
        assert batch.get_mode(ctx, j) == sup.get_mode(sctx)
        smon = sup.GetSubsystemByName("state_monitor")
        np.testing.assert_array_equal(
            held[:, j], smon.GetMyContextFromRoot(root).get_discrete_state(
                0).get_value())


def test_frozen_sample_holds_its_mission_state_while_the_others_fly():
    diagram, batch, singles, logs = _build()
    sim = Simulator(diagram)
    root = sim.get_mutable_context()
    ctx = batch.GetMyContextFromRoot(root)
    sim.AdvanceTo(5.0)
    held = batch.supervisor_state(ctx, 1)
    batch.GetInputPort("frozen").FixValue(ctx, np.arange(batch.n) == 1)
    sim.AdvanceTo(12.0)
    assert batch.supervisor_state(ctx, 1) == held
    for j in (0, 2):
        sctx = singles[j].GetMyContextFromRoot(root)
        assert batch.supervisor_state(ctx, j) == \
            singles[j].supervisor_state(sctx)
    assert batch.supervisor_state(ctx, 0).log != held.log


def test_ports_names_and_initial_position():
    n = len(PLANS)
    batch = BatchSupervisor(plans=PLANS, params=P)
    single = Supervisor(plan=BASE, params=P)
    assert {s.get_name() for s in batch.GetSystems()} == {
        "state_monitor", "mission_logic", "setpoint_generator"}
    # The batch's one extra input: the per-sample frozen flags (last).
    assert batch.get_input_port(batch.num_input_ports() - 1).get_name() \
        == "frozen"
    for kind in ("input", "output"):
        count = getattr(single, f"num_{kind}_ports")()
        assert getattr(batch, f"num_{kind}_ports")() == count + (
            kind == "input")
        for i in range(count):
            bp = getattr(batch, f"get_{kind}_port")(i)
            sp = getattr(single, f"get_{kind}_port")(i)
            assert (bp.get_name(), bp.size()) == (sp.get_name(),
                                                  n * sp.size())
    ctx = batch.CreateDefaultContext()
    xyz = np.array([[0.0, 0.0, 0.15], [1.0, 2.0, 0.15], [-1.0, 0.5, 0.2]])
    batch.set_initial_position(ctx, xyz)
    seg = batch.GetOutputPort("segment").Eval(ctx).reshape(8, n)
    for j in range(n):
        sctx = single.CreateDefaultContext()
        single.set_initial_position(sctx, xyz[j])
        assert batch.supervisor_state(ctx, j).p1 == \
            single.supervisor_state(sctx).p1
        assert list(seg[:3, j]) == list(xyz[j])


def test_bad_input_raises_naming_the_field():
    with pytest.raises(ValueError, match="plans must hold"):
        BatchSupervisor(plans=[], params=P)
    with pytest.raises(ValueError, match=r"plans\[1\]"):
        BatchSupervisor(plans=[BASE, "x"], params=P)
    with pytest.raises(ValueError, match="params"):
        BatchSupervisor(plans=[BASE], params=None)
    batch = BatchSupervisor(plans=PLANS, params=P)
    ctx = batch.CreateDefaultContext()
    with pytest.raises(ValueError, match="positions"):
        batch.set_initial_position(ctx, np.zeros((2, 3)))
    with pytest.raises(ValueError, match="sample j"):
        batch.transition_log(ctx, 3)


def test_disconnected_optional_inputs_mean_what_they_mean_alone():
    # Only ``state`` connected (fixed): the arm counts as arrived, the grasp
    # as holding, the touchdown reads altitude and speed only; each sample
    # starts in its own mode.
    cap = (1.5, 1.2)
    starts = [
        MissionState(mode=Mode.EXTEND_ARM, phase="retrieve",
                     cap=(*cap, 0.0), approach_start=-1.0,
                     p0=(*cap, 0.15), p1=(*cap, 0.15)),
        MissionState(mode=Mode.TAKEOFF, p0=(0.0, 0.0, 3.0),
                     p1=(0.0, 0.0, 3.0)),
        MissionState(mode=Mode.IDLE)]
    xs = [_at(cap[0], cap[1], 0.15), _at(0.0, 0.0, 3.0), _at(0.0, 0.0, 0.15)]
    batch = BatchSupervisor(plans=PLANS, params=P)
    bctx = batch.CreateDefaultContext()
    batch.GetInputPort("state").FixValue(bctx, np.stack(xs, 1).ravel())
    batch.set_supervisor_states(bctx, starts)
    bsim = Simulator(batch, bctx)
    bsim.AdvanceTo(3.0)
    assert batch.modes(bctx) == [Mode.LIFT_OFF, Mode.FLY_TO_SURVEY,
                                 Mode.TAKEOFF]
    for j, plan in enumerate(PLANS):
        sup = Supervisor(plan=plan, params=P)
        sctx = sup.CreateDefaultContext()
        sup.GetInputPort("state").FixValue(sctx, xs[j])
        sup.set_supervisor_state(sctx, starts[j])
        Simulator(sup, sctx).AdvanceTo(3.0)
        assert batch.supervisor_state(bctx, j) == sup.supervisor_state(sctx)
        for name in _OUTPUTS:
            size = sup.GetOutputPort(name).size()
            np.testing.assert_array_equal(
                batch.GetOutputPort(name).Eval(bctx).reshape(size, 3)[:, j],
                sup.GetOutputPort(name).Eval(sctx), err_msg=name)


def _at(x, y, z):
    s = np.zeros(12)
    s[6], s[8], s[10] = z, x, y
    return s
