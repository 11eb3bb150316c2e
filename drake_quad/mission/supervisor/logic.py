"""The decision block of thesis Fig 5.1: the pure transition function of the
mission automaton (:func:`transition`) and :class:`MissionLogic`, the Drake
system that calls it, per sample of a batch of width n, in a periodic
unrestricted update."""

from __future__ import annotations

import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_quad.mission.supervisor.logic_state import (
    Context, LogicInputs, MissionState, SampleStates, Transition, event,
    initial_state, replace)
from drake_quad.mission.supervisor.mode_spec import MODE_SPEC, Guard
from drake_quad.mission.supervisor.params import MissionPlan, SupervisorParams
from drake_quad.plants.width import (
    FROZEN_PORT, check_width, per_sample, row_of, set_output)

_EPS = 1e-9  # [s] dwell comparisons tolerate the update grid's rounding


def _fresh_fix(s: MissionState, inp: LogicInputs, p: SupervisorParams,
               t: float) -> tuple[MissionState, LogicInputs]:
    """Keeps the latest fresh vision fix; ``inputs.cap_valid`` becomes
    "fresh" for the guards. On the final approach, fixes below
    ``refine_min_altitude`` are ignored (the cap fills the near field)."""
    fresh = inp.cap_valid and inp.cap_age <= p.fresh_age
    if fresh and MODE_SPEC[s.mode].final_approach and \
            inp.position[2] < p.refine_min_altitude:
        fresh = False
    if fresh:
        s = replace(s, cap=(inp.cap_p[0], inp.cap_p[1], t - inp.cap_age))
    return s, replace(inp, cap_valid=fresh)


def _flare(s: MissionState, inp: LogicInputs, p: SupervisorParams,
           t: float) -> MissionState:
    """Starts the flare (the thrust ceiling of a descent's end) once the
    filtered altitude and vertical speed are low; clears it elsewhere."""
    if not MODE_SPEC[s.mode].flare:
        return s if s.flare is None else replace(s, flare=None)
    z, vz = inp.position[2], inp.velocity[2]
    if s.flare is None and p.flare_time > 0.0 and z < p.flare_altitude \
            and abs(vz) < p.flare_max_speed:
        u1 = inp.U1 if inp.U1 is not None else p.flare_floor
        s = replace(s, flare=(t, max(float(u1), p.flare_floor)))
        s = event(s, t, "flare", index=s.index, z=z, U1=u1)
    return s


def _timer(timers: dict, gd: Guard, held: bool, p: SupervisorParams,
           t: float) -> bool:
    """Updates the guard's own dwell timer; True once it fires."""
    if not held:
        timers.pop(gd.name, None)
        return False
    if gd.dwell is None:
        return True
    since = timers.setdefault(gd.name, t)
    return t - since >= getattr(p, gd.dwell) - _EPS


def transition(state: MissionState, inputs: LogicInputs,
               params: SupervisorParams, t: float, *,
               plan: MissionPlan) -> tuple[MissionState, Transition | None]:
    """One update of the automaton at time ``t`` [s]: the in-mode updates
    (vision fix, flare, set-point refinement), then the guards of the mode
    in table order, each with its own dwell timer; the first that fires
    takes its first exit whose branch holds. Returns the new state and the
    transition taken (None if the mode stays). Pure: no Drake, no I/O."""
    spec = MODE_SPEC[state.mode]
    if spec.terminal:
        return state, None
    c = Context(params=params, plan=plan)
    s, inp = _fresh_fix(state, inputs, params, t)
    s = _flare(s, inp, params, t)
    if spec.during is not None:
        s = spec.during(s, inp, c, t)
    timers = dict(s.timers)
    for gd in spec.guards:
        if not _timer(timers, gd, gd.condition(s, inp, c, t), params, t):
            continue
        if gd.record is not None:
            s = gd.record(s, inp, c, t)
        ex = next(e for e in gd.exits if e.when is None or e.when(s, c))
        s, reason = ex.reset(s, inp, c, t)
        tr = Transition(t=t, source=state.mode, target=ex.target,
                        guard=gd.name, reason=reason)
        s = replace(s, mode=ex.target, t_enter=t, timers=(), log=s.log + (tr,),
                    arrival_retries=(s.arrival_retries
                                     if ex.target == state.mode else 0))
        return s, tr
    return replace(s, timers=tuple(timers.items())), None


