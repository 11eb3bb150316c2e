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
entry from the current (measured) state; a hold (p0 = p1, the arrival
retry) is an LQR hover at p1. Every ``check_interval`` the horizontal
position error against the plan is checked; above ``replan_error`` (and
with more than ``min_replan_horizon`` of the leg left, at most
``max_replans`` times per leg) the leg is re-planned from the current
measured state, warm-started from the remaining plan
(:func:`drake_quad.planning.collocation.replan`), inside the simulation.
Every start, re-plan and failed solve is recorded (:meth:`events`).
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.controllers import (
    FiniteHorizonLinearQuadraticRegulator,
    FiniteHorizonLinearQuadraticRegulatorOptions, LinearQuadraticRegulator)
from pydrake.systems.framework import LeafSystem
from pydrake.systems.primitives import Linearize
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.mission.modes import ControllerMode
from drake_quad.planning.collocation import replan, solve_trajectory
from drake_quad.planning.dynamics import MakeSymbolicPlantA
from drake_quad.planning.result import TrajectoryOptimizationError
from drake_quad.planning.transit import Q, R, leg_problem, planning_config
from drake_quad.plants.quadrotor import hover_state


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlannedLeg:
    """A leg planned before the flight with its TV-LQR."""
    leg: object                      # transit_section.TransitLeg
    result: object                   # planning.result.TrajectoryResult
    K: object                        # PiecewisePolynomial (4 x 12)
    k0: object                       # PiecewisePolynomial (4 x 1)
    K_end: object                    # (4 x 12) LQR at the final hover
    plan_time: float                 # [s] wall time of solve + LQR


def hover_lqr(x, u, config):
    """(K, S) of the infinite-horizon LQR of Plant A linearised at (x, u)."""
    model = MakeSymbolicPlantA(config)
    ctx = model.CreateDefaultContext()
    ctx.SetContinuousState(np.asarray(x, float).ravel())
    model.get_input_port().FixValue(ctx, np.asarray(u, float).ravel())
    lin = Linearize(model, ctx)
    return LinearQuadraticRegulator(lin.A(), lin.B(), Q, R)


def tvlqr(x_traj, u_traj, config):
    """(K, k0, K_end) of the finite-horizon LQR of Plant A along (x, u);
    its final cost is the cost-to-go S of the infinite-horizon LQR at the
    final (hover) state, whose gain K_end holds after the leg, so the gain
    is continuous at the end (Qf = Q would leave only rate feedback there:
    K(tf) = R^-1 B' Q)."""
    T = x_traj.end_time()
    xf = x_traj.value(T).ravel()
    K_end, S_end = hover_lqr(hover_state(xf[6], xf[8], xf[10], xf[4]),
                             [config.hover_thrust(False), 0.0, 0.0, 0.0],
                             config)
    model = MakeSymbolicPlantA(config)
    opts = FiniteHorizonLinearQuadraticRegulatorOptions()
    opts.x0, opts.u0, opts.Qf = x_traj, u_traj, S_end
    res = FiniteHorizonLinearQuadraticRegulator(
        model, model.CreateDefaultContext(), x_traj.start_time(), T, Q, R,
        opts)
    return res.K, res.k0, K_end


def plan_transit_legs(transit) -> tuple:
    """Every leg of ``transit`` (a ResolvedTransit), planned and with its
    TV-LQR (PlannedLeg each, in the section's order)."""
    out = []
    for leg in transit.legs:
        t0 = time.perf_counter()
        cfg = planning_config(leg.with_capsule)
        result = solve_trajectory(leg_problem(transit, leg.start, leg.goal),
                                  config=cfg)
        K, k0, K_end = tvlqr(result.state_trajectory,
                             result.input_trajectory, cfg)
        out.append(PlannedLeg(leg=leg, result=result, K=K, k0=k0,
                              K_end=K_end,
                              plan_time=time.perf_counter() - t0))
    return tuple(out)


@dataclasses.dataclass(frozen=True, kw_only=True)
class _Track:
    """The leg being flown: plan on its own time axis 0..T from t_start."""
    key: tuple                       # the supervisor's (t0, p1)
    leg: str
    source: str                      # "planned" | "online" | "hold"
    x: object
    u: object
    K: object
    k0: object
    K_end: object                    # (4 x 12) after the leg
    t_start: float
    T: float
    result: object                   # TrajectoryResult, None for a hold
    config: object
    replans: int = 0
    next_check: float = 0.0

    def reference(self, t):
        tau = min(max(t - self.t_start, 0.0), self.T)
        return tau, self.x.value(tau).ravel(), self.u.value(tau).ravel()

    def control(self, t, x):
        tau, xr, ur = self.reference(t)
        if t - self.t_start >= self.T:      # hover at the goal
            return ur - self.K_end @ (x - xr), xr
        return (ur - self.K.value(tau) @ (x - xr)
                - self.k0.value(tau).ravel()), xr

    def __deepcopy__(self, memo):
        return self      # frozen; trajectories are never changed


