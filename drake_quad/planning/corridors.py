"""The free space around vertical obstacles as convex regions, and a route
over them (thesis Section 7.3: "a convex representation of the obstacle").

Every obstacle is a vertical cylinder; in the horizontal plane of a transit
leg it is a disc, kept out with the vehicle's body-sphere radius and a
margin added (:func:`keep_out_discs`).

- :func:`shortest_route`: the shortest polyline from a start to a goal
  around the discs, on the visibility graph of their circumscribed regular
  polygons (each disc's polygon contains it; the graph's shortest path is
  within 1 / cos(pi / M) - 1 (8 % for M = 8) of the true shortest path around the discs),
  by Dijkstra's algorithm (scipy).
- :func:`safe_corridor`: a convex polygon (half-planes) that contains one
  straight route segment and no point of any disc: the domain box around
  the segment, and for every nearby disc the half-plane through the
  disc's tangent at the point facing the segment's closest point. The
  segment satisfies every half-plane (the closest point of a convex set
  makes (p - q) . (c - q) <= 0 for every p on it), and the disc lies
  outside it.
- :func:`plan_route`: both, giving a :class:`Route`: its waypoints and one
  corridor per segment; consecutive corridors share their waypoint, so the
  union of the corridors is a connected, collision-free part of the free
  space along the route. The route keeps ``route_clearance`` more than the
  corridors do, so each shared waypoint has room around it in both.

Drake's GcsTrajectoryOptimization over Iris regions is the reference route
search (:mod:`drake_quad.planning.gcs_route`); this one is exact on discs
and fast enough to re-plan inside the loop.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import scipy.sparse
import scipy.sparse.csgraph

#: [-] sides of the polygon circumscribed around each disc for the route.
POLYGON_SIDES = 8


@dataclasses.dataclass(frozen=True)
class Discs:
    """Keep-out discs in the horizontal plane."""
    centers: np.ndarray              # [m] (n, 2)
    radii: np.ndarray                # [m] (n,)

    def __len__(self) -> int:
        return len(self.radii)

    def clearance(self, p) -> float:
        """[m] Distance from ``p`` (x, y) to the nearest disc's edge
        (negative inside one; inf without discs)."""
        if not len(self):
            return math.inf
        d = np.hypot(self.centers[:, 0] - p[0], self.centers[:, 1] - p[1])
        return float(np.min(d - self.radii))

    def grown(self, extra: float) -> "Discs":
        return Discs(self.centers, self.radii + extra)

    def subset(self, mask) -> "Discs":
        mask = np.asarray(mask, bool)
        return Discs(self.centers[mask], self.radii[mask])


def keep_out_discs(obstacles, inflate: float) -> Discs:
    """The discs of ``obstacles`` (each with ``center`` (x, y) and
    ``radius`` [m]) grown by ``inflate`` [m] (body radius + margin)."""
    if not obstacles:
        return Discs(np.zeros((0, 2)), np.zeros(0))
    c = np.array([o.center for o in obstacles], float).reshape(-1, 2)
    r = np.array([o.radius for o in obstacles], float) + inflate
    return Discs(c, r)


@dataclasses.dataclass(frozen=True)
class Corridor:
    """A convex polygon {p : A p <= b} in the horizontal plane."""
    A: np.ndarray                    # (m, 2), unit rows
    b: np.ndarray                    # (m,)

    def contains(self, p, tol: float = 1e-9) -> bool:
        return bool(np.all(self.A @ np.asarray(p, float)[:2]
                           <= self.b + tol))

    def slack(self, p) -> float:
        """[m] Distance inside the nearest face (negative: outside)."""
        return float(np.min(self.b - self.A @ np.asarray(p, float)[:2]))


@dataclasses.dataclass(frozen=True)
class Route:
    """A polyline route and one corridor per segment."""
    waypoints: np.ndarray            # [m] (m + 1, 2)
    corridors: tuple                 # Corridor per segment (m)
    length: float                    # [m]
    method: str                      # "visibility_graph" | "gcs"

    @property
    def goal(self) -> np.ndarray:
        return self.waypoints[-1]

    def __deepcopy__(self, memo):
        return self                  # frozen; never changed


def _segment_distances(P, Q, C):
    """(len(P), len(C)) distances from each segment P_i Q_i to each point
    C_j."""
    return np.sqrt(_segment_distances2(P, Q, C))


def _segment_distances2(P, Q, C):
    """The squared distances of :func:`_segment_distances`, from
    |w|^2 - 2 t (w . d) + t^2 |d|^2 with w = C_j - P_i, d = Q_i - P_i and t
    the clipped projection (no (s, n, 2) arrays)."""
    dx, dy = (Q[:, 0] - P[:, 0])[:, None], (Q[:, 1] - P[:, 1])[:, None]
    L2 = np.maximum(dx * dx + dy * dy, 1e-18)
    wx = C[None, :, 0] - P[:, 0, None]
    wy = C[None, :, 1] - P[:, 1, None]
    wd = wx * dx + wy * dy
    t = np.clip(wd / L2, 0.0, 1.0)
    return np.maximum(wx * wx + wy * wy - t * (2.0 * wd - t * L2), 0.0)


def _clear(P, Q, discs: Discs, tol: float) -> np.ndarray:
    """(len(P),) True where segment P_i Q_i keeps out of every disc (to a
    relative ``tol`` of its radius)."""
    r2 = (discs.radii * (1.0 - tol)) ** 2
    return np.all(_segment_distances2(P, Q, discs.centers) >= r2[None],
                  axis=1)


def segment_clearance(a, b, discs: Discs) -> float:
    """[m] Smallest distance from the segment a-b to a disc's edge."""
    if not len(discs):
        return math.inf
    d = _segment_distances(np.asarray([a], float)[:, :2],
                           np.asarray([b], float)[:, :2], discs.centers)
    return float(np.min(d[0] - discs.radii))


