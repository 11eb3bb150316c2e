"""The decision block of thesis Fig 5.1: the pure transition function of the
mission automaton (:func:`transition`) and :class:`MissionLogic`, the Drake
system that calls it in a periodic unrestricted update."""

from __future__ import annotations

import math

from pydrake.common.value import AbstractValue
from pydrake.systems.framework import EventStatus, LeafSystem

from drake_quad.mission.logic_state import (
    Context, LogicInputs, MissionState, Transition, event, initial_state,
    replace)
from drake_quad.mission.mode_spec import MODE_SPEC, Guard
from drake_quad.mission.params import MissionPlan, SupervisorParams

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
    """The :class:`LogicInputs` of one update from the port values:
    ``xf`` the 12 filtered states, ``U1`` [N], ``cap_p`` (3) [m],
    ``cap_valid`` (> 0.5: valid), ``cap_age`` [s], ``arm`` (2),
    ``holding`` (> 0.5: holding); None = that port is disconnected (the
    capsule fix needs ``cap_valid``; without ``cap_age`` its age is 0, and
    an infinite age is no fix). Pure (MissionLogic and the batch call it)."""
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


class MissionLogic(LeafSystem):
    """The decision block of Fig 5.1: the automaton of Figs 5.2/5.3.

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
        output_ports:
        - mission_state
        - mode

    ``filtered_state`` (12) is the state monitor's output. Disconnected
    optional inputs: ``U`` -- the touchdown guard uses altitude and vertical
    speed only; capsule ports -- never found; ``arm_state`` -- the arm
    counts as arrived after ``arm_dwell``; ``holding`` -- a grasp that passed
    the ZOR check counts as successful.

    ``mission_state`` (abstract) is the :class:`MissionState` (mode,
    counters, segment, transition log, events); ``mode`` (1) its
    :class:`Mode` value. A periodic unrestricted update at ``rate_hz`` calls
    :func:`transition`.
    """

    def __init__(self, *, plan: MissionPlan, params: SupervisorParams):
        super().__init__()
        self.plan, self.params = plan, params
        self._x = self.DeclareVectorInputPort("filtered_state", 12)
        self._U = self.DeclareVectorInputPort("U", 4)
        self._cap_p = self.DeclareVectorInputPort("capsule_position_W", 3)
        self._cap_valid = self.DeclareVectorInputPort("capsule_valid", 1)
        self._cap_age = self.DeclareVectorInputPort("capsule_age", 1)
        self._arm = self.DeclareVectorInputPort("arm_state", 2)
        self._holding = self.DeclareVectorInputPort("holding", 1)
        self._s = self.DeclareAbstractState(
            AbstractValue.Make(initial_state(plan, params)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            1.0 / params.rate_hz, 0.0, self._update)
        dep = {self.abstract_state_ticket(self._s)}
        self.DeclareAbstractOutputPort(
            "mission_state", lambda: AbstractValue.Make(MissionState()),
            lambda ctx, out: out.set_value(self.mission_state(ctx)),
            prerequisites_of_calc=dep)
        self.DeclareVectorOutputPort(
            "mode", 1, lambda ctx, out: out.SetAtIndex(
                0, float(self.mission_state(ctx).mode)),
            prerequisites_of_calc=dep)

    def mission_state(self, context) -> MissionState:
        return context.get_abstract_state(self._s).get_value()

    def set_mission_state(self, context, state: MissionState) -> None:
        context.SetAbstractState(self._s, state)

    def read_inputs(self, context) -> LogicInputs:
        has = self._cap_valid.HasValue(context)
        return logic_inputs(
            self._x.Eval(context).tolist(),
            U1=(float(self._U.Eval(context)[0])
                if self._U.HasValue(context) else None),
            cap_p=self._cap_p.Eval(context).tolist() if has else None,
            cap_valid=float(self._cap_valid.Eval(context)[0]) if has
            else None,
            cap_age=(float(self._cap_age.Eval(context)[0])
                     if has and self._cap_age.HasValue(context) else None),
            arm=(self._arm.Eval(context).tolist()
                 if self._arm.HasValue(context) else None),
            holding=(float(self._holding.Eval(context)[0])
                     if self._holding.HasValue(context) else None))

    def _update(self, context, state):
        old = self.mission_state(context)
        if MODE_SPEC[old.mode].terminal:
            return EventStatus.DidNothing()
        new, _ = transition(old, self.read_inputs(context), self.params,
                            context.get_time(), plan=self.plan)
        state.get_mutable_abstract_state(self._s).set_value(new)
        return EventStatus.Succeeded()


__all__ = ["MissionLogic", "logic_inputs", "transition"]
