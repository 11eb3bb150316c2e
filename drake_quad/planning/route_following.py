"""How the receding-horizon problem follows a :class:`Route`: which
corridor holds each step of the horizon, and where each knot is pulled.

The corridors of a route are ordered; consecutive ones share a waypoint.
Each step k of the horizon (knots k, k + 1) is given one corridor j_k,
never going back along the route (j_k >= j_k-1 >= j_min, j_min the
corridor the last plan started in). :func:`assign_corridors` picks, for
the last plan shifted one knot (the warm start), the furthest corridor
that holds that step of it: the warm start then satisfies every corridor
constraint of the next problem, and a step that already reached the
overlap of two corridors moves on to the next one. A knot in corridor j
is pulled towards the waypoint that ends it, w_j+1 (the goal in the last
one): :func:`knot_targets`. Once the knots reach the shared waypoint they
lie in the next corridor, are assigned to it and pulled to the next
waypoint, so the plan rounds every corner inside the corridors' overlap.
"""

from __future__ import annotations

import numpy as np

from drake_quad.planning.corridors import Route


def containing(route: Route, p, first: int = 0) -> list[int]:
    """Indices >= ``first`` of the corridors that hold ``p`` (x, y)."""
    return [j for j in range(first, len(route.corridors))
            if route.corridors[j].contains(p)]


def start_corridor(route: Route, p) -> int:
    """The furthest corridor that holds ``p`` (0 when none does)."""
    inside = containing(route, p)
    return max(inside) if inside else 0


def assign_corridors(route: Route, knots_xy, j_min: int) -> list[int]:
    """(N,) corridor index of each step of a horizon whose warm-start
    knots are ``knots_xy`` (N + 1, 2): for step k the largest j >= the
    previous step's that holds both of its knots, else the previous
    step's index."""
    q = np.asarray(knots_xy, float)
    m = len(route.corridors)
    out, j_prev = [], min(max(j_min, 0), m - 1)
    inside = np.array([[c.contains(p) for c in route.corridors] for p in q])
    for k in range(len(q) - 1):
        both = inside[k] & inside[k + 1]
        both[:j_prev] = False
        hit = np.flatnonzero(both)
        j_prev = int(hit[-1]) if hit.size else j_prev
        out.append(j_prev)
    return out


def knot_targets(route: Route, assignment, z_goal: float) -> np.ndarray:
    """(N, 3) target of knots 1..N: knot k + 1 ends step k, in corridor
    j = assignment[k], and is pulled to waypoint j + 1 (at ``z_goal``)."""
    wp = route.waypoints
    xy = wp[np.minimum(np.asarray(assignment, int) + 1, len(wp) - 1)]
    return np.column_stack([xy, np.full(len(xy), float(z_goal))])


__all__ = ["assign_corridors", "containing", "knot_targets",
           "start_corridor"]
