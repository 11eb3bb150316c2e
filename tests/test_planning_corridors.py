"""Routes through vertical obstacles (planning.corridors, planning.
gcs_route) and the forest they fly through (planning.forest): the route
around one disc against the closed-form shortest path, corridors that hold
their segment and no point of any disc, consecutive corridors sharing a
waypoint, a start pushed into a keep-out still getting out, Drake's GCS
over Iris regions as the reference, and the seeded forest's rules."""

import math

import numpy as np
import pytest

from drake_quad.planning.corridors import (Discs, POLYGON_SIDES,
                                           keep_out_discs, plan_route,
                                           safe_corridor, segment_clearance,
                                           shortest_route)
from drake_quad.planning.forest import (ForestSection, PopupSection,
                                        make_forest)
from drake_quad.planning.route_following import (assign_corridors,
                                                 knot_targets,
                                                 start_corridor)


def _around_one_disc(d, R):
    """Shortest path between two points d from a disc's centre on opposite
    sides (on a line through it): two tangents and the arc between."""
    tangent = math.sqrt(d * d - R * R)
    arc = R * (math.pi - 2.0 * math.acos(R / d))
    return 2.0 * tangent + arc


def test_the_route_around_one_disc_against_the_closed_form():
    R, d = 1.5, 6.0
    discs = Discs(np.array([[d, 0.0]]), np.array([R]))
    wp = shortest_route([0.0, 0.0], [2 * d, 0.0], discs)
    length = float(np.sum(np.linalg.norm(np.diff(wp, axis=0), axis=1)))
    best = _around_one_disc(d, R)
    # The circumscribed polygon's path: no shorter, and within its bound.
    assert best - 1e-9 <= length <= best / math.cos(math.pi / POLYGON_SIDES)
    assert length == pytest.approx(best, rel=0.02)
    for a, b in zip(wp[:-1], wp[1:]):
        assert segment_clearance(a, b, discs) >= -1e-6
    # With no obstacle: the straight line.
    wp = shortest_route([0.0, 0.0], [3.0, 4.0], Discs(np.zeros((0, 2)),
                                                       np.zeros(0)))
    np.testing.assert_allclose(wp, [[0, 0], [3, 4]])


def test_a_corridor_holds_its_segment_and_no_point_of_a_disc():
    rng = np.random.default_rng(4)
    discs = Discs(rng.uniform(-5, 15, (25, 2)), rng.uniform(0.3, 1.2, 25))
    a, b = np.array([-8.0, -8.0]), np.array([20.0, -7.0])
    assert segment_clearance(a, b, discs) > 0
    c = safe_corridor(a, b, discs, reach=6.0)
    for s in np.linspace(0.0, 1.0, 50):
        assert c.contains(a + s * (b - a))
    pts = rng.uniform(-20, 30, (40000, 2))
    inside = pts[np.all(pts @ c.A.T <= c.b, axis=1)]
    assert len(inside) > 1000
    d = np.linalg.norm(inside[:, None, :] - discs.centers[None], axis=2)
    assert np.all(d >= discs.radii[None] - 1e-9)


def test_route_corridors_chain_through_shared_waypoints():
    forest = make_forest(ForestSection(density=3.0), [(0, 0), (25, 15)],
                         seed=11, inflation=0.94)
    discs = keep_out_discs(forest.obstacles, 0.94)
    route = plan_route([0, 0], [25, 15], discs, route_clearance=0.3,
                       reach=5.0)
    assert len(discs) > 15 and route is not None
    wp = route.waypoints
    for k, c in enumerate(route.corridors):
        assert c.contains(wp[k]) and c.contains(wp[k + 1])
        # The route keeps route_clearance more than the corridors need.
        if 0 < k < len(route.corridors) - 1:
            assert segment_clearance(wp[k], wp[k + 1], discs) >= 0.3 - 1e-6
    assert route.length >= math.hypot(25, 15)
    # Following it: a knot in corridor j is pulled to waypoint j + 1.
    q = np.linspace(wp[0], wp[1], 11)
    asg = assign_corridors(route, q, start_corridor(route, wp[0]))
    assert asg == sorted(asg)
    tg = knot_targets(route, asg, 5.0)
    np.testing.assert_allclose(tg[0], [*wp[asg[0] + 1], 5.0])


