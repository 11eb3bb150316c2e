"""One resolved configuration: the mission's parameters come from
resolve_mission alone, each physical constant from its owner, and
``--print-config`` round-trips through the SCENARIO it prints."""

import contextlib
import dataclasses as dc
import io

import pytest

from drake_quad.cli import main
from drake_quad.mission.diagram import MakeMissionDiagram
from drake_quad.mission.resolve import (resolve_mission, resolved_as_dict,
                                        resolved_scenario)
from drake_quad.mission.scenario import (MissionScenario, SupervisorSection,
                                         load_mission, short_scenario)
from drake_quad.mission.supervisor.params import SupervisorParams
from drake_quad.plants import ArmParams, PlantConfig, QuadrotorParams


def test_default_resolution_derives_from_the_plant_and_the_scenario():
    r = resolve_mission(MissionScenario())
    q = QuadrotorParams()
    # Touchdown evidence: 70 % of m g / G_max for the vehicle without the
    # capsule (1.6 kg + 0.2 kg arm): 0.7 x 1.8 x 9.81 / 2.
    assert r.supervisor.touchdown_thrust == pytest.approx(
        0.7 * 1.8 * q.gravity / q.ground_effect_max)
    assert r.supervisor.touchdown_thrust == pytest.approx(6.1803)
    # Each constant from its owner.
    assert r.supervisor.skid_height == q.skid_height == 0.15
    assert r.supervisor.reach_radius == ArmParams().reach_radius == 0.12
    assert r.capsule_world.reach_radius == ArmParams().reach_radius
    assert r.vehicle_shape.skid_height == q.skid_height
    # The scenario's speeds and profile; the imu_aided spool-down.
    s = MissionScenario()
    assert r.supervisor.cruise_speed == s.cruise_speed == 3.0
    assert (r.supervisor.flare_altitude, r.supervisor.flare_time,
            r.supervisor.flare_max_speed) == (0.18, 2.0, 0.15)
    assert r.imu is not None and r.imu.period == 1.0 / s.controller_rate
    # The thesis landing ADRC reads no IMU and keeps the flare defaults.
    t = resolve_mission(MissionScenario(landing_controller="thesis"))
    assert t.imu is None
    assert t.supervisor.flare_altitude == SupervisorParams().flare_altitude


def test_a_constant_changed_at_its_owner_reaches_every_user():
    cfg = PlantConfig(model="B", arm=ArmParams(reach_radius=0.2),
                      quad=QuadrotorParams(skid_height=0.2))
    r = resolve_mission(MissionScenario(), plant_config=cfg)
    assert r.supervisor.reach_radius == r.capsule_world.reach_radius == 0.2
    assert r.supervisor.skid_height == r.vehicle_shape.skid_height == 0.2
    d = MakeMissionDiagram(r)
    assert d.GetSubsystemByName("supervisor").params == r.supervisor
    assert d.GetSubsystemByName("plant").config() == cfg


def test_the_scenario_supervisor_section_wins_and_is_checked():
    s = load_mission(overrides="{supervisor: {touchdown_thrust: 8.0, "
                               "max_retries: 3}}")
    r = resolve_mission(s)
    assert r.supervisor.touchdown_thrust == 8.0
    assert r.supervisor.max_retries == 3
    # Unset fields stay resolved.
    assert r.supervisor.skid_height == 0.15
    with pytest.raises(ValueError, match=r"mission\.supervisor\.arm_dwell = "
                       r"-1\.0 is outside"):
        load_mission(overrides="{supervisor: {arm_dwell: -1.0}}")
    with pytest.raises(ValueError, match=r"mission\.supervisor\.max_retries "
                       r"must be an integer"):
        load_mission(overrides="{supervisor: {max_retries: 1.5}}")
    with pytest.raises(ValueError, match=r"mission\.supervisor: .*"
                       r"landing_final_height"):
        resolve_mission(MissionScenario(
            supervisor=SupervisorSection(landing_final_height=0.3)))


def _print_config(*args) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["mission", "--print-config", *args]) == 0
    return buf.getvalue()


@pytest.mark.parametrize("text", [
    None, "{wind: null, noise: null, landing_controller: thesis}",
    "{survey_points: [[3, 4], [5, 1]], supervisor: {arrive_dwell: 0.4}, "
    "noise: {sigma: {x: 0.02}}, faults: {descent_offset: [0.1, 0.0]}}"])
def test_print_config_round_trips_through_scenario(tmp_path, text):
    args = [] if text is None else ["--scenario-text", text]
    printed = _print_config(*args)
    path = tmp_path / "resolved.yaml"
    path.write_text(printed)
    again = resolve_mission(load_mission(path))
    assert again == resolve_mission(load_mission(overrides=text))
    # Printing the loaded file prints the same text.
    assert _print_config(str(path)) == printed


def test_resolved_scenario_is_complete_and_json_ready():
    full = resolved_scenario(short_scenario())
    assert all(getattr(full.supervisor, f.name) is not None
               for f in dc.fields(SupervisorSection))
    d = resolved_as_dict(resolve_mission(short_scenario()))
    assert d["supervisor"]["arrive_dwell"] == 0.5     # short_scenario's
    assert d["plant"]["quad"]["skid_height"] == 0.15
    assert d["run"]["simulator"]["integration_scheme"] == "runge_kutta2"
    import json
    json.dumps(d)