def shortest_route(start, goal, discs: Discs, *,
                   end_discs: Discs | None = None,
                   sides: int = POLYGON_SIDES):
    """The shortest polyline start -> goal avoiding ``discs`` (visibility
    graph of their circumscribed ``sides``-gons), as an (m + 1, 2) array of
    waypoints, or None when the goal cannot be reached. Edges from the
    start and into the goal need only avoid ``end_discs`` (smaller discs,
    so that a start close to an obstacle still has a way out; default
    ``discs``)."""
    start, goal = np.asarray(start, float)[:2], np.asarray(goal, float)[:2]
    end_discs = discs if end_discs is None else end_discs
    if not len(discs):
        return np.array([start, goal])
    th = (np.arange(sides) + 0.5) * 2.0 * math.pi / sides
    ring = np.column_stack([np.cos(th), np.sin(th)])
    R = discs.radii / math.cos(math.pi / sides)
    verts = (discs.centers[:, None, :] + R[:, None, None] * ring[None]) \
        .reshape(-1, 2)
    # Polygon corners inside another disc are no way around it.
    inside = (np.linalg.norm(verts[:, None, :] - discs.centers[None], axis=2)
              < discs.radii[None] - 1e-9).any(axis=1)
    verts = verts[~inside]
    nodes = np.vstack([start, goal, verts])
    n = len(nodes)
    i, j = np.triu_indices(n, 1)
    keep = np.ones(len(i), bool)
    ends = (i <= 1) | (j <= 1)
    tol = 1e-7
    for chunk in np.array_split(np.arange(len(i)), max(1, len(i) // 8000)):
        if not len(chunk):
            continue
        P, Q = nodes[i[chunk]], nodes[j[chunk]]
        ok = _clear(P, Q, discs, tol)
        e = ends[chunk]
        if e.any():
            ok[e] = _clear(P[e], Q[e], end_discs, tol)
        keep[chunk] = ok
    i, j = i[keep], j[keep]
    w = np.linalg.norm(nodes[i] - nodes[j], axis=1)
    graph = scipy.sparse.coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    dist, pred = scipy.sparse.csgraph.dijkstra(
        graph, directed=False, indices=0, return_predecessors=True)
    if not math.isfinite(dist[1]):
        return None
    path, k = [1], 1
    while k != 0:
        k = pred[k]
        path.append(k)
    return nodes[path[::-1]]


def safe_corridor(a, b, discs: Discs, *, reach: float) -> Corridor:
    """A convex polygon holding the segment a-b and no point of ``discs``:
    the segment's bounding box grown by ``reach`` [m], cut by one tangent
    half-plane per disc that reaches into that box, nearest first (a disc
    already outside one half-plane adds none)."""
    a, b = np.asarray(a, float)[:2], np.asarray(b, float)[:2]
    lo, hi = np.minimum(a, b) - reach, np.maximum(a, b) + reach
    rows = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]]
    rhs = [hi[0], -lo[0], hi[1], -lo[1]]
    if len(discs):
        C, R = discs.centers, discs.radii
        near = np.all((C > lo - R[:, None]) & (C < hi + R[:, None]), axis=1)
        d = _segment_distances(a[None], b[None], C[near])[0] \
            - R[near] if near.any() else np.zeros(0)
        for k in np.flatnonzero(near)[np.argsort(d)]:
            c, r = C[k], R[k]
            A = np.array(rows[4:]) if len(rows) > 4 else np.zeros((0, 2))
            if len(A) and np.any(A @ c - np.array(rhs[4:]) >= r):
                continue                    # already cut off
            ab = b - a
            t = np.clip(np.dot(c - a, ab) / max(np.dot(ab, ab), 1e-18),
                        0.0, 1.0)
            q = a + t * ab
            nvec = c - q
            nrm = np.linalg.norm(nvec)
            if nrm < 1e-12:
                raise ValueError("safe_corridor: the segment passes through"
                                 " a disc's centre")
            nvec = nvec / nrm
            rows.append(list(nvec))
            rhs.append(float(nvec @ c - r))
    return Corridor(np.array(rows, float), np.array(rhs, float))


