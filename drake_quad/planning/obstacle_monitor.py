"""Clearance to the obstacles and collisions, measured in the loop.

The vehicle is its body sphere (centre the body origin, radius the arm
length plus the rotor radius by default: it holds the rotor discs); an
obstacle is a solid vertical cylinder standing on the ground (base z = 0,
top at its height). :func:`clearances` is the distance from the sphere to
each cylinder (negative: they overlap); :class:`ObstacleMonitor` keeps the
smallest over a run and ends the run at the first contact (a crash).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus, LeafSystem

#: The ``reason`` a run ended by a collision reports.
COLLISION = "obstacle_collision"


def obstacle_arrays(obstacles):
    """(centers (n, 2), radii (n,), heights (n,)) of the obstacles."""
    if not obstacles:
        return np.zeros((0, 2)), np.zeros(0), np.zeros(0)
    return (np.array([o.center for o in obstacles], float).reshape(-1, 2),
            np.array([o.radius for o in obstacles], float),
            np.array([o.height for o in obstacles], float))


def clearances(position, centers, radii, heights, body_radius: float):
    """[m] (n,) distance from the body sphere at ``position`` (x, y, z) to
    each solid cylinder (negative where they overlap; inside a cylinder,
    minus the depth to its nearest face)."""
    x, y, z = position
    dh = np.hypot(centers[:, 0] - x, centers[:, 1] - y) - radii
    dz = z - heights                          # above the top when > 0
    outside = np.hypot(np.maximum(dh, 0.0), np.maximum(dz, 0.0))
    inside = np.maximum(dh, dz)               # <= 0: both faces beyond
    return np.where((dh > 0.0) | (dz > 0.0), outside, inside) - body_radius


def trajectory_clearance(X, obstacles, body_radius: float) -> float:
    """[m] The smallest clearance over states ``X`` (rows in thesis order:
    x at 8, y at 10, z at 6); inf without obstacles."""
    c, r, h = obstacle_arrays(obstacles)
    if not len(r):
        return math.inf
    X = np.atleast_2d(np.asarray(X, float))
    return float(min(np.min(clearances((row[8], row[10], row[6]), c, r, h,
                                       body_radius)) for row in X))


class ObstacleMonitor(LeafSystem):
    """The body sphere's clearance to the obstacles, sampled every
    ``period``; the smallest is kept and the first contact ends the run.

    .. pydrake_system::

        name: ObstacleMonitor
        input_ports:
        - state
        output_ports:
        - clearance

    - ``state`` (12, thesis order): the true state.
    - ``clearance`` (1) [m]: the smallest clearance so far (inf without
      obstacles or before the first sample).

    At the first sample with a clearance <= 0 the update returns
    ``EventStatus.ReachedTermination`` (reason :data:`COLLISION`) when
    ``stop_on_collision``: the Simulator stops there.
    """

    def __init__(self, *, obstacles, body_radius: float,
                 period: float = 0.01, stop_on_collision: bool = True):
        super().__init__()
        if not body_radius > 0.0:
            raise ValueError(f"ObstacleMonitor: body_radius = "
                             f"{body_radius!r}; allowed: > 0 m")
        if not period > 0.0:
            raise ValueError(f"ObstacleMonitor: period = {period!r}; "
                             f"allowed: > 0 s")
        self.obstacles = tuple(obstacles)
        self.body_radius = float(body_radius)
        self._c, self._r, self._h = obstacle_arrays(self.obstacles)
        self._stop = bool(stop_on_collision)
        self._x = self.DeclareVectorInputPort("state", 12)
        # min clearance, collided (0/1), time of contact, obstacle index.
        self._s = self.DeclareDiscreteState(
            np.array([math.inf, 0.0, math.nan, -1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)
        self.DeclareVectorOutputPort(
            "clearance", 1, lambda c, o: o.SetAtIndex(
                0, c.get_discrete_state(self._s).get_value()[0]),
            prerequisites_of_calc={self.discrete_state_ticket(self._s)})

    def _update(self, context, discrete_state):
        if not len(self._r):
            return EventStatus.DidNothing()
        s = np.array(context.get_discrete_state(self._s).get_value())
        x = self._x.Eval(context)
        d = clearances((x[8], x[10], x[6]), self._c, self._r, self._h,
                       self.body_radius)
        k = int(np.argmin(d))
        s[0] = min(s[0], float(d[k]))
        hit = d[k] <= 0.0 and s[1] < 0.5
        if hit:
            s[1], s[2], s[3] = 1.0, context.get_time(), float(k)
        discrete_state.get_mutable_vector(0).SetFromVector(s)
        if hit and self._stop:
            return EventStatus.ReachedTermination(self, COLLISION)
        return EventStatus.Succeeded()

    def result(self, context) -> dict:
        """{"min_clearance" [m], "collisions" (0 or 1: the run ends at
        the first), "collision_time" [s] or None, "collision_obstacle"
        (index) or None}."""
        s = context.get_discrete_state(self._s).get_value()
        hit = s[1] > 0.5
        return {"min_clearance": float(s[0]), "collisions": int(hit),
                "collision_time": float(s[2]) if hit else None,
                "collision_obstacle": int(s[3]) if hit else None}


__all__ = ["COLLISION", "ObstacleMonitor", "clearances", "obstacle_arrays",
           "trajectory_clearance"]
