"""The online planner as a Drake system (thesis Section 7.3): a route
through the known obstacles, and the receding-horizon problem of
:mod:`drake_quad.planning.horizon` solved along it at a fixed rate; its
plan is the reference the flight controller tracks.

At every tick (``settings.horizon.step``, a periodic unrestricted update)
while a transfer is active:

1. a new transfer (the ``segment`` input changed, or the planner was idle)
   starts its plan from the ``reference`` input (where the flight
   controller was being taken) and plans a route to the segment's goal
   over the obstacles it knows (:mod:`drake_quad.planning.corridors`, or
   Drake's GCS over Iris regions: :mod:`drake_quad.planning.gcs_route`);
2. an obstacle not on the map whose surface comes within
   ``sensing_range`` of the measured position becomes known, and the route
   is planned again from the plan's position;
3. a vehicle more than ``reset_distance`` (horizontally) off its plan
   restarts the plan from its measured horizontal position and velocity
   (and a new route);
4. the horizon problem is solved from the plan's own state at this time,
   each step in the corridor :func:`~drake_quad.planning.route_following.
   assign_corridors` gives it, warm-started from the last plan shifted one
   knot (which the new problem admits). A failed solve keeps the last plan
   (it ends at rest inside the corridors) and is counted and logged.

Between ticks the output follows the plan's held accelerations exactly
(p + v tau + a tau^2 / 2), so the reference is smooth in time.
"""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem

from drake_quad.control.reference import REFERENCE_SIZE, reference_index
from drake_quad.planning.corridors import keep_out_discs, plan_route
from drake_quad.planning.horizon import HorizonProblem
from drake_quad.planning.horizon_model import shifted
from drake_quad.planning.online_settings import PlannerSettings
from drake_quad.planning.planner_state import (
    SLACK_TOLERANCE, STATS_SIZE, count_failure, count_step, hold_plan,
    pack_plan, plan_size, split_plan, statistics_of)
from drake_quad.planning.route_following import (assign_corridors,
                                                 knot_targets,
                                                 start_corridor)

# Reference indices of the z, x, y values (rate +1, acceleration +2).
_REF = {axis: reference_index(axis) for axis in ("x", "y", "z")}
#: Events kept in the log (the counts go on beyond).
MAX_EVENTS = 64


@dataclasses.dataclass(frozen=True)
class _Memory:
    """The abstract state: the route flown and the event log."""
    route: object = None             # corridors.Route or None
    events: tuple = ()

    def __deepcopy__(self, memo):
        return self                  # frozen


def plan_start(ref, wind, drag: float) -> tuple:
    """(p0, v0, f0, df0, u_prev) of a new transfer's plan: the position,
    velocity and acceleration of the ``reference`` input (18), the
    horizontal specific force that gives that acceleration against the
    ``drag`` [1/s] and the held ``wind`` (x, y) [m/s^2], at rest in its
    rate."""
    p0 = np.array([ref[_REF[a]] for a in ("x", "y", "z")])
    v0 = np.array([ref[_REF[a] + 1] for a in ("x", "y", "z")])
    a0 = np.array([ref[_REF[a] + 2] for a in ("x", "y", "z")])
    f0, df0 = a0[:2] + drag * v0[:2] - wind, np.zeros(2)
    return p0, v0, f0, df0, np.array([*f0, a0[2]])


