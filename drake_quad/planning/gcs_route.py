"""The reference route search: the free space as Drake Iris regions and a
shortest path over them by Drake's GcsTrajectoryOptimization (graphs of
convex sets), as a :class:`~drake_quad.planning.corridors.Route` the
online planner can fly.

- Each keep-out disc becomes the regular octagon circumscribed around it
  (an ``HPolyhedron``: a convex obstacle for ``Iris``).
- Regions: ``Iris`` (iteration_limit 1: the separating planes of the
  closest obstacles, the region grown from its seed) seeded at the start,
  the goal, then at the free points of a grid (``spacing``) that no region
  holds yet, in order of their clearance (roomy places first), until every
  free grid point is held or ``max_regions`` is reached; the domain is the
  box of the start, goal and discs grown by ``reach``.
- Route: GcsTrajectoryOptimization in 2-D over the regions (order-1
  Bezier curves, path-length cost), from a point region at the start to
  one at the goal (convex relaxation, then rounding). Each straight piece
  of the result lies in one region, which becomes its corridor.

Measured against the visibility graph of :mod:`drake_quad.planning.
corridors` (docs/online_planner.md): slower by orders of magnitude and,
where Iris regions only touch, longer; it is the reference, selectable by
``route_method: gcs``.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.geometry.optimization import (GraphOfConvexSetsOptions,
                                           HPolyhedron, Iris, IrisOptions,
                                           Point, VPolytope)
from pydrake.planning import GcsTrajectoryOptimization

from drake_quad.planning.corridors import Corridor, Discs, Route


def _octagon(center, radius) -> HPolyhedron:
    R = radius / math.cos(math.pi / 8)
    th = (np.arange(8) + 0.5) * 2.0 * math.pi / 8
    return HPolyhedron(VPolytope(np.array([center[0] + R * np.cos(th),
                                           center[1] + R * np.sin(th)])))


def iris_regions(start, goal, discs: Discs, *, reach: float,
                 spacing: float = 1.5, max_regions: int = 80) -> list:
    """Iris regions (HPolyhedron) covering the free space around the
    discs (see the module doc)."""
    pts = np.vstack([np.asarray(start, float)[:2],
                     np.asarray(goal, float)[:2]])
    if len(discs):
        pts = np.vstack([pts, discs.centers - discs.radii[:, None],
                         discs.centers + discs.radii[:, None]])
    lo, hi = pts.min(axis=0) - reach, pts.max(axis=0) + reach
    domain = HPolyhedron.MakeBox(lo, hi)
    obstacles = [_octagon(c, r) for c, r in zip(discs.centers, discs.radii)]
    xs = np.arange(lo[0] + 0.5 * spacing, hi[0], spacing)
    ys = np.arange(lo[1] + 0.5 * spacing, hi[1], spacing)
    grid = np.array([[x, y] for x in xs for y in ys])
    if len(discs):
        clr = np.min(np.linalg.norm(grid[:, None, :] - discs.centers[None],
                                    axis=2) - discs.radii[None] * 1.09,
                     axis=1)
        grid, clr = grid[clr > 0.0], clr[clr > 0.0]
        grid = grid[np.argsort(-clr)]
    seeds = [pts[0], pts[1], *grid]
    options = IrisOptions()
    options.iteration_limit = 1
    regions = []
    held = np.zeros(len(grid), bool)
    for seed in seeds:
        if len(regions) >= max_regions:
            break
        if any(r.PointInSet(seed) for r in regions):
            continue
        region = Iris(obstacles, seed, domain, options)
        regions.append(region)
        if len(grid):
            held |= np.all(grid @ region.A().T <= region.b()[None] + 1e-9,
                           axis=1)
            if held.all():
                break
    return regions


def gcs_route(start, goal, discs: Discs, *, reach: float,
              spacing: float = 1.5, max_regions: int = 80) -> Route | None:
    """The GCS route start -> goal over :func:`iris_regions`, or None when
    GCS finds none."""
    start = np.asarray(start, float)[:2]
    goal = np.asarray(goal, float)[:2]
    regions = iris_regions(start, goal, discs, reach=reach, spacing=spacing,
                           max_regions=max_regions)
    gcs = GcsTrajectoryOptimization(2)
    free = gcs.AddRegions(regions, order=1)
    source = gcs.AddRegions([Point(start)], order=0)
    target = gcs.AddRegions([Point(goal)], order=0)
    gcs.AddEdges(source, free)
    gcs.AddEdges(free, target)
    gcs.AddPathLengthCost()
    options = GraphOfConvexSetsOptions()
    options.max_rounded_paths = 5
    traj, result = gcs.SolvePath(source, target, options)
    if not result.is_success():
        return None
    wp = [traj.segment(i).value(traj.segment(i).start_time()).ravel()
          for i in range(traj.get_number_of_segments())]
    wp.append(traj.value(traj.end_time()).ravel())
    path = [wp[0]]
    for p in wp[1:]:
        if np.linalg.norm(p - path[-1]) > 1e-6:
            path.append(p)
    path = np.array(path)
    corridors = []
    for a, b in zip(path[:-1], path[1:]):
        held = [r for r in regions if r.PointInSet(a, 1e-6)
                and r.PointInSet(b, 1e-6)]
        if not held:
            return None
        A, bb = held[0].A(), held[0].b()
        n = np.linalg.norm(A, axis=1)
        corridors.append(Corridor(A / n[:, None], bb / n + 1e-9))
    length = float(np.sum(np.linalg.norm(np.diff(path, axis=0), axis=1)))
    return Route(waypoints=path, corridors=tuple(corridors), length=length,
                 method="gcs")


__all__ = ["gcs_route", "iris_regions"]