def admit_start(start, discs: Discs, keep: float = 0.05) -> Discs:
    """``discs`` with each disc that holds ``start`` (or comes within
    ``keep`` [m] of it) shrunk so that ``start`` lies ``keep`` outside: a
    disturbance or a late-known obstacle may have put the vehicle there,
    and the way out must be allowed."""
    if not len(discs):
        return discs
    d = np.hypot(discs.centers[:, 0] - start[0],
                 discs.centers[:, 1] - start[1])
    return Discs(discs.centers, np.minimum(discs.radii,
                                           np.maximum(d - keep, 1e-3)))


def plan_route(start, goal, discs: Discs, *, route_clearance: float,
               reach: float) -> Route | None:
    """The route start -> goal around ``discs`` grown by
    ``route_clearance`` [m] (its first and last segments around ``discs``
    themselves, admitting the start: :func:`admit_start`) and its
    corridors (each keeping ``discs`` out, the first the admitted ones);
    None when no route exists."""
    start = np.asarray(start, float)[:2]
    ends = admit_start(start, discs)
    wp = shortest_route(start, goal, discs.grown(route_clearance),
                        end_discs=ends)
    if wp is None:
        return None
    corridors = tuple(safe_corridor(wp[k], wp[k + 1],
                                    ends if k == 0 else discs, reach=reach)
                      for k in range(len(wp) - 1))
    length = float(np.sum(np.linalg.norm(np.diff(wp, axis=0), axis=1)))
    return Route(waypoints=wp, corridors=corridors, length=length,
                 method="visibility_graph")


__all__ = ["Corridor", "Discs", "POLYGON_SIDES", "Route", "admit_start",
           "keep_out_discs",
           "plan_route", "safe_corridor", "segment_clearance",
           "shortest_route"]