@dataclasses.dataclass(frozen=True, kw_only=True)
class _State:
    track: _Track | None = None
    U: tuple = (0.0, 0.0, 0.0, 0.0)
    reference: tuple = (0.0,) * 12
    events: tuple = ()               # ({"t", "kind", ...}, ...)

    def __deepcopy__(self, memo):
        return self


class TransitController(LeafSystem):
    """TV-LQR along the optimised transit legs, re-planned on a tracking
    error bound (see the module doc).

    .. pydrake_system::

        name: TransitController
        input_ports:
        - state
        - segment
        - controller_mode
        - payload_attached (optional)
        output_ports:
        - U_command
        - reference_state

    - ``state`` (12, thesis order): the measured state.
    - ``segment`` (8): the supervisor's transfer p0, p1 (x, y, z) [m], t0,
      T [s].
    - ``controller_mode`` (1): it flies while this is TRANSIT_LQR (and
      forgets its leg otherwise, so a re-entry starts afresh).
    - ``payload_attached`` (1): capsule on board (the mass of a plan made
      in flight); disconnected: none.
    - ``U_command`` (4): u*(t) - K(t)(x - x*(t)) - k0(t), sampled at
      ``period`` and held.
    - ``reference_state`` (12): x*(t) of the leg flown (held).
    """

    def __init__(self, *, transit, legs: tuple, period: float):
        super().__init__()
        self.transit, self.legs, self.period = transit, tuple(legs), period
        self._hover_gain = {}
        self._x = self.DeclareVectorInputPort("state", 12)
        self._seg = self.DeclareVectorInputPort("segment", 8)
        self._mode = self.DeclareVectorInputPort("controller_mode", 1)
        self._payload = self.DeclareVectorInputPort("payload_attached", 1)
        self._s = self.DeclareAbstractState(AbstractValue.Make(_State()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0,
                                                    self._update)
        self.DeclareVectorOutputPort(
            "U_command", 4, lambda c, o: o.SetFromVector(
                np.array(self._get(c).U)),
            prerequisites_of_calc={self.abstract_state_ticket(self._s)})
        self.DeclareVectorOutputPort(
            "reference_state", 12, lambda c, o: o.SetFromVector(
                np.array(self._get(c).reference)),
            prerequisites_of_calc={self.abstract_state_ticket(self._s)})

    def _get(self, context) -> _State:
        return context.get_abstract_state(self._s).get_value()

    def events(self, context) -> list[dict]:
        """Leg starts, re-plans and failed solves, in time order."""
        return [dict(e) for e in self._get(context).events]

    # ------------------------------------------------------------ update
    def _update(self, context, state):
        s = self._get(context)
        t = context.get_time()
        mode = int(self._mode.Eval(context)[0] + 0.5)
        if mode != ControllerMode.TRANSIT_LQR:
            if s.track is not None:
                state.get_mutable_abstract_state(self._s).set_value(
                    dataclasses.replace(s, track=None))
            return
        x = np.asarray(self._x.Eval(context), float)
        seg = np.asarray(self._seg.Eval(context), float)
        key = (float(seg[6]), tuple(float(v) for v in seg[3:6]))
        track, events = s.track, s.events
        if track is None or track.key != key:
            payload = (bool(self._payload.Eval(context)[0] > 0.5)
                       if self._payload.HasValue(context) else False)
            track, ev = self._start(key, seg, x, payload, t)
            events += (ev,)
        elif t >= track.next_check - 1e-9:
            track, ev = self._check(track, x, t)
            if ev is not None:
                events += (ev,)
        U, xr = track.control(t, x)
        state.get_mutable_abstract_state(self._s).set_value(_State(
            track=track, U=tuple(float(v) for v in U),
            reference=tuple(float(v) for v in xr), events=events))

    def _match(self, seg):
        p0, p1 = seg[0:2], seg[3:5]
        for pl in self.legs:
            if math.dist(pl.leg.goal, p1) < 1e-6 and \
                    math.dist(pl.leg.start, p0) <= self.transit.match_radius:
                return pl
        return None

    def _hold(self, key, xyz, t, config, name):
        xr = hover_state(xyz[2], xyz[0], xyz[1])
        ur = np.array([config.hover_thrust(False), 0.0, 0.0, 0.0])
        K = self._hover_gain.get(config.quad.mass)
        if K is None:
            K, _ = hover_lqr(xr, ur, config)
            self._hover_gain[config.quad.mass] = K
        const = PiecewisePolynomial
        return _Track(key=key, leg=name, source="hold",
                      x=const(xr.reshape(-1, 1)), u=const(ur.reshape(-1, 1)),
                      K=const(K), k0=const(np.zeros((4, 1))), K_end=K,
                      t_start=t, T=0.0, result=None, config=config,
                      next_check=math.inf)

    def _start(self, key, seg, x, payload, t):
        """The track of a new segment and its event."""
        p0, p1, t0 = seg[0:3], seg[3:6], float(seg[6])
        pl = self._match(seg)
        check = t + self.transit.check_interval
        if pl is not None:
            r = pl.result
            track = _Track(key=key, leg=pl.leg.name, source="planned",
                           x=r.state_trajectory, u=r.input_trajectory,
                           K=pl.K, k0=pl.k0, K_end=pl.K_end, t_start=t0,
                           T=r.final_time,
                           result=r, config=planning_config(
                               pl.leg.with_capsule), next_check=check)
            return track, {"t": t, "kind": "leg_start", "leg": pl.leg.name,
                           "source": "planned", "duration": r.final_time}
        config = planning_config(payload)
        name = (f"({p0[0]:.2f}, {p0[1]:.2f}) -> ({p1[0]:.2f}, "
                f"{p1[1]:.2f})")
        if math.dist(p0, p1) < 1e-6:
            return (self._hold(key, p1, t, config, name),
                    {"t": t, "kind": "leg_start", "leg": name,
                     "source": "hold", "duration": 0.0})
        problem = leg_problem(self.transit, p0[:2], p1[:2])
        # It ends when the supervisor's transfer does (t0 + T).
        problem = problem.with_start(x, goal=tuple(hover_state(
            p1[2], p1[0], p1[1])), duration=max(float(seg[7]) - (t - t0),
                                                0.5))
        try:
            r = solve_trajectory(problem, config=config)
        except TrajectoryOptimizationError as e:
            return (self._hold(key, x[[8, 10, 6]], t, config, name),
                    {"t": t, "kind": "plan_failed", "leg": name,
                     "reason": str(e)[:200]})
        K, k0, K_end = tvlqr(r.state_trajectory, r.input_trajectory, config)
        track = _Track(key=key, leg=name, source="online",
                       x=r.state_trajectory, u=r.input_trajectory, K=K,
                       k0=k0, K_end=K_end, t_start=t, T=r.final_time, result=r,
                       config=config, next_check=check)
        return track, {"t": t, "kind": "leg_start", "leg": name,
                       "source": "online", "duration": r.final_time}

    def _check(self, track, x, t):
        """The tracking-error check: the track (re-planned or not) and an
        event or None."""
        tr = self.transit
        tau, xr, _ = track.reference(t)
        err = math.hypot(x[8] - xr[8], x[10] - xr[10])
        track = dataclasses.replace(track, next_check=t + tr.check_interval)
        if not (err > tr.replan_error and track.replans < tr.max_replans
                and track.result is not None
                and track.T - tau > tr.min_replan_horizon):
            return track, None
        # The re-planned leg ends when the supervisor's transfer does.
        prev = dataclasses.replace(track.result, problem=dataclasses.replace(
            track.result.problem, duration=track.T))
        try:
            r = replan(prev, t_now=tau, current_state=x, config=track.config)
        except TrajectoryOptimizationError as e:
            return (dataclasses.replace(track, replans=track.replans + 1),
                    {"t": t, "kind": "replan_failed", "leg": track.leg,
                     "error": err, "reason": str(e)[:200]})
        K, k0, K_end = tvlqr(r.state_trajectory, r.input_trajectory,
                             track.config)
        new = dataclasses.replace(
            track, x=r.state_trajectory, u=r.input_trajectory, K=K, k0=k0,
            K_end=K_end,
            t_start=t, T=r.final_time, result=r, replans=track.replans + 1)
        return new, {"t": t, "kind": "replan", "leg": track.leg,
                     "error": err, "remaining_before": track.T - tau,
                     "duration": r.final_time}


__all__ = ["PlannedLeg", "TransitController", "plan_transit_legs", "tvlqr"]