def test_a_start_inside_a_keep_out_still_gets_out():
    discs = Discs(np.array([[0.0, 0.0]]), np.array([2.0]))
    start = np.array([1.0, 0.2])              # 1.02 m from the axis
    route = plan_route(start, [8.0, 0.0], discs, route_clearance=0.3,
                       reach=4.0)
    assert route is not None
    assert route.corridors[0].contains(start)
    assert np.linalg.norm(route.waypoints[-1] - [8.0, 0.0]) < 1e-12


@pytest.mark.slow
def test_gcs_over_iris_regions_finds_a_valid_route_no_shorter():
    from drake_quad.planning.gcs_route import gcs_route
    forest = make_forest(ForestSection(density=1.5), [(0, 0), (20, 10)],
                         seed=3, inflation=0.94)
    discs = keep_out_discs(forest.obstacles, 0.94)
    vis = plan_route([0, 0], [20, 10], discs, route_clearance=0.0,
                     reach=5.0)
    gcs = gcs_route([0, 0], [20, 10], discs, reach=5.0)
    assert gcs is not None and gcs.method == "gcs"
    for k, c in enumerate(gcs.corridors):
        assert c.contains(gcs.waypoints[k], 1e-6)
        assert c.contains(gcs.waypoints[k + 1], 1e-6)
        assert segment_clearance(gcs.waypoints[k], gcs.waypoints[k + 1],
                                 discs) >= -1e-6
    # Around the same discs: the visibility graph's path is within its
    # polygons' bound of the shortest, so GCS's (over octagon-bounded Iris
    # regions, which only overlap where the seeds made them) is no shorter
    # than that bound allows. How much longer it is: docs/online_planner.md.
    assert gcs.length >= vis.length * math.cos(math.pi / POLYGON_SIDES)


def test_the_forest_keeps_its_rules_and_puts_the_popup_on_the_route():
    spec = ForestSection(density=3.0, radius=[0.1, 0.5], height=[6, 12],
                         clear_radius=4.0, min_gap=0.5,
                         popups=[PopupSection(along=0.5)])
    sites = [(0.0, 0.0), (25.0, 15.0), (24.4, 15.4)]
    a = make_forest(spec, sites, seed=5, inflation=0.94)
    b = make_forest(spec, sites, seed=5, inflation=0.94)
    assert a == b                                   # seeded
    assert a != make_forest(spec, sites, seed=6, inflation=0.94)
    trees = [o for o, k in zip(a.obstacles, a.known) if k]
    popup = [o for o, k in zip(a.obstacles, a.known) if not k]
    assert len(popup) == 1 and a.known[-1] is False
    for o in a.obstacles:
        assert 0.1 <= o.radius <= 0.5 or o in popup
        for s in sites:
            if o not in popup:
                assert math.dist(o.center, s) >= 4.0 + o.radius
    for i, o in enumerate(a.obstacles):
        for p in a.obstacles[i + 1:]:
            assert math.dist(o.center, p.center) >= o.radius + p.radius + 0.5
    # On the route over the trees, half way along it.
    route = plan_route(sites[0], sites[1], keep_out_discs(trees, 0.94),
                       route_clearance=0.0, reach=1.0)
    wp = route.waypoints
    d = min(segment_clearance(p, q, Discs(np.array([popup[0].center]),
                                          np.array([0.0])))
            for p, q in zip(wp[:-1], wp[1:]))
    assert d < 1e-6


def test_the_forest_density_is_the_poisson_mean():
    spec = ForestSection(density=2.0, clear_radius=0.0, min_gap=0.0,
                         extent=0.0)
    counts = [len(make_forest(spec, [(0, 0), (50, 40)], seed=s,
                              inflation=0.0).obstacles) for s in range(40)]
    mean = 2.0 * 50 * 40 / 100.0                     # 40 trunks
    # Poisson: the mean of 40 draws has a standard deviation of 1.
    assert abs(np.mean(counts) - mean) < 4.0


@pytest.mark.parametrize("changes, match", [
    (dict(density=-1.0), r"forest\.density = -1\.0 is outside"),
    (dict(radius=[0.5, 0.1]), r"forest\.radius"),
    (dict(popups=[PopupSection(along=0.9)]),
     r"forest\.popups\[0\]\.along = 0\.9 is outside"),
])
def test_bad_forest_sections_name_the_field(changes, match):
    with pytest.raises(ValueError, match=match):
        ForestSection(**changes).check("forest")
