"""TV-LQR along optimised transit legs in the mission (thesis Section 7.3).

:func:`plan_transit_legs` plans every leg of the resolved ``transit``
section before the flight: Hermite-Simpson collocation with mesh
refinement (:func:`drake_quad.planning.collocation.solve_trajectory`, the
problem of :func:`drake_quad.planning.transit.leg_problem`: rest to rest at
the cruise altitude, free time, |phi|, |theta| <= max_tilt, keep-out
cylinders of radius + keep_out_margin) on Plant A with the
quadrotor-manipulator's mass and inertia for that leg, and the time-varying
LQR along it (Drake's ``FiniteHorizonLinearQuadraticRegulator`` of Plant A
about the plan, the weights of planning/transit.py).

:class:`TransitController` flies them inside the mission diagram: the
supervisor selects it (controller_mode TRANSIT_LQR, MODE_SPEC's transit
modes) and it reads the supervisor's ``segment``. A segment that starts
within ``match_radius`` of a planned leg's start and ends at its goal flies
that leg from the segment's start time; any other transfer is planned on
entry from the current (measured) state; a planned leg entered more than
``replan_error`` from its start is re-planned at once. After the leg's end, during a
hold (p0 = p1, the arrival retry) and when a solve fails it passes the
flight controller's command through (which holds the goal, or flies the
quintic set-point leg). Every ``check_interval`` the horizontal position
error against the plan (x, y: the measured altitude carries the 0.14 m
noise) is checked; above ``replan_error`` (with more than
``min_replan_horizon`` of the leg left, at most ``max_replans`` times per
leg) the leg is re-planned from the current measured state, warm-started
from the remaining plan (:func:`drake_quad.planning.collocation.replan`,
free time), inside the simulation; a keep-out the disturbance pushed the
vehicle into is shrunk to let the start out. Every start, re-plan and
failed solve is recorded (:meth:`events`).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.controllers import (
    FiniteHorizonLinearQuadraticRegulator,
    FiniteHorizonLinearQuadraticRegulatorOptions, LinearQuadraticRegulator)
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import Linearize

from drake_quad.mission.supervisor.modes import ControllerMode
from drake_quad.planning.collocation import replan, solve_trajectory
from drake_quad.planning.dynamics import MakeSymbolicPlantA
from drake_quad.planning.result import TrajectoryOptimizationError
from drake_quad.planning.transit import Q, R, leg_problem, planning_config
from drake_quad.plants.quadrotor import hover_state
from drake_quad.plants.width import (
    FROZEN_PORT, check_width, frozen_mask, sample_column)


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlannedLeg:
    """A leg planned before the flight with its TV-LQR."""
    leg: object                      # transit_section.TransitLeg
    result: object                   # planning.result.TrajectoryResult
    K: object                        # PiecewisePolynomial (4 x 12)
    k0: object                       # PiecewisePolynomial (4 x 1)
    plan_time: float                 # [s] wall time of solve + LQR


def hover_lqr(x, u, config, drag: float = 0.0):
    """(K, S) of the infinite-horizon LQR of Plant A (with ``drag``, as
    planning.dynamics) linearised at (x, u)."""
    model = MakeSymbolicPlantA(config, drag=drag)
    ctx = model.CreateDefaultContext()
    ctx.SetContinuousState(np.asarray(x, float).ravel())
    model.get_input_port().FixValue(ctx, np.asarray(u, float).ravel())
    lin = Linearize(model, ctx)
    return LinearQuadraticRegulator(lin.A(), lin.B(), Q, R)


def tvlqr(x_traj, u_traj, config, drag: float = 0.0):
    """(K, k0) of the finite-horizon LQR of Plant A along (x, u); its final
    cost is the cost-to-go S of the infinite-horizon LQR at the final
    hover (Qf = Q would leave only rate feedback at the end: K(tf) =
    R^-1 B' Q, B acting on the rates only)."""
    T = x_traj.end_time()
    xf = x_traj.value(T).ravel()
    _, S_end = hover_lqr(hover_state(xf[6], xf[8], xf[10], xf[4]),
                             [config.hover_thrust(False), 0.0, 0.0, 0.0],
                             config, drag)
    model = MakeSymbolicPlantA(config, drag=drag)
    opts = FiniteHorizonLinearQuadraticRegulatorOptions()
    opts.x0, opts.u0, opts.Qf = x_traj, u_traj, S_end
    res = FiniteHorizonLinearQuadraticRegulator(
        model, model.CreateDefaultContext(), x_traj.start_time(), T, Q, R,
        opts)
    return res.K, res.k0


@functools.lru_cache(maxsize=64)
def _plan_leg(transit, leg) -> PlannedLeg:
    t0 = time.perf_counter()
    cfg = planning_config(leg.with_capsule)
    result = solve_trajectory(leg_problem(transit, leg.start, leg.goal),
                              config=cfg)
    K, k0 = tvlqr(result.state_trajectory, result.input_trajectory, cfg,
                  result.problem.drag)
    return PlannedLeg(leg=leg, result=result, K=K, k0=k0,
                      plan_time=time.perf_counter() - t0)


def plan_transit_legs(transit) -> tuple:
    """Every leg of ``transit`` (a ResolvedTransit), planned and with its
    TV-LQR (PlannedLeg each, in the section's order). A leg's plan is a
    function of the section and the leg alone, so it is kept (in this
    process) for the next mission with the same section: missions that
    differ in seed, wind or faults share their plans."""
    key = dataclasses.replace(transit, legs=())
    return tuple(_plan_leg(key, leg) for leg in transit.legs)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Track:
    """The leg being flown: plan on its own time axis 0..T from t_start
    (``result`` None: no plan, the flight controller flies the segment)."""
    key: tuple                       # the supervisor's (t0, p1)
    leg: str
    source: str                      # "planned" | "online" | "flight"
    result: object = None            # TrajectoryResult
    K: object = None                 # PiecewisePolynomial (4 x 12)
    k0: object = None                # PiecewisePolynomial (4 x 1)
    t_start: float = 0.0
    config: object = None
    replans: int = 0
    next_check: float = math.inf

    @property
    def T(self) -> float:
        return 0.0 if self.result is None else self.result.final_time

    def active(self, t) -> bool:
        return self.result is not None and t - self.t_start < self.T

    def reference(self, t):
        tau = min(max(t - self.t_start, 0.0), self.T)
        return (tau, self.result.state_trajectory.value(tau).ravel(),
                self.result.input_trajectory.value(tau).ravel())

    def control(self, t, x):
        tau, xr, ur = self.reference(t)
        return (ur - self.K.value(tau) @ (x - xr)
                - self.k0.value(tau).ravel()), xr

    def __deepcopy__(self, memo):
        return self      # frozen; trajectories are never changed


@dataclasses.dataclass(frozen=True, kw_only=True)
class _State:
    track: _Track | None = None
    active: bool = False             # U below is applied (else U_flight)
    U: tuple = (0.0, 0.0, 0.0, 0.0)
    reference: tuple = (math.nan,) * 12
    events: tuple = ()               # ({"t", "kind", ...}, ...)

    def __deepcopy__(self, memo):
        return self


def _admit_start(problem, x, keep=0.05, tilt_room=0.02):
    """The problem with bounds that admit the start ``x`` (a disturbance
    or the tracking may have put the vehicle there): each keep-out
    cylinder shrunk so that x lies ``keep`` [m] outside it, and the tilt
    bound raised to the tilt of x's body axis (>= |phi|, |theta|, so it
    admits x under either tilt bound) plus ``tilt_room`` [rad] when x
    exceeds it (it stays a constraint; the optimum returns under it when
    it can)."""
    out = []
    for c in problem.cylinders:
        d = math.hypot(x[8] - c.center[0], x[10] - c.center[1])
        out.append(dataclasses.replace(c, radius=min(c.radius, max(
            d - keep, 1e-3))) if d < c.radius + keep else c)
    body = math.acos(max(-1.0, min(1.0, math.cos(x[0]) * math.cos(x[2]))))
    tilt = max(problem.max_tilt, min(body + tilt_room, 1.45))
    return dataclasses.replace(problem, cylinders=tuple(out), max_tilt=tilt)


@dataclasses.dataclass(frozen=True)
class _Samples:
    """The per-sample states of a controller of width n > 1 and the
    samples that have a track or fly one (``engaged``)."""
    states: tuple
    engaged: frozenset = frozenset()

    def __deepcopy__(self, memo):
        return self      # frozen, as each _State


def _per_sample_legs(legs, n: int) -> tuple:
    """n tuples of PlannedLeg: ``legs`` (PlannedLeg each) for every
    sample, or n such sequences, one per sample."""
    legs = tuple(legs)
    if all(isinstance(pl, PlannedLeg) for pl in legs):
        return (legs,) * n
    if len(legs) != n or not all(
            isinstance(one, (list, tuple)) and all(
                isinstance(pl, PlannedLeg) for pl in one) for one in legs):
        raise ValueError(f"TransitController.legs must be PlannedLegs (every "
                         f"sample's) or {n} sequences of them (one per "
                         "sample)")
    return tuple(tuple(one) for one in legs)


class TransitController(LeafSystem):
    """TV-LQR along the optimised transit legs, re-planned on a tracking
    error bound (see the module doc), for ``n`` samples side by side.

    .. pydrake_system::

        name: TransitController
        input_ports:
        - state
        - segment
        - controller_mode
        - U_flight
        - payload_attached (optional)
        - frozen (optional)
        output_ports:
        - U_command
        - reference_state

    - ``state`` (12 n, thesis order): the measured state.
    - ``segment`` (8 n): the supervisor's transfer p0, p1 (x, y, z) [m],
      t0, T [s].
    - ``controller_mode`` (n): a sample flies while this is TRANSIT_LQR
      (and forgets its leg otherwise, so a re-entry starts afresh).
    - ``U_flight`` (4 n): the flight controller's command, passed through
      after the leg's end, during a hold (p0 = p1) and when a plan fails
      (then the quintic set-point leg flies).
    - ``payload_attached`` (n): capsule on board (the mass of a plan made
      in flight); disconnected: none.
    - ``frozen`` (n): a sample flagged > 0.5 (finished or diverged,
      drake_quad.plants.width) is neither tracked nor re-planned any more;
      disconnected: none frozen.
    - ``U_command`` (4 n): u*(t) - K(t)(x - x*(t)) - k0(t) on a leg,
      sampled at ``period`` and held; else ``U_flight``.
    - ``reference_state`` (12 n): x*(t) of the leg flown (held; NaN off a
      leg).

    Ports are component-major (entry i of sample j at i n + j). ``legs``:
    the PlannedLegs every sample may fly, or (n > 1) n sequences of them,
    one per sample (each sample its own plan and TV-LQRs); ``transit``:
    one ResolvedTransit or n of them. The abstract state is the sample's
    leg, command and events at n = 1, the n samples' at n > 1; one
    periodic unrestricted update at ``period``.
    """

    def __init__(self, *, transit, legs, period: float, n: int = 1):
        super().__init__()
        self.n = n = check_width(n, "TransitController")
        self._legs = _per_sample_legs(legs, n)
        self._transit = (tuple(transit) if isinstance(transit, (list, tuple))
                         else (transit,) * n)
        if len(self._transit) != n:
            raise ValueError(f"TransitController.transit must be one "
                             f"ResolvedTransit or {n} of them, got "
                             f"{len(self._transit)}")
        self.period = period
        self._x = self.DeclareVectorInputPort("state", 12 * n)
        self._seg = self.DeclareVectorInputPort("segment", 8 * n)
        self._mode = self.DeclareVectorInputPort("controller_mode", n)
        self._flight = self.DeclareVectorInputPort("U_flight", 4 * n)
        self._payload = self.DeclareVectorInputPort("payload_attached", n)
        self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
        self._s = self.DeclareAbstractState(AbstractValue.Make(
            _State() if n == 1 else _Samples((_State(),) * n)))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0,
                                                    self._update)
        st = self.abstract_state_ticket(self._s)
        self.DeclareVectorOutputPort(
            "U_command", 4 * n, self._calc_U,
            prerequisites_of_calc={st, self._flight.ticket()})
        self.DeclareVectorOutputPort(
            "reference_state", 12 * n, self._calc_reference,
            prerequisites_of_calc={st})

    @property
    def legs(self) -> tuple:
        """The planned legs of the one sample (n = 1)."""
        if self.n != 1:
            raise ValueError(f"TransitController.legs: width {self.n}; use "
                             "planned_legs(sample)")
        return self._legs[0]

    def planned_legs(self, sample: int = 0) -> tuple:
        """Sample ``sample``'s planned legs (PlannedLeg each)."""
        return self._legs[sample]

    def _states(self, context) -> tuple:
        """The n samples' _State."""
        held = context.get_abstract_state(self._s).get_value()
        return (held,) if self.n == 1 else held.states

    def _calc_U(self, context, output):
        if self.n == 1:
            s = context.get_abstract_state(self._s).get_value()
            output.SetFromVector(np.array(s.U) if s.active
                                 else self._flight.Eval(context))
            return
        held = context.get_abstract_state(self._s).get_value()
        U = self._flight.Eval(context).reshape(4, self.n).copy()
        for j in held.engaged:
            if held.states[j].active:
                U[:, j] = held.states[j].U
        output.SetFromVector(U.ravel())

    def _calc_reference(self, context, output):
        output.SetFromVector(np.array(
            [s.reference for s in self._states(context)]).T.ravel())

    def events(self, context, sample: int = 0) -> list[dict]:
        """Sample ``sample``'s leg starts, re-plans and failed solves, in
        time order."""
        return [dict(e) for e in self._states(context)[sample].events]

    # ------------------------------------------------------------ update
    def _update(self, context, state):
        """Each sample that flies a leg, or has one to forget, steps
        (:meth:`_step`); the others (and frozen samples) keep their
        state."""
        n = self.n
        held = context.get_abstract_state(self._s).get_value()
        modes = self._mode.Eval(context)
        if n == 1:
            mode = int(modes[0] + 0.5)
            if mode != ControllerMode.TRANSIT_LQR and held.track is None \
                    and not held.active:
                return
            if not (self._frozen.HasValue(context)
                    and self._frozen.Eval(context)[0] > 0.5):
                state.get_mutable_abstract_state(self._s).set_value(
                    self._step(context, 0, held, mode))
            return
        frozen = frozen_mask(self._frozen, context, n)
        out = state.get_mutable_abstract_state(self._s)
        flying = (modes + 0.5).astype(int) == ControllerMode.TRANSIT_LQR
        work = held.engaged.union(np.flatnonzero(flying & ~frozen).tolist())
        if not work:
            return
        new = list(held.states)
        for j in sorted(work):
            if not frozen[j]:
                new[j] = self._step(context, j, new[j], int(modes[j] + 0.5))
        out.set_value(_Samples(tuple(new), frozenset(
            j for j, s in enumerate(new) if s.track is not None or s.active)))

    def _step(self, context, j, s, mode) -> _State:
        """Sample ``j``'s next _State from ``s`` in controller ``mode``."""
        if mode != ControllerMode.TRANSIT_LQR:
            return _State(events=s.events)
        n, t = self.n, context.get_time()
        x, seg = self._x.Eval(context), self._seg.Eval(context)
        if n > 1:
            x, seg = sample_column(x, j, n), sample_column(seg, j, n)
        key = (float(seg[6]), tuple(float(v) for v in seg[3:6]))
        track, events = s.track, s.events
        if track is None or track.key != key:
            payload = (bool(self._payload.Eval(context)[j] > 0.5)
                       if self._payload.HasValue(context) else None)
            track, ev = self._start(j, key, seg, x, payload, t)
            events += (ev,)
            if track.active(t):
                # Starting off the plan already (a planned leg matched
                # within match_radius): re-plan now, from the hover, not
                # after the TV-LQR has reacted to the offset.
                track, ev = self._check(j, track, x, t)
                if ev is not None:
                    events += (ev,)
        elif track.active(t) and t >= track.next_check - 1e-9:
            track, ev = self._check(j, track, x, t)
            if ev is not None:
                events += (ev,)
        if track.active(t):
            U, xr = track.control(t, x)
            return _State(track=track, active=True,
                          U=tuple(float(v) for v in U),
                          reference=tuple(float(v) for v in xr),
                          events=events)
        return _State(track=track, events=events)

    def _match(self, j, seg, payload):
        """Sample ``j``'s planned leg with the capsule on board as now
        (``payload``, None: unknown) that ends at the segment's goal and
        starts nearest its start, within ``match_radius``; or None."""
        p0, p1 = seg[0:2], seg[3:5]
        best, found = self._transit[j].match_radius, None
        for pl in self._legs[j]:
            d = math.dist(pl.leg.start, p0)
            if math.dist(pl.leg.goal, p1) < 1e-6 and d <= best and (
                    payload is None or pl.leg.with_capsule == payload):
                best, found = d, pl
        return found

    def _start(self, j, key, seg, x, payload, t):
        """The track of sample ``j``'s new segment and its event."""
        p0, p1, t0 = seg[0:3], seg[3:6], float(seg[6])
        pl = self._match(j, seg, payload)
        check = t + self._transit[j].check_interval
        if pl is not None:
            track = _Track(key=key, leg=pl.leg.name, source="planned",
                           result=pl.result, K=pl.K, k0=pl.k0, t_start=t0,
                           config=planning_config(pl.leg.with_capsule),
                           next_check=check)
            return track, {"t": t, "kind": "leg_start", "leg": pl.leg.name,
                           "source": "planned",
                           "duration": pl.result.final_time}
        name = (f"({p0[0]:.2f}, {p0[1]:.2f}) -> ({p1[0]:.2f}, "
                f"{p1[1]:.2f})")
        if math.dist(p0, p1) < 1e-6:          # a hold: the flight controller
            return (_Track(key=key, leg=name, source="flight"),
                    {"t": t, "kind": "leg_start", "leg": name,
                     "source": "flight", "duration": float(seg[7])})
        config = planning_config(bool(payload))
        problem = leg_problem(self._transit[j], p0[:2], p1[:2]).with_start(
            x, goal=tuple(hover_state(p1[2], p1[0], p1[1])))
        try:
            r = solve_trajectory(_admit_start(problem, x), config=config)
        except TrajectoryOptimizationError as e:
            return (_Track(key=key, leg=name, source="flight"),
                    {"t": t, "kind": "plan_failed", "leg": name,
                     "reason": str(e)[:200]})
        K, k0 = tvlqr(r.state_trajectory, r.input_trajectory, config,
                      r.problem.drag)
        track = _Track(key=key, leg=name, source="online", result=r, K=K,
                       k0=k0, t_start=t, config=config, next_check=check)
        return track, {"t": t, "kind": "leg_start", "leg": name,
                       "source": "online", "duration": r.final_time}

    def _check(self, j, track, x, t):
        """Sample ``j``'s tracking-error check: the track (re-planned or
        not) and an event or None."""
        tr = self._transit[j]
        tau, xr, _ = track.reference(t)
        err = math.hypot(x[8] - xr[8], x[10] - xr[10])
        track = dataclasses.replace(track, next_check=t + tr.check_interval)
        if not (err > tr.replan_error and track.replans < tr.max_replans
                and track.T - tau > tr.min_replan_horizon):
            return track, None
        prev = dataclasses.replace(track.result, problem=_admit_start(
            track.result.problem, x))
        try:
            r = replan(prev, t_now=tau, current_state=x, config=track.config)
        except TrajectoryOptimizationError as e:
            return (dataclasses.replace(track, replans=track.replans + 1),
                    {"t": t, "kind": "replan_failed", "leg": track.leg,
                     "error": err, "reason": str(e)[:200]})
        K, k0 = tvlqr(r.state_trajectory, r.input_trajectory, track.config,
                      r.problem.drag)
        new = dataclasses.replace(track, result=r, K=K, k0=k0, t_start=t,
                                  replans=track.replans + 1)
        return new, {"t": t, "kind": "replan", "leg": track.leg,
                     "error": err, "remaining_before": track.T - tau,
                     "duration": r.final_time,
                     "max_tilt": r.problem.max_tilt}


__all__ = ["PlannedLeg", "TransitController", "plan_transit_legs", "tvlqr"]