class OnlinePlanner(LeafSystem):
    """The receding-horizon planner around obstacles (see the module doc).

    .. pydrake_system::

        name: OnlinePlanner
        input_ports:
        - state
        - reference
        - segment
        - mode (optional)
        - wind (optional)
        output_ports:
        - reference
        - status

    - ``state`` (12, thesis order): the measured state (sensing range,
      resets).
    - ``reference`` (18): the reference the mission gives (channels phi,
      theta, psi, z, x, y; value, rate, acceleration); passed through
      while no transfer is active, its position and rate start each plan,
      its yaw is kept.
    - ``segment`` (8): the transfer p0 (x, y, z), p1 (x, y, z) [m], t0, T
      [s]; a transfer with p0 and p1 less than 1 cm apart horizontally is
      a hold (not planned).
    - ``mode`` (1): the planner plans while this (rounded) is one of
      ``active_modes``. Disconnected: every transfer is planned.
    - ``wind`` (6): the wind accelerations (rows phi, theta, psi, z, x, y,
      as the plant's and the flight controller's ``wind``); its x, y are
      held over the horizon. Disconnected: no wind.
    - ``reference`` (18, output): the input with z, x, y (value, rate,
      acceleration) from the plan while a transfer is active: the position
      and velocity the vehicle flies in the plan's model (drag and the
      attitude lag included), and as acceleration the commanded one: the
      horizontal specific force u_xy, which the flight controller's
      position loop (Eq 4.44-4.45) turns into the tilt, and u_z.
    - ``status`` (4): active (0/1), failed solves, route plans,
      obstacles known.

    ``obstacles``: the vertical cylinders (``center``, ``radius``,
    ``height``); ``known``: which are on the map (the rest become known
    within ``settings.sensing_range``; None: all known).
    """

    def __init__(self, *, settings: PlannerSettings, obstacles=(),
                 known=None, active_modes=None):
        super().__init__()
        self.settings = settings
        self.obstacles = tuple(obstacles)
        n_obs = len(self.obstacles)
        self.known_at_start = (tuple(True for _ in self.obstacles)
                               if known is None else
                               tuple(bool(k) for k in known))
        if len(self.known_at_start) != n_obs:
            raise ValueError(f"OnlinePlanner: known has "
                             f"{len(self.known_at_start)} entries for "
                             f"{n_obs} obstacles")
        self.active_modes = (None if active_modes is None
                             else frozenset(int(m) for m in active_modes))
        self._problem = HorizonProblem(settings.horizon)
        self._discs = keep_out_discs(self.obstacles, settings.inflation)
        N = settings.horizon.steps
        self._N = N
        self._x = self.DeclareVectorInputPort("state", 12)
        self._ref = self.DeclareVectorInputPort("reference", REFERENCE_SIZE)
        self._seg = self.DeclareVectorInputPort("segment", 8)
        self._mode = self.DeclareVectorInputPort("mode", 1)
        self._wind = self.DeclareVectorInputPort("wind", 6)
        # The plan and the statistics (layouts: planning.planner_state).
        self._plan = self.DeclareDiscreteState(plan_size(N))
        self._stats = self.DeclareDiscreteState(STATS_SIZE)
        self._known = self.DeclareDiscreteState(np.array(
            self.known_at_start, float) if n_obs else np.zeros(0))
        self._memory = self.DeclareAbstractState(AbstractValue.Make(
            _Memory()))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            settings.horizon.step, 0.0, self._update)
        plan_ticket = {self.discrete_state_ticket(self._plan),
                       self._ref.ticket(), self.time_ticket()}
        self.DeclareVectorOutputPort("reference", REFERENCE_SIZE,
                                     self._calc_reference,
                                     prerequisites_of_calc=plan_ticket)
        self.DeclareVectorOutputPort(
            "status", 4, self._calc_status, prerequisites_of_calc={
                self.discrete_state_ticket(self._plan),
                self.discrete_state_ticket(self._stats),
                self.discrete_state_ticket(self._known)})

    # ------------------------------------------------------------ layout
    def plan_at(self, plan_vector, t):
        """(p (3), v (3), f (2), df (2), u (3)) of a stored plan at time
        ``t`` (held commands; at rest at the last knot after it)."""
        return self._problem.state_at(split_plan(plan_vector, self._N)[:5],
                                      t - plan_vector[1], plan_vector[7:9])

    # ----------------------------------------------------------- outputs
    def _calc_reference(self, context, output):
        ref = np.array(self._ref.Eval(context), float)
        plan = context.get_discrete_state(self._plan).get_value()
        if plan[0] > 0.5:
            p, v, _, _, u = self.plan_at(plan, context.get_time())
            for i, axis in enumerate(("x", "y", "z")):
                j = _REF[axis]
                ref[j:j + 3] = p[i], v[i], u[i]
        output.SetFromVector(ref)

    def _calc_status(self, context, output):
        plan = context.get_discrete_state(self._plan).get_value()
        st = context.get_discrete_state(self._stats).get_value()
        known = context.get_discrete_state(self._known).get_value()
        output.SetFromVector([plan[0], st[1], st[2] + st[3],
                              float(np.sum(known))])

    # ----------------------------------------------------------- reading
    def statistics(self, context) -> dict:
        """Counts and step times of this context's run: solves, failures,
        routes, reroutes, resets, last_failure_time, slack_steps (plans
        with a knot more than SLACK_TOLERANCE out of its corridor) and
        max_slack [m], the max, median and
        P95 step time [s] (build + solve of the horizon problem; wall
        ``*_step_time`` and process CPU ``*_step_cpu``), the max route time
        [s], and both histograms (``histogram``, ``histogram_cpu``)."""
        return statistics_of(np.array(
            context.get_discrete_state(self._stats).get_value()))

    def events(self, context) -> list[dict]:
        """Routes, re-routes, resets and failed solves, in time order (at
        most MAX_EVENTS)."""
        return [dict(e) for e in
                context.get_abstract_state(self._memory).get_value().events]

    def route(self, context):
        """The route of the transfer flown (or last flown), or None."""
        return context.get_abstract_state(self._memory).get_value().route

    # ------------------------------------------------------------ update
    def _active(self, context, seg) -> bool:
        if math.hypot(seg[3] - seg[0], seg[4] - seg[1]) < 0.01:
            return False
        if self.active_modes is None or not self._mode.HasValue(context):
            return True
        return int(round(self._mode.Eval(context)[0])) in self.active_modes

    def _route(self, start_xy, goal_xy, known):
        """(route or None, wall time [s]) over the known obstacles."""
        t0 = time.perf_counter()
        s = self.settings
        discs = self._discs.subset(known > 0.5)
        if s.route_method == "gcs":
            from drake_quad.planning.gcs_route import gcs_route
            route = gcs_route(start_xy, goal_xy, discs,
                              reach=s.corridor_reach)
        else:
            route = plan_route(start_xy, goal_xy, discs,
                               route_clearance=s.route_clearance,
                               reach=s.corridor_reach)
        return route, time.perf_counter() - t0

    def _update(self, context, state):
        t = context.get_time()
        plan = np.array(context.get_discrete_state(self._plan).get_value())
        seg = np.asarray(self._seg.Eval(context), float)
        plan_out = state.get_mutable_discrete_state(self._plan)
        if not self._active(context, seg):
            if plan[0] > 0.5:
                plan[0] = 0.0
                plan_out.SetFromVector(plan)
            return
        stats = np.array(context.get_discrete_state(self._stats).get_value())
        known = np.array(context.get_discrete_state(self._known).get_value())
        memory = context.get_abstract_state(self._memory).get_value()
        route, events = memory.route, memory.events
        x = np.asarray(self._x.Eval(context), float)
        s, N = self.settings, self._N
        wind = (np.asarray(self._wind.Eval(context), float)[4:6]
                if self._wind.HasValue(context) else np.zeros(2))
        goal = seg[3:6]

        def log(kind, **data):
            nonlocal events
            if len(events) < MAX_EVENTS:
                events += ({"t": t, "kind": kind, **data},)

        def new_route(start, why):
            r, wall = self._route(start[:2], goal[:2], known)
            stats[2 if why == "route" else 3] += 1
            stats[10] = max(stats[10], wall)
            log(why, start=[float(v) for v in start[:2]],
                length=None if r is None else r.length, time=wall)
            return r

        new_leg = (plan[0] < 0.5 or plan[2] != seg[6]
                   or np.any(plan[3:6] != goal))
        if new_leg:
            p0, v0, f0, df0, u_prev = plan_start(
                np.asarray(self._ref.Eval(context), float), wind,
                s.horizon.drag)
            route = new_route(p0, "route")
            warm = None
        else:
            p0, v0, f0, df0, u_prev = self.plan_at(plan, t)
            warm = shifted(*split_plan(plan, N)[:5], plan[7:9]) \
                if abs(t - plan[1] - s.horizon.step) < 1e-6 else None
        # Obstacles that come into sensing range.
        if len(known):
            d = (np.hypot(self._discs.centers[:, 0] - x[8],
                          self._discs.centers[:, 1] - x[10])
                 - (self._discs.radii - s.inflation))
            seen = (known < 0.5) & (d <= s.sensing_range)
            if seen.any():
                known[seen] = 1.0
                log("obstacle_seen", obstacles=[int(i) for i in
                                                np.flatnonzero(seen)])
                route = new_route(p0, "reroute")
                warm = None
        # A vehicle far off its plan restarts it where it is.
        off = math.hypot(x[8] - p0[0], x[10] - p0[1])
        if off > s.reset_distance:
            stats[4] += 1
            log("reset", offset=off)
            p0 = np.array([x[8], x[10], p0[2]])
            v0 = np.array([x[9], x[11], v0[2]])
            route = new_route(p0, "reroute")
            warm = None
        header = np.array([1.0, t, seg[6], *goal, 0.0, *wind])
        if route is None:
            # No way to the goal: hold where the plan is, at rest.
            count_failure(stats, t)
            log("no_route")
            plan_out.SetFromVector(hold_plan(header, p0, N))
            self._store(state, stats, known, route, events)
            return
        if warm is None:
            q = np.tile(p0, (N + 1, 1))
            j_min = start_corridor(route, p0)
        else:
            q = warm[0]
            j_min = int(plan[6])
        assignment = assign_corridors(route, q[:, :2], j_min)
        targets = knot_targets(route, assignment, goal[2])
        sol = self._problem.solve(
            (p0, v0, f0, df0), u_prev, targets,
            [route.corridors[j] for j in assignment],
            guess=None if warm is None else self._problem.pack(*warm),
            wind=wind)
        count_step(stats, sol.build_time + sol.solve_time, sol.cpu_time)
        if sol.success:
            slack = float(np.max(sol.slack))
            if slack > SLACK_TOLERANCE:
                stats[11] += 1
                stats[12] = max(stats[12], slack)
                log("corridor_slack", slack=slack)
            header[6] = assignment[0]
            plan_out.SetFromVector(pack_plan(header, sol.p, sol.v, sol.f,
                                             sol.df, sol.u, assignment))
        else:
            count_failure(stats, t)
            log("solve_failed", status=sol.status)
            if new_leg:
                # Nothing to keep yet: hold the start, at rest.
                plan_out.SetFromVector(hold_plan(header, p0, N))
        self._store(state, stats, known, route, events)

    def _store(self, state, stats, known, route, events):
        state.get_mutable_discrete_state(self._stats).SetFromVector(stats)
        if len(known):
            state.get_mutable_discrete_state(self._known).SetFromVector(
                known)
        state.get_mutable_abstract_state(self._memory).set_value(
            _Memory(route=route, events=events))


__all__ = ["MAX_EVENTS", "OnlinePlanner", "plan_start"]
