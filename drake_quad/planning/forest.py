"""A seeded random field of poles and trees between the base and the
survey points, with obstacles that pop up (thesis Section 7.3's "presence
of obstacles").

:class:`ForestSection` is the YAML form (the mission's
``transit.forest``); :func:`make_forest` draws the field from a seed:

- the trunks stand in the box spanned by the sites (base, survey and
  stored points) grown by ``extent`` [m]; their number is Poisson with
  mean ``density`` per 100 m^2 of that box, their positions uniform,
  radius and height uniform in their ranges;
- no trunk comes within ``clear_radius`` of a site (take-off, release,
  camera search and landing stay clear) or within ``min_gap`` of another
  trunk (surface to surface);
- each pop-up obstacle stands on the route the planner would fly over the
  trees (base -> the first survey point, :func:`~drake_quad.planning.
  corridors.plan_route`) at the fraction ``along`` of its length, so the
  planner must go around it when it sees it; trees too close to it are
  removed. It is not on the map (``known`` false).

(No ``from __future__ import annotations``: yaml_load_typed reads the
hints.)
"""

import dataclasses as dc
import math
import typing

import numpy as np

from drake_quad.planning.corridors import keep_out_discs, plan_route
from drake_quad.planning.transit_settings import Obstacle
from drake_quad.checks.ranges import check_int, check_interval, check_range


@dc.dataclass(kw_only=True)
class PopupSection:
    """An obstacle the map does not show."""
    # [m] trunk radius and height.
    radius: float = 0.4
    height: float = 10.0
    # [-] where on the first leg's route (fraction of its length).
    along: float = 0.5

    def check(self, path: str) -> None:
        check_range(f"{path}.radius", self.radius, 0.0, 5.0, lo_open=True,
                    unit="m")
        check_range(f"{path}.height", self.height, 0.0, 100.0,
                    lo_open=True, unit="m")
        check_range(f"{path}.along", self.along, 0.2, 0.8)


@dc.dataclass(kw_only=True)
class ForestSection:
    """A random field of vertical trunks (poles and trees)."""
    # Seed of the draw; null: the mission's seed (every campaign sample
    # its own forest).
    seed: typing.Optional[int] = None
    # [1/(100 m^2)] mean trunks per 100 m^2.
    density: float = 1.5
    # [m] range of the trunk radius (poles 0.1 m .. trees 0.5 m).
    radius: list[float] = dc.field(default_factory=lambda: [0.1, 0.5])
    # [m] range of the trunk height (all above the 5 m cruise altitude).
    height: list[float] = dc.field(default_factory=lambda: [6.0, 12.0])
    # [m] the field's box is the sites' box grown by this.
    extent: float = 4.0
    # [m] no trunk within this of a site (base, survey, stored point).
    clear_radius: float = 4.0
    # [m] least surface-to-surface gap between two trunks.
    min_gap: float = 0.5
    # Obstacles not on the map (each found within the planner's sensing
    # range).
    popups: list[PopupSection] = dc.field(default_factory=list)

    def check(self, path: str) -> None:
        """Raises ValueError naming the first bad field under ``path``."""
        if self.seed is not None:
            check_int(f"{path}.seed", self.seed, 0, 2**31 - 1)
        check_range(f"{path}.density", self.density, 0.0, 20.0, unit="1/(100 m^2)")
        check_interval(f"{path}.radius", self.radius, 0.01, 5.0)
        check_interval(f"{path}.height", self.height, 0.1, 100.0)
        check_range(f"{path}.extent", self.extent, 0.0, 50.0, unit="m")
        check_range(f"{path}.clear_radius", self.clear_radius, 0.0, 50.0,
                    unit="m")
        check_range(f"{path}.min_gap", self.min_gap, 0.0, 20.0, unit="m")
        if len(self.popups) > 4:
            raise ValueError(f"{path}.popups has {len(self.popups)} entries;"
                             " allowed: at most 4")
        for i, p in enumerate(self.popups):
            p.check(f"{path}.popups[{i}]")