def logic_inputs(xf, *, U1=None, cap_p=None, cap_valid=None, cap_age=None,
                 arm=None, holding=None) -> LogicInputs:
    """The :class:`LogicInputs` of one update of one sample from its port
    values: ``xf`` the 12 filtered states, ``U1`` [N], ``cap_p`` (3) [m],
    ``cap_valid`` (> 0.5: valid), ``cap_age`` [s], ``arm`` (2),
    ``holding`` (> 0.5: holding); None = that port is disconnected (the
    capsule fix needs ``cap_valid``; without ``cap_age`` its age is 0, and
    an infinite age is no fix). Pure."""
    kw = dict(xf=tuple(xf))
    if U1 is not None:
        kw["U1"] = U1
    if cap_valid is not None:
        age = cap_age if cap_age is not None else 0.0
        kw["cap_valid"] = bool(cap_valid > 0.5 and math.isfinite(age))
        kw["cap_age"] = age
        kw["cap_p"] = tuple(cap_p)
    if arm is not None:
        kw["arm"] = tuple(arm)
    if holding is not None:
        kw["holding"] = bool(holding > 0.5)
    return LogicInputs(**kw)


def _sample_lists(port, context, size: int, n: int):
    """A component-major input's value as n per-sample lists of ``size``
    floats (None when the port is disconnected)."""
    if not port.HasValue(context):
        return None
    value = port.Eval(context)
    if n == 1:
        return [value.tolist()]
    return value.reshape(size, n).T.tolist()


