"""Transit legs around obstacles (thesis Section 7.3): planned by
collocation with keep-out cylinders, flown by TV-LQR on Plant B under wind
and noise, re-planned when the tracking error exceeds its bound, and
compared with the mission's set-point (quintic) legs; the obstacles are
SceneGraph geometry rendered by RenderEngineVtk."""

import dataclasses
import math
import pathlib

import numpy as np
import pytest

from drake_quad.planning.obstacle_scene import RenderObstacleView
from drake_quad.planning.transit import (fly_leg, leg_metrics,
                                         planning_config, setpoint_duration,
                                         track)
from drake_quad.planning.transit_scenario import load_transit, to_settings
from drake_quad.planning.transit_settings import Obstacle

ROOT = pathlib.Path(__file__).resolve().parents[1]
FILE = ROOT / "diagrams/trajopt_transit.yaml"
# A short hop with one obstacle on the straight line.
SHORT = ("{base: [0.0, 0.0], survey_point: [6.0, 0.0], cruise_altitude: 3.0,"
         " obstacles: [{center: [3.0, 0.1], radius: 0.4, height: 4.0}],"
         " keep_out_margin: 0.8, num_segments: 20}")


@pytest.fixture(scope="module")
def leg():
    s = to_settings(load_transit(FILE, SHORT))
    return (s, *fly_leg(s, s.base, s.survey_point, with_capsule=True))


def test_optimised_leg_goes_round_the_obstacle_and_the_set_point_leg_does_not(
        leg):
    s, plan, opt, sp = leg
    (o,) = s.obstacles
    assert plan.accuracy.met and plan.solver == "casadi_ipopt"
    # Every plan knot is outside the keep-out circle (radius + margin).
    d = np.hypot(plan.knot_states[8] - o.center[0],
                 plan.knot_states[10] - o.center[1])
    assert d.min() >= o.radius + s.keep_out_margin - 1e-6
    m_opt, m_sp = leg_metrics(opt, s.obstacles), leg_metrics(sp, s.obstacles)
    # Flown under wind and noise, the vehicle's centre stays clear of the
    # obstacle on the optimised leg; the straight set-point leg hits it.
    assert m_opt["min_clearance_m"] > 0.0
    assert m_sp["min_clearance_m"] < 0.0
    # Both arrive: the last logged position is near the survey point.
    for run in (opt, sp):
        p_end = run["states"][[8, 10, 6], -1]
        assert np.linalg.norm(p_end - (6.0, 0.0, 3.0)) < 0.3


def test_leg_metrics_against_closed_forms(leg):
    s, plan, opt, sp = leg
    m_sp = leg_metrics(sp, s.obstacles)
    T = setpoint_duration(s, s.base, s.survey_point)
    # d = 6 m: max(2, 1.875 d / 3, sqrt(5.77 d / 1)) = sqrt(34.62) s.
    assert T == pytest.approx(math.sqrt(5.77 * 6.0), rel=1e-12)
    assert m_sp["flight_time_s"] == pytest.approx(T, abs=0.011)
    # A slow level transfer is hover-dominated: thrust integral ~ m g T
    # with the vehicle's mass with the capsule.
    m = planning_config(True).quad.mass
    assert m == pytest.approx(2.0, abs=0.05)
    assert m_sp["thrust_integral_Ns"] == pytest.approx(
        m * 9.81 * T, rel=0.03)
    # Quintic peak acceleration 5.77 d / T^2 = 1 m/s^2 -> tilt ~ 5.8 deg.
    assert m_sp["peak_tilt_deg"] == pytest.approx(math.degrees(
        math.atan(1.0 / 9.81)), abs=3.0)
    m_opt = leg_metrics(opt, s.obstacles)
    assert m_opt["flight_time_s"] < m_sp["flight_time_s"]
    assert m_opt["thrust_integral_Ns"] < m_sp["thrust_integral_Ns"]


def test_replanning_when_the_tracking_error_exceeds_the_bound(leg):
    s, plan, first, _ = leg
    assert first["replans"] == 0
    assert leg_metrics(first, s.obstacles)["max_tracking_error_m"] > 0.02
    s = dataclasses.replace(s, replan_error=0.02, max_replans=1)
    opt = track(plan.state_trajectory, plan.input_trajectory, s,
                with_capsule=True, model_config=planning_config(True),
                t_start=0.0, x0=plan.knot_states[:, 0], result=plan,
                seed=s.seed)
    assert opt["replans"] == 1
    p_end = opt["states"][[8, 10, 6], -1]
    assert np.linalg.norm(p_end - (6.0, 0.0, 3.0)) < 0.3
    assert leg_metrics(opt, s.obstacles)["min_clearance_m"] > 0.0


def test_obstacles_are_rendered_at_their_projected_size(tmp_path):
    # One obstacle under the camera (which looks straight down from 60 m
    # above the centre of the points): only its top disc is visible, of
    # radius f r / (60 - h) pixels.
    o = Obstacle(center=(7.5, 10.0), radius=1.5, height=8.0)
    path = tmp_path / "obstacles.png"
    rgb, labels = RenderObstacleView([o], [(0.0, 0.0), (15.0, 20.0)],
                                     path, altitude=60.0)
    assert path.stat().st_size > 1000
    f = 240.0 / math.tan(math.radians(20.0))     # 480 px, 40 deg fov
    r_px = f * o.radius / (60.0 - o.height)
    area = np.count_nonzero(labels == 200)
    assert area == pytest.approx(math.pi * r_px ** 2, rel=0.05)
    # The disc is magenta in the colour image, centred in it.
    rows, cols = np.nonzero(labels == 200)
    assert abs(rows.mean() - 239.5) < 1 and abs(cols.mean() - 239.5) < 1
    assert [int(v) for v in rgb[240, 240]] == pytest.approx([204, 25, 153],
                                                         abs=40)


def test_bad_transit_scenarios_are_named():
    with pytest.raises(ValueError, match="transit.replan_eror"):
        load_transit(FILE, "{replan_eror: 1.0}")
    with pytest.raises(ValueError, match=r"transit.obstacles\[0\].radius"):
        load_transit(FILE, "{obstacles: [{center: [5, 5], radius: -1}]}")
    with pytest.raises(ValueError, match=r"covers transit\.base"):
        load_transit(FILE, "{obstacles: [{center: [0.5, 0], radius: 0.5}]}")
    with pytest.raises(ValueError, match=r"transit\.max_tilt = 2\.0 is outside "
                       r"\(0\.0, 1\.5707963267948966\) rad"):
        load_transit(FILE, "{max_tilt: 2.0}")