@dc.dataclass(frozen=True)
class Forest:
    """A drawn field: its obstacles and which are on the map."""
    obstacles: tuple                 # Obstacle
    known: tuple                     # bool per obstacle


def _clear_of(c, r, centers, radii, gap) -> bool:
    if not len(radii):
        return True
    d = np.hypot(centers[:, 0] - c[0], centers[:, 1] - c[1])
    return bool(np.all(d >= radii + r + gap))


def make_forest(spec: ForestSection, sites, *, seed: int,
                inflation: float, max_trunks: int = 400) -> Forest:
    """The field of ``spec`` around ``sites`` ((x, y), the base first,
    then the survey point the pop-ups lie towards), drawn from ``seed``
    (``spec.seed`` wins when set); ``inflation`` [m] is what the planner
    adds to each radius (the pop-up's route is planned with it)."""
    rng = np.random.default_rng(spec.seed if spec.seed is not None
                                else seed)
    pts = np.asarray(sites, float).reshape(-1, 2)
    lo, hi = pts.min(axis=0) - spec.extent, pts.max(axis=0) + spec.extent
    area = float(np.prod(hi - lo))
    count = min(int(rng.poisson(spec.density * area / 100.0)), max_trunks)
    centers, radii, heights = [], [], []
    attempts = 0
    while len(radii) < count and attempts < 50 * max(count, 1):
        attempts += 1
        c = rng.uniform(lo, hi)
        r = rng.uniform(*spec.radius)
        h = rng.uniform(*spec.height)
        if np.min(np.hypot(pts[:, 0] - c[0], pts[:, 1] - c[1])) \
                < spec.clear_radius + r:
            continue
        if not _clear_of(c, r, np.array(centers).reshape(-1, 2),
                         np.array(radii), spec.min_gap):
            continue
        centers.append(c)
        radii.append(r)
        heights.append(h)
    obstacles = [Obstacle(center=(float(c[0]), float(c[1])), radius=float(r),
                          height=float(h))
                 for c, r, h in zip(centers, radii, heights)]
    known = [True] * len(obstacles)
    if spec.popups and len(pts) >= 2:
        route = plan_route(pts[0], pts[1], keep_out_discs(obstacles,
                                                          inflation),
                           route_clearance=0.0, reach=1.0)
        wp = route.waypoints if route is not None else pts[:2]
        seg = np.linalg.norm(np.diff(wp, axis=0), axis=1)
        cum = np.concatenate([[0.0], np.cumsum(seg)])
        for p in spec.popups:
            s = p.along * cum[-1]
            k = int(min(np.searchsorted(cum, s, side="right") - 1,
                        len(seg) - 1))
            f = (s - cum[k]) / max(seg[k], 1e-9)
            c = wp[k] + f * (wp[k + 1] - wp[k])
            keep = [_clear_of(c, p.radius, np.array([o.center]),
                              np.array([o.radius]), spec.min_gap)
                    for o in obstacles]
            obstacles = [o for o, ok in zip(obstacles, keep) if ok]
            known = [k_ for k_, ok in zip(known, keep) if ok]
            obstacles.append(Obstacle(center=(float(c[0]), float(c[1])),
                                      radius=float(p.radius),
                                      height=float(p.height)))
            known.append(False)
    return Forest(obstacles=tuple(obstacles), known=tuple(known))


def forest_density(forest: Forest, sites, extent: float) -> float:
    """[1/(100 m^2)] Trunks per 100 m^2 of the sites' box grown by
    ``extent`` (the drawn density)."""
    pts = np.asarray(sites, float).reshape(-1, 2)
    area = float(np.prod(pts.max(axis=0) - pts.min(axis=0) + 2 * extent))
    return 100.0 * len(forest.obstacles) / area if area > 0 else math.nan


__all__ = ["Forest", "ForestSection", "PopupSection", "forest_density",
           "make_forest"]
