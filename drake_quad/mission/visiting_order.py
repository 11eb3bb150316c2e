"""Visiting order of the survey points of a spread mission (beyond the
thesis, which lists "multiple sensor deployments at single mission" in 1.4).

The vehicle leaves the base, visits every point once and comes back: a
travelling-salesman tour. For up to ``exact_max`` points every order is
enumerated (exact); beyond that a nearest-neighbour tour is improved by 2-opt.
"""

from __future__ import annotations

import itertools
import math


def tour_length(base, points, order) -> float:
    """[m] base -> points[order[0]] -> ... -> points[order[-1]] -> base."""
    path = [tuple(base)] + [tuple(points[i]) for i in order] + [tuple(base)]
    return sum(math.dist(a, b) for a, b in zip(path[:-1], path[1:]))


def _nearest_neighbour(base, points):
    left = list(range(len(points)))
    order, here = [], tuple(base)
    while left:
        j = min(left, key=lambda k: (math.dist(here, points[k]), k))
        order.append(j)
        left.remove(j)
        here = tuple(points[j])
    return order


def _two_opt(base, points, order):
    best = list(order)
    best_len = tour_length(base, points, best)
    improved = True
    while improved:
        improved = False
        for i in range(len(best) - 1):
            for j in range(i + 1, len(best)):
                cand = best[:i] + best[i:j + 1][::-1] + best[j + 1:]
                cand_len = tour_length(base, points, cand)
                if cand_len < best_len - 1e-12:
                    best, best_len, improved = cand, cand_len, True
    return best


def plan_order(base, points, *, method: str = "auto",
               exact_max: int = 8) -> tuple[list[int], float]:
    """Order in which to visit ``points`` from ``base`` and back.

    method: "exact" (all permutations), "nearest" (nearest neighbour + 2-opt),
    "given" (as listed) or "auto" (exact up to ``exact_max`` points).
    Returns (order, tour length [m]).
    """
    pts = [tuple(float(v) for v in p) for p in points]
    if method not in ("auto", "exact", "nearest", "given"):
        raise ValueError(f"plan_order method = {method!r}; allowed: auto, "
                         "exact, nearest, given")
    n = len(pts)
    if n == 0:
        return [], 0.0
    if method == "given":
        order = list(range(n))
    elif method == "exact" or (method == "auto" and n <= exact_max):
        if n > 10:
            raise ValueError(f"plan_order: exact search over {n} points is "
                             "too large; allowed: at most 10 (use nearest)")
        order = list(min(itertools.permutations(range(n)),
                         key=lambda o: (tour_length(base, pts, o), o)))
    else:
        order = _two_opt(base, pts, _nearest_neighbour(base, pts))
    return order, tour_length(base, pts, order)


__all__ = ["plan_order", "tour_length"]
