"""The online planner as a Drake system and in a closed loop (planning.
online_planner, planning.planner_loop), and the obstacle monitor
(planning.obstacle_monitor): the reference passes through while no
transfer is active and follows the plan exactly between ticks while one
is; a failed solve keeps the last plan and is counted and logged; the
clearance of the body sphere against its closed form, and a contact ends
the simulation at the time the geometry gives; flown through a forest with
a trunk not on the map: the trunk is seen within the sensing range, the
route re-planned, no contact, the plan's tilt within its bound at every
knot and the flown one within 3 deg of it."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.control.gains import BacksteppingGains
from drake_quad.control.reference import make_reference
from drake_quad.planning.forest import ForestSection, PopupSection, make_forest
from drake_quad.planning.obstacle_monitor import (COLLISION, ObstacleMonitor,
                                                  clearances,
                                                  obstacle_arrays)
from drake_quad.planning.online_planner import OnlinePlanner
from drake_quad.planning.online_settings import (OnlinePlannerSection,
                                                 attitude_lag)
from drake_quad.planning.planner_loop import PlannerLoop, fly_planner_loop
from drake_quad.planning.transit_settings import Obstacle
from drake_quad.plants import WindParams, hover_state
from drake_quad.plants.turbulence import DrydenParams

BODY = 0.6405


def _settings(**changes):
    lag_x, lag_y = attitude_lag(BacksteppingGains())
    return OnlinePlannerSection(enabled=True, **changes).resolve(
        cruise_speed=3.0, climb_speed=1.5, body_radius=BODY, drag=0.3729,
        lag_x=lag_x, lag_y=lag_y)


def _planner_diagram(settings, *, reference, segment, mode=None,
                     obstacles=(), known=None, active_modes=None):
    b = DiagramBuilder()
    planner = b.AddNamedSystem("online_planner", OnlinePlanner(
        settings=settings, obstacles=obstacles, known=known,
        active_modes=active_modes))
    x = hover_state(reference[9], reference[12], reference[15])
    for name, value in (("state", x), ("reference", reference),
                        ("segment", segment), ("mode", mode)):
        if value is not None:
            src = b.AddSystem(ConstantVectorSource(np.asarray(value, float)))
            b.Connect(src.get_output_port(), planner.GetInputPort(name))
    return b.Build(), planner


def test_the_reference_passes_through_until_a_transfer_is_active():
    ref = make_reference(x=1.0, y=2.0, z=5.0, psi=0.3)
    seg = [1.0, 2.0, 5.0, 9.0, 2.0, 5.0, 0.0, 5.0]
    d, planner = _planner_diagram(_settings(), reference=ref, segment=seg,
                                  mode=[4.0], active_modes=(2, 7, 10))
    sim = Simulator(d)
    sim.AdvanceTo(0.55)
    ctx = planner.GetMyContextFromRoot(sim.get_context())
    np.testing.assert_array_equal(
        planner.GetOutputPort("reference").Eval(ctx), ref)
    assert planner.GetOutputPort("status").Eval(ctx)[0] == 0.0
    assert planner.statistics(ctx)["solves"] == 0


def test_the_reference_follows_the_plan_between_ticks():
    s = _settings()
    ref = make_reference(x=0.0, y=0.0, z=5.0, psi=0.3)
    seg = [0.0, 0.0, 5.0, 8.0, 0.0, 5.0, 0.0, 5.0]
    d, planner = _planner_diagram(s, reference=ref, segment=seg)
    sim = Simulator(d)
    sim.AdvanceTo(0.35)
    ctx = planner.GetMyContextFromRoot(sim.get_context())
    out = planner.GetOutputPort("reference").Eval(ctx)
    plan = ctx.get_discrete_state(0).get_value()
    t_plan = plan[1]
    assert t_plan == pytest.approx(0.3)
    p, v, _, _, u = planner.plan_at(plan, 0.35)
    np.testing.assert_allclose(out[[12, 13, 14]], [p[0], v[0], u[0]])
    np.testing.assert_allclose(out[[9, 10, 11]], [p[2], v[2], u[2]])
    assert out[6] == 0.3                    # the yaw passes through
    assert 0.0 < out[12] < 8.0 and out[13] > 0.0
    # Continuous across a tick: the plan made at 0.4 starts where the one
    # made at 0.3 stood at 0.4.
    before = planner.plan_at(plan, 0.4)
    sim.AdvanceTo(0.45)
    plan2 = ctx.get_discrete_state(0).get_value()
    after = planner.plan_at(plan2, 0.4)
    for a, b in zip(before, after):
        np.testing.assert_allclose(a[:2], b[:2], atol=1e-9)


def test_a_failed_solve_keeps_the_last_plan_and_is_logged():
    # The start lies 4 m below the lowest altitude the plan may take: the
    # climb speed bound makes every horizon infeasible.
    s = _settings(min_altitude=9.0)
    ref = make_reference(x=0.0, y=0.0, z=5.0)
    seg = [0.0, 0.0, 5.0, 6.0, 0.0, 5.0, 0.0, 5.0]
    d, planner = _planner_diagram(s, reference=ref, segment=seg)
    sim = Simulator(d)
    sim.AdvanceTo(0.25)
    ctx = planner.GetMyContextFromRoot(sim.get_context())
    st = planner.statistics(ctx)
    assert st["solves"] == 3 and st["failures"] == 3
    assert st["last_failure_time"] == pytest.approx(0.2)
    failed = [e for e in planner.events(ctx) if e["kind"] == "solve_failed"]
    assert len(failed) == 3
    assert failed[0]["status"] in ("kInfeasibleConstraints",
                                   "kInfeasibleOrUnbounded",
                                   "kSolverSpecificError")
    # The plan held since the first tick (at rest where it started).
    plan = ctx.get_discrete_state(0).get_value()
    assert plan[1] == 0.0
    out = planner.GetOutputPort("reference").Eval(ctx)
    np.testing.assert_allclose(out[[9, 12, 15]], [5.0, 0.0, 0.0])
    np.testing.assert_allclose(out[[10, 13, 16]], 0.0)


def test_clearance_of_the_body_sphere_against_its_closed_form():
    o = (Obstacle(center=(0.0, 0.0), radius=0.5, height=4.0),)
    c, r, h = obstacle_arrays(o)
    # Beside the trunk, below its top: horizontal gap minus the sphere.
    assert clearances((2.0, 0.0, 3.0), c, r, h, 0.6)[0] == pytest.approx(
        2.0 - 0.5 - 0.6)
    # Above the top edge: the distance to the rim.
    assert clearances((1.5, 0.0, 5.0), c, r, h, 0.6)[0] == pytest.approx(
        math.hypot(1.0, 1.0) - 0.6)
    # Straight above the top.
    assert clearances((0.1, 0.0, 6.0), c, r, h, 0.6)[0] == pytest.approx(
        2.0 - 0.6)
    # Inside: minus the depth to the nearest face.
    assert clearances((0.3, 0.0, 3.9), c, r, h, 0.6)[0] == pytest.approx(
        -0.1 - 0.6)


def test_a_contact_ends_the_simulation_when_the_geometry_says():
    o = (Obstacle(center=(5.0, 0.0), radius=0.4, height=6.0),)
    # The body flies along x at 2 m/s, 5 m up: contact when x = 5 - 1.04.
    t = [0.0, 4.0]
    X = np.zeros((12, 2))
    X[6] = 5.0
    X[8], X[9] = [0.0, 8.0], 2.0
    b = DiagramBuilder()
    src = b.AddSystem(TrajectorySource(PiecewisePolynomial.FirstOrderHold(
        t, X)))
    mon = b.AddSystem(ObstacleMonitor(obstacles=o, body_radius=BODY,
                                      period=0.01))
    b.Connect(src.get_output_port(), mon.GetInputPort("state"))
    sim = Simulator(b.Build())
    status = sim.AdvanceTo(4.0)
    assert status.message() == COLLISION
    t_hit = (5.0 - 0.4 - BODY) / 2.0
    res = mon.result(mon.GetMyContextFromRoot(sim.get_context()))
    assert res["collisions"] == 1 and res["collision_obstacle"] == 0
    assert t_hit <= res["collision_time"] <= t_hit + 0.01 + 1e-9
    assert sim.get_context().get_time() == pytest.approx(
        res["collision_time"])
    assert -0.02 <= res["min_clearance"] <= 0.0


@pytest.mark.slow
def test_through_a_forest_with_a_trunk_not_on_the_map():
    s = _settings()
    forest = make_forest(ForestSection(density=2.0,
                                       popups=[PopupSection(along=0.5)]),
                         [(0.0, 0.0), (25.0, 15.0)], seed=3,
                         inflation=s.inflation)
    goal = (25.0, 15.0, 5.0)
    r = fly_planner_loop(PlannerLoop(
        settings=s, obstacles=forest.obstacles, known=forest.known,
        start=(0.0, 0.0, 5.0), goal=goal, duration=16.0,
        wind=WindParams(), dryden=DrydenParams(heading=0.7), seed=1))
    assert not r["crashed"] and r["monitor"]["collisions"] == 0
    assert r["monitor"]["min_clearance"] > 0.1
    kinds = [e["kind"] for e in r["events"]]
    assert kinds[:3] == ["route", "obstacle_seen", "reroute"]
    seen = next(e for e in r["events"] if e["kind"] == "obstacle_seen")
    assert seen["obstacles"] == [len(forest.obstacles) - 1]
    st = r["statistics"]
    assert st["failures"] == 0 and st["solves"] == 160
    t, X = r["logs"]["logger_state"]
    # Arrived (as the mission's guard: within 0.5 m, slower than 0.2 m/s)
    # and held there in the turbulence.
    at = (np.hypot(X[:, 8] - goal[0], X[:, 10] - goal[1]) < 0.5) & \
        (np.hypot(X[:, 9], X[:, 11]) < 0.2)
    assert at.any() and t[np.argmax(at)] < 13.0
    assert math.hypot(X[-1, 8] - goal[0], X[-1, 10] - goal[1]) < 0.3
    # The reference (the plan) within the tilt cone of its commands; the
    # flown tilt within 3 deg of the bound.
    _, R = r["logs"]["logger_reference"]
    u = R[:, [14, 17, 11]]
    planned = np.arctan2(np.hypot(u[:, 0], u[:, 1]), u[:, 2] + 9.81)
    assert planned.max() <= s.horizon.max_tilt + 1e-6
    flown = np.arccos(np.cos(X[:, 0]) * np.cos(X[:, 2]))
    assert flown.max() <= s.horizon.max_tilt + math.radians(3.0)
