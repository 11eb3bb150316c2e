"""The online planner in the mission (thesis Section 7.3): the transit
section's ``online_planner`` and ``forest`` are checked naming the field
and resolved (forest drawn from the mission's seed, the planner's model
from the plant and the flight gains); the planner sits between the
supervisor and the flight controller (MISSION_WIRES) and the obstacle
monitor reads the true state; a short mission flies its transit leg
through a forest with the planner and arrives without a contact."""

import dataclasses
import math

import numpy as np
import pytest

from drake_quad.scenario.catalog import scenario_file
from drake_quad.control.gains import BacksteppingGains
from drake_quad.mission.diagram import MakeMissionDiagram
from drake_quad.mission.supervisor.mode_spec import TRANSIT_MODES
from drake_quad.mission.supervisor.modes import ControllerMode, Mode
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.run import mission_report, simulate_mission
from drake_quad.mission.scenario import load_mission, short_scenario
from drake_quad.mission.transit.section import TransitSection
from drake_quad.planning.forest import ForestSection, PopupSection
from drake_quad.planning.online_settings import OnlinePlannerSection

FOREST = scenario_file("mission_forest.yaml")


def test_the_forest_scenario_resolves_its_planner_and_forest():
    r = resolve_mission(load_mission(FOREST))
    t = r.transit
    q = r.plant.quad
    assert t.online is not None and not t.enabled and not t.legs
    assert t.body_radius == pytest.approx(q.arm_length + q.rotor_radius)
    h = t.online.horizon
    assert h.drag == q.drag_translation
    g = BacksteppingGains()
    assert h.lag_x == (g.p3 + g.p4, 1 + g.p3 * g.p4)
    assert h.lag_y == (g.p1 + g.p2, 1 + g.p1 * g.p2)
    assert h.max_speed == r.supervisor.cruise_speed
    assert len(t.obstacles) == len(t.known) > 5
    assert t.known.count(False) == 1 and t.end_on_collision
    # Drawn from the mission's seed: another seed, another forest.
    other = resolve_mission(load_mission(FOREST, seed=8)).transit
    assert other.obstacles != t.obstacles


def test_the_planner_feeds_the_flight_controller():
    d = MakeMissionDiagram(load_mission(FOREST))
    planner = d.GetSubsystemByName("online_planner")
    monitor = d.GetSubsystemByName("obstacle_monitor")
    wires = {(dst.get_name(), dst.get_input_port(i).get_name()):
             (src.get_name(), src.get_output_port(o).get_name())
             for (dst, i), (src, o) in d.connection_map().items()}
    assert wires[("flight_controller", "reference")] == \
        ("online_planner", "reference")
    assert wires[("online_planner", "reference")] == \
        ("supervisor", "reference")
    assert wires[("online_planner", "segment")] == ("supervisor", "segment")
    assert wires[("online_planner", "mode")] == ("supervisor", "mode")
    assert wires[("obstacle_monitor", "state")] == ("plant", "state")
    assert planner.active_modes == frozenset(int(m) for m in TRANSIT_MODES)
    assert monitor.obstacles == planner.obstacles
    # Every trunk, the unmapped one too, is in the scene the camera and
    # Meshcat see.
    sg = d.GetSubsystemByName("scene_graph")
    inspector = sg.model_inspector()
    trunks = [g for g in inspector.GetAllGeometryIds()
              if inspector.GetName(g).startswith("transit_obstacles")]
    assert len(trunks) == len(planner.obstacles)
    for g in trunks:
        assert inspector.GetPerceptionProperties(g) is not None
        assert inspector.GetIllustrationProperties(g) is not None


@pytest.mark.parametrize("text, match", [
    ("{transit: {enabled: true, online_planner: {enabled: true}}}",
     r"mission\.transit\.enabled and mission\.transit\.online_planner\."
     r"enabled are both true"),
    ("{transit: {online_planner: {period: 0.5}}}",
     r"mission\.transit\.online_planner\.period = 0\.5 is outside "
     r"\[0\.01, 0\.1\] s"),
    ("{transit: {online_planner: {route_method: astar}}}",
     r"mission\.transit\.online_planner\.route_method = 'astar'"),
    ("{transit: {forest: {density: 50}}}",
     r"mission\.transit\.forest\.density = 50\.0 is outside"),
    ("{transit: {body_radius: 0}}",
     r"mission\.transit\.body_radius = 0\.0 is outside"),
    ("{transit: {tilt_bound: diagonal}}",
     r"mission\.transit\.tilt_bound = 'diagonal'"),
])
def test_bad_planner_and_forest_sections_name_the_field(text, match):
    with pytest.raises(ValueError, match=match):
        load_mission(overrides=text)


@pytest.mark.slow
def test_a_transit_leg_through_a_forest_with_the_online_planner():
    s = short_scenario(
        duration=40.0, deploy=True, retrieve=False,
        survey_points=[[14.0, 6.0]], cruise_altitude=4.0,
        field=dataclasses.replace(short_scenario().field, realistic=False),
        transit=TransitSection(
            end_on_collision=True,
            forest=ForestSection(density=3.0, height=[6.0, 9.0],
                                 popups=[PopupSection(along=0.5)]),
            online_planner=OnlinePlannerSection(enabled=True)))
    run = simulate_mission(s)
    rep = mission_report(run)
    assert run.fault is None
    assert rep["obstacles"]["collisions"] == 0
    assert rep["obstacles"]["min_clearance"] > 0.0
    ts, mode = run.logs["logger_mode"]
    _, cm = run.logs["logger_controller_mode"]
    tp, status = run.logs["logger_planner_status"]
    leg = mode[:, 0] == Mode.FLY_TO_SURVEY
    assert leg.any()
    # The flight controller flies the leg, on the planner's reference.
    assert np.all(cm[leg, 0] == ControllerMode.FLIGHT)
    active = np.interp(ts[leg], tp, status[:, 0])
    assert active[5:-5].min() == 1.0
    kinds = [e["kind"] for e in rep["online_planner"]["events"]]
    assert "obstacle_seen" in kinds and "reroute" in kinds
    assert rep["online_planner"]["statistics"]["failures"] == 0
    assert any(e["from"] == "FLY_TO_SURVEY" and e["to"] == "ALTITUDE_ADJUST"
               for e in rep["transitions"])
    # At the survey point when the leg ends.
    end = ts[leg][-1]
    _, X = run.logs["logger_state"]
    k = int(np.searchsorted(run.logs["logger_state"][0], end))
    assert math.hypot(X[k, 8] - 14.0, X[k, 10] - 6.0) < 0.5
