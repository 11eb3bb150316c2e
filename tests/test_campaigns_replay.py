"""Every campaign row is data of a mission scenario: a failed row's YAML
(written into the campaign folder) replays with ``drake-quad mission
--scenario`` to the same outcome and landing error, and a mission sample's
scenario survives the YAML round trip unchanged."""

import csv
import json
import math

import yaml
from pydrake.common.yaml import yaml_dump_typed

from drake_quad.campaigns import montecarlo as mc
from drake_quad.cli import main
from drake_quad.mission.resolve import (
    print_config_yaml, resolve_mission, resolved_as_dict)
from drake_quad.mission.scenario import load_mission


def test_a_failed_fault_row_replays_with_drake_quad_mission(tmp_path):
    # Capsule missing: the supervisor searches, then aborts to base (a safe
    # abort, so not a success: its scenario is written out). The flat field
    # (a campaign option): the search renders every frame of a long climb,
    # twice, and what is tested is the replay, not the scene.
    data = yaml.safe_load(open("diagrams/mc_mission_faults.yaml"))
    data.update(description="one fault", faults=["capsule_absent"])
    data["scenario"]["field"] = {"realistic": False}
    campaign = tmp_path / "mc_one_fault.yaml"
    campaign.write_text(yaml.safe_dump(data))
    out = tmp_path / "mc"
    assert main(["montecarlo", str(campaign), "--out", str(out),
                 "--workers", "0", "--no-progress"]) == 0
    with open(out / "samples.csv") as f:
        (row,) = list(csv.DictReader(f))
    assert row["outcome"] == "safe_abort" and row["final_mode"] == "ABORTED"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["failed_scenarios"] == [row["scenario_yaml"]]
    scenario_yaml = out / row["scenario_yaml"]
    assert scenario_yaml.is_file()

    replay = tmp_path / "replay"
    assert main(["mission", "--scenario", str(scenario_yaml), "--out",
                 str(replay), "--no-meshcat", "--no-progress"]) == 0
    report = json.loads((replay / "mission.json").read_text())
    assert report["final_mode"] == row["final_mode"]
    assert report["reason"] == row["mission_reason"]
    assert report["mission_time"] == float(row["sim_time"])
    # The capsule-absent search rendered frames, the same count on replay.
    assert int(row["camera_frames"]) == report["camera_frames_rendered"] > 0
    err = report["capsules"][0].get("landing_error")
    assert (err is None and not math.isfinite(float(row["landing_error"]))
            ) or err == float(row["landing_error"])


def test_a_mission_sample_scenario_round_trips_through_yaml(tmp_path):
    config = mc.load_montecarlo("diagrams/mc_mission_dryden_light_imu_aided.yaml")
    sample = mc.draw_sample(config, mc.sample_seed(config.seed, 3))
    scenario = mc.mission_scenario_for(config, sample)
    # Every draw is in the scenario as data.
    f = scenario.faults
    assert f.mass_factor == sample["mass_factor"]
    assert f.rotor_limit_factors == [sample["rotor_limit_factor"]] * 4
    assert f.turbulence.heading == sample["dryden_heading"]
    assert f.turbulence.state_seed == sample["dryden_state_seed"]
    assert scenario.seed == sample["drake_seed"]
    assert scenario.position_error == [sample["eps_x"], sample["eps_y"]]
    # The row's YAML (the resolved scenario) loads back to the same mission.
    path = tmp_path / "row.yaml"
    path.write_text(print_config_yaml(scenario))
    again = load_mission(path)
    assert resolved_as_dict(resolve_mission(again)) == \
        resolved_as_dict(resolve_mission(scenario))
    assert yaml_dump_typed(again.faults) == yaml_dump_typed(scenario.faults)