class MissionLogic(LeafSystem):
    """The decision block of Fig 5.1: the automaton of Figs 5.2/5.3, for
    each of n samples (n = 1: one mission).

    .. pydrake_system::

        name: MissionLogic
        input_ports:
        - filtered_state
        - U (optional)
        - capsule_position_W (optional)
        - capsule_valid (optional)
        - capsule_age (optional)
        - arm_state (optional)
        - holding (optional)
        - frozen (optional)
        output_ports:
        - mission_state
        - mode

    Vector ports are component-major (entry i of sample j at i n + j):
    ``filtered_state`` (12 n) is the state monitor's output, ``U`` (4 n),
    ``capsule_position_W`` (3 n), ``capsule_valid``, ``capsule_age`` (n),
    ``arm_state`` (2 n), ``holding`` (n). Disconnected optional inputs,
    for every sample: ``U`` -- the touchdown guard uses altitude and
    vertical speed only; capsule ports -- never found; ``arm_state`` -- the
    arm counts as arrived after ``arm_dwell``; ``holding`` -- a grasp that
    passed the ZOR check counts as successful; ``frozen`` (n, > 0.5 =
    frozen) -- no sample is frozen.

    ``mission_state`` (abstract) is the :class:`MissionState` (mode,
    counters, segment, transition log, events) at n = 1, the
    :class:`SampleStates` (the n MissionStates) at n > 1; ``mode`` (n) their
    :class:`Mode` values. A periodic unrestricted update at ``rate_hz``
    calls :func:`transition` for every sample neither in a terminal mode
    nor frozen (a frozen sample's state holds); when there is none, it
    does nothing.

    ``plan``: one MissionPlan for every sample or a sequence of n (one per
    sample); ``params``: one SupervisorParams for every sample or a
    sequence of n that differ only in what the transitions read per sample
    (``descent_offset``; the update rate is sample 0's).
    """

    def __init__(self, *, plan, params, n: int = 1):
        super().__init__()
        n = self.n = check_width(n, "MissionLogic")
        self.plans = tuple(per_sample(plan, n, MissionPlan,
                                      "MissionLogic.plan"))
        self.sample_params = tuple(per_sample(
            params, n, SupervisorParams, "MissionLogic.params"))
        self.params = params = self.sample_params[0]
        self._x = self.DeclareVectorInputPort("filtered_state", 12 * n)
        self._U = self.DeclareVectorInputPort("U", 4 * n)
        self._cap_p = self.DeclareVectorInputPort("capsule_position_W", 3 * n)
        self._cap_valid = self.DeclareVectorInputPort("capsule_valid", n)
        self._cap_age = self.DeclareVectorInputPort("capsule_age", n)
        self._arm = self.DeclareVectorInputPort("arm_state", 2 * n)
        self._holding = self.DeclareVectorInputPort("holding", n)
        self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
        initial = self._value_of(
            [initial_state(p, params) for p in self.plans])
        self._s = self.DeclareAbstractState(AbstractValue.Make(initial))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            1.0 / params.rate_hz, 0.0, self._update)
        dep = {self.abstract_state_ticket(self._s)}
        self.DeclareAbstractOutputPort(
            "mission_state", lambda: AbstractValue.Make(initial),
            lambda ctx, out: out.set_value(self._value(ctx)),
            prerequisites_of_calc=dep)
        self.DeclareVectorOutputPort(
            "mode", n, lambda ctx, out: set_output(out, row_of([
                float(s.mode) for s in self.mission_states(ctx)])),
            prerequisites_of_calc=dep)

    def _value(self, context):
        """The abstract state's value: a MissionState or SampleStates."""
        return context.get_abstract_state(self._s).get_value()

    def _value_of(self, states):
        """The abstract state's value holding ``states`` (n of them)."""
        return states[0] if self.n == 1 else SampleStates(states)

    def mission_states(self, context) -> tuple:
        """The n :class:`MissionState` (``context``: this system's)."""
        value = self._value(context)
        return (value,) if self.n == 1 else value

    def mission_state(self, context, j: int = 0) -> MissionState:
        """Sample ``j``'s :class:`MissionState`."""
        value = self._value(context)
        return (value,)[j] if self.n == 1 else value[j]

    def set_mission_states(self, context, states) -> None:
        """Sets the n mission states (a sequence of n MissionState)."""
        states = list(states)
        if len(states) != self.n or not all(
                isinstance(s, MissionState) for s in states):
            raise ValueError(f"MissionLogic: states must be n = {self.n} "
                             "MissionState")
        context.SetAbstractState(self._s, self._value_of(states))

    def read_inputs(self, context, samples) -> dict:
        """{j: LogicInputs} of the samples ``samples``; each port is
        evaluated once for all of them."""
        n = self.n
        X = _sample_lists(self._x, context, 12, n)
        U = (self._U.Eval(context)[:n].tolist()
             if self._U.HasValue(context) else None)
        has = self._cap_valid.HasValue(context)
        cap_p = _sample_lists(self._cap_p, context, 3, n) if has else None
        valid = self._cap_valid.Eval(context).tolist() if has else None
        age = (self._cap_age.Eval(context).tolist()
               if has and self._cap_age.HasValue(context) else None)
        arm = _sample_lists(self._arm, context, 2, n)
        holding = (self._holding.Eval(context).tolist()
                   if self._holding.HasValue(context) else None)
        return {j: logic_inputs(
            X[j], U1=None if U is None else U[j],
            cap_p=None if cap_p is None else cap_p[j],
            cap_valid=None if valid is None else valid[j],
            cap_age=None if age is None else age[j],
            arm=None if arm is None else arm[j],
            holding=None if holding is None else holding[j])
            for j in samples}

    def _update(self, context, state):
        old = self.mission_states(context)
        frozen = (self._frozen.Eval(context).tolist()
                  if self._frozen.HasValue(context) else None)
        active = [j for j, s in enumerate(old)
                  if not MODE_SPEC[s.mode].terminal
                  and (frozen is None or frozen[j] <= 0.5)]
        if not active:
            return EventStatus.DidNothing()
        inputs = self.read_inputs(context, active)
        t = context.get_time()
        new = list(old)
        for j in active:
            new[j], _ = transition(old[j], inputs[j],
                                   self.sample_params[j], t,
                                   plan=self.plans[j])
        state.get_mutable_abstract_state(self._s).set_value(
            self._value_of(new))
        return EventStatus.Succeeded()


__all__ = ["MissionLogic", "logic_inputs", "transition"]
