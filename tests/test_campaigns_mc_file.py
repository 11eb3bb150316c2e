"""The Monte Carlo file: a base scenario in the sections ``drake-quad
mission`` reads plus the ranges each sample draws. The base is exactly what
``drake-quad mission --print-config`` resolves for the same sections, a
sample changes only the drawn fields, bad keys and ranges name their full
path, and the flat keys of earlier releases map to the new ones with a
warning naming them (an old file flies what the new one flies)."""

import contextlib
import dataclasses
import io
import re
import json
import pathlib
import warnings

import pytest
import yaml

from drake_quad.scenario.catalog import scenario_file

from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.mc_legacy import CAMPAIGN_RUN
from drake_quad.campaigns.mc_schema import DRAWN_FIELDS, with_scenario
from drake_quad.cli import main
from drake_quad.mission.resolve import print_config_yaml, resolve_mission
from drake_quad.mission.scenario import MissionScenario, load_mission
from drake_quad.scenario.deprecated import DeprecatedKeyWarning
from drake_quad.scenario.loading import dump_data

ROOT = pathlib.Path(__file__).resolve().parents[1]
SHIPPED = sorted(ROOT.glob("drake_quad/scenarios/mc_*.yaml"))

# The short mission written out as a user writes it (survey point near
# (2, 1.5), 3 m cruise, short dwells), with a campaign's run settings.
SHORT = {"description": "shortened deploy-and-retrieve mission",
         "duration": 150.0, "survey_points": [[2.0, 1.5]],
         "cruise_altitude": 3.0, "release_height": 2.0,
         "required_impact_energy": 2.0, "position_error": [0.4, -0.3],
         "landing_beta": 1.5,
         "supervisor": {"arrive_dwell": 0.5, "hover_dwell": 1.0,
                        "ground_dwell": 0.5, "release_dwell": 0.5,
                        "camera_timeout": 1.5, "search_look_dwell": 0.5},
         **CAMPAIGN_RUN}
# The mission kind's short base: its survey point and stored-position error
# are drawn.
SHORT_DRAWN = {k: v for k, v in SHORT.items()
               if k not in ("survey_points", "position_error")}
RK3_EC = {"integration_scheme": "runge_kutta3", "max_step_size": 0.01,
          "use_error_control": True, "accuracy": 1e-3}


def _flat(data):
    """(campaign, deprecation messages) of a file with flat keys."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        config = mc.montecarlo_from_dict(data)
    return config, [str(w.message) for w in caught
                    if issubclass(w.category, DeprecatedKeyWarning)]


def _quiet(data):
    """A campaign from ``data`` that must load without a deprecation."""
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecatedKeyWarning)
        return mc.montecarlo_from_dict(data)


def test_every_kind_has_a_shipped_file_named_for_what_it_flies():
    configs = {p.stem: mc.load_montecarlo(p) for p in SHIPPED}
    assert {c.kind for c in configs.values()} == {"landing", "mission",
                                                   "faults"}
    for stem, c in configs.items():
        # mc_<kind>_..._<landing controller> (the faults file: its kind).
        kind = "mission" if c.kind == "faults" else c.kind
        assert stem.startswith(f"mc_{kind}_"), stem
        controller = c.scenario.landing_controller
        name = {"thesis": "thesis_controller"}.get(controller, controller)
        assert stem.endswith(name) or c.kind == "faults", stem
        assert controller.replace("_", " ").split()[0] in c.description


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_files_load_without_deprecated_keys(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", DeprecatedKeyWarning)
        config = mc.load_montecarlo(path)
    # The workers' payload (and config.json) reads back to the same file.
    data = mc.config_to_dict(config)
    json.dumps(data)
    assert mc.config_to_dict(_quiet(data)) == data


def _print_config(*args) -> str:
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf):
        assert main(["mission", "--print-config", *args]) == 0
    return buf.getvalue()


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_the_base_is_what_drake_quad_mission_resolves_for_its_sections(
        path, tmp_path):
    config = mc.load_montecarlo(path)
    sections = yaml.safe_load(path.read_text()).get("scenario", {})
    mission = tmp_path / "mission.yaml"
    mission.write_text(yaml.safe_dump(sections))
    printed = _print_config("--scenario", str(mission))
    assert print_config_yaml(config.scenario) == printed
    resolved = tmp_path / "resolved.yaml"
    resolved.write_text(printed)
    assert resolve_mission(load_mission(resolved)) == \
        resolve_mission(config.scenario)


@pytest.mark.parametrize("path", [p for p in SHIPPED
                                  if "faults" not in p.stem],
                         ids=lambda p: p.stem)
def test_a_sample_changes_only_the_drawn_fields(path):
    config = mc.load_montecarlo(path)
    sample = mc.draw_sample(config, mc.sample_seed(config.seed, 0))
    flown = (mc.landing_loop_for(config, sample).sections
             if config.kind == "landing"
             else mc.mission_scenario_for(config, sample))
    changed = dump_data(flown, MissionScenario, defaults=config.scenario)
    paths = set()
    for key, value in changed.items():
        if isinstance(value, dict):
            for sub, v in value.items():
                paths |= ({f"{key}.{sub}.{k}" for k in v}
                          if isinstance(v, dict) else {f"{key}.{sub}"})
        else:
            paths.add(key)
    assert paths - {"description"} <= set(DRAWN_FIELDS), paths


@pytest.mark.parametrize("data, message", [
    ({"draws": {"capsule_z": [0, 1]}},
     r"^montecarlo\.draws\.capsule_z: unknown field; known fields: "
     r"capsule_x, capsule_y"),
    ({"scenario": {"faults": {"turbulence": {"altitude": 0.0}}}},
     r"^montecarlo\.scenario\.faults\.turbulence\.altitude = 0\.0 is outside "
     r"\(0\.0, 300\.0\] m$"),
    ({"scenario": {"wind": {"frequency": -1.0}}},
     r"^montecarlo\.scenario\.wind\.frequency = -1\.0 is outside "
     r"\[0\.0, 1000\.0\] rad/s$"),
    ({"landing": {"descent_start": 1.0}},
     r"^montecarlo\.landing\.descent_start = 1\.0 is outside \[4\.0, 20\.0\) "
     r"s; after the transfer, before the end$"),
    ({"landing": {"simulator": {"max_step_size": 0.1}}},
     r"^montecarlo\.landing\.simulator\.max_step_size = 0\.1 is outside "
     r"\[0\.0001, 0\.01\] s$"),
    ({"draws": {"rotor_limit": [0.55, 1.0]}},
     r"^montecarlo\.draws\.rotor_limit\[0\] = 0\.55 is outside \[0\.\d+, "
     r"1\.5\]; the slowest rotors must hover"),
    ({"draws": {"capsule_x": [2.0, 1.0]}},
     r"^montecarlo\.draws\.capsule_x = \[2\.0, 1\.0\]: high must be >= low"),
    ({"batch_size": 0}, r"^montecarlo\.batch_size = 0 is outside \[1, 1024\]$"),
    ({"scenario": {"duration": 60.0}},
     r"^montecarlo\.scenario\.duration is not flown by the landing kind"),
    ({"scenario": {"faults": {"gust": {"start_mode": "DESCEND"}}}},
     r"^montecarlo\.scenario\.faults\.gust is not flown by the landing kind"),
    ({"scenario": {"imu": {"bias": [0.1, 0.0, 0.0]}}},
     r"^montecarlo\.scenario\.imu\.bias is drawn for each sample"),
    ({"kind": "mission", "scenario": dict(SHORT_DRAWN, seed=3)},
     r"^montecarlo\.scenario\.seed is drawn for each sample"),
    ({"kind": "mission", "scenario": SHORT},
     r"^montecarlo\.scenario\.survey_points is drawn for each sample"),
    ({"kind": "mission"},
     r"^montecarlo\.scenario\.meshcat_period = 0\.05; a campaign's samples "
     r"record no replay"),
    ({"kind": "mission", "scenario": SHORT_DRAWN,
      "landing": {"altitude": 3.0}},
     r"^montecarlo\.landing: only the landing kind flies the landing loop"),
    ({"kind": "faults", "scenario": SHORT, "draws": {"mass_variation": 0.2}},
     r"^montecarlo\.draws: the faults kind draws nothing"),
    ({"faults": ["payload_heavier"]},
     r"^montecarlo\.faults names fault scenarios; only kind: faults"),
    ({"kind": "faults", "scenario": SHORT, "faults": ["gremlins"]},
     r"^montecarlo\.faults\[0\] = 'gremlins'; allowed values: "),
])
def test_bad_keys_and_ranges_name_the_full_path(data, message):
    with pytest.raises(ValueError, match=message):
        _quiet(data)


def test_a_bad_file_is_named(tmp_path):
    f = tmp_path / "mc_bad.yaml"
    f.write_text("kind: landing\ndraws: {position_error_max: 9}\n")
    with pytest.raises(ValueError, match=rf"^{f}: montecarlo\.draws\."
                       r"position_error_max = 9\.0 is outside \[0\.0, 5\.0\] m$"):
        mc.load_montecarlo(f)
    f.write_text("- a list\n")
    with pytest.raises(ValueError, match=rf"^{f}: the file must hold a "
                       "mapping"):
        mc.load_montecarlo(f)


@pytest.mark.parametrize("old, new, message", [
    ({"noise_sigma_z": 0.1}, {"scenario": {"noise": {"sigma": {"z": 0.1}}}},
     r"montecarlo\.noise_sigma_z is deprecated; use "
     r"montecarlo\.scenario\.noise\.sigma\.z"),
    ({"imu_sigma": 0.2}, {"scenario": {"imu": {"sigma": [0.2] * 3}}},
     r"montecarlo\.imu_sigma is deprecated; use montecarlo\.scenario\.imu\."
     r"sigma"),
    ({"landing_controller": "thesis"},
     {"scenario": {"landing_controller": "thesis"}},
     r"use montecarlo\.scenario\.landing_controller"),
    ({"landing_beta": 2.0, "landing_c": 4.0, "landing_final_height": 0.1},
     {"scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                   "landing_final_height": 0.1}},
     r"use montecarlo\.scenario\.landing_beta"),
    ({"duration": 12.0, "altitude": 4.0, "transfer_time": 3.0,
      "landing_start": 5.0},
     {"landing": {"duration": 12.0, "altitude": 4.0, "transfer_time": 3.0,
                  "descent_start": 5.0}},
     r"montecarlo\.landing_start is deprecated; use "
     r"montecarlo\.landing\.descent_start"),
    ({"time_step": 0.002},
     {"landing": {"simulator": {"max_step_size": 0.002}}},
     r"montecarlo\.time_step is deprecated; use "
     r"montecarlo\.landing\.simulator\.max_step_size"),
    ({"capsule_x": [-1.0, 1.0], "rotor_limit": [0.9, 1.0],
      "mass_variation": 0.2, "vision_sigma": 0.0},
     {"draws": {"capsule_x": [-1.0, 1.0], "rotor_limit": [0.9, 1.0],
                "mass_variation": 0.2, "vision_sigma": 0.0}},
     r"montecarlo\.rotor_limit is deprecated; use "
     r"montecarlo\.draws\.rotor_limit"),
    ({"wind": {"sinusoid": False}}, {"scenario": {"wind": None}},
     r"montecarlo\.wind is deprecated; use montecarlo\.scenario\.wind and "
     r"montecarlo\.scenario\.faults\.turbulence"),
    ({"wind": {"frequency": 3.0, "dryden": {"enabled": True,
                                             "altitude": 4.0}}},
     {"scenario": {"wind": {"frequency": 3.0},
                   "faults": {"turbulence": {"altitude": 4.0}}}},
     r"montecarlo\.wind is deprecated"),
    ({"kind": "mission", "noise_sigma_z": 0.14},
     {"kind": "mission", "scenario": SHORT_DRAWN},
     r"montecarlo\.mission = 'short' is deprecated; use "
     r"montecarlo\.scenario"),
    ({"kind": "mission", "mission": "default"},
     {"kind": "mission", "scenario": CAMPAIGN_RUN},
     r"montecarlo\.mission = 'default' is deprecated"),
    ({"kind": "mission", "mission_integrator": "rk3_error_controlled",
      "field": "flat", "noise_sigma_z": 0.0},
     {"kind": "mission", "scenario": dict(
         SHORT_DRAWN, simulator=RK3_EC, field={"realistic": False},
         noise=None)},
     r"montecarlo\.mission_integrator is deprecated; use "
     r"montecarlo\.scenario\.simulator"),
    ({"kind": "mission", "mission_batch_size": 4},
     {"kind": "mission", "batch_size": 4, "scenario": SHORT_DRAWN},
     r"montecarlo\.mission_batch_size is deprecated; use "
     r"montecarlo\.batch_size"),
    # A key the old file's kind never read is dropped, with a warning.
    ({"kind": "mission", "duration": 30.0, "landing_beta": 3.0},
     {"kind": "mission", "scenario": SHORT_DRAWN},
     r"montecarlo\.duration is deprecated and the mission kind never read "
     r"it; remove it"),
    ({"kind": "faults", "capsule_x": [0.0, 1.0]},
     {"kind": "faults", "scenario": SHORT},
     r"montecarlo\.capsule_x is deprecated and the faults kind never read"),
])
def test_the_flat_keys_map_to_their_sections_with_a_warning(old, new,
                                                            message):
    flat, messages = _flat(old)
    assert any(re.search(message, m) for m in messages), messages
    # One message per old key, each ending with the release it is read in.
    assert len(messages) >= len(old) - ("kind" in old)
    assert all(m.endswith("remove it") or m.endswith(
        "The old key is read for one more release.") for m in messages)
    assert mc.config_to_dict(flat) == mc.config_to_dict(_quiet(new))


# The flat files of the previous release, as their users have them.
FLAT_LANDING = """
description: light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: landing
n: 300
seed: 2027
workers: 2
duration: 20.0
capsule_x: [-2.0, 2.0]
capsule_y: [-2.0, 2.0]
position_error_max: 1.5
vision_sigma: 0.02
noise_sigma_z: 0.14
imu_sigma: 0.1
imu_bias_max: 0.1
mass_variation: 0.1
inertia_variation: 0.1
rotor_limit: [0.9, 1.0]
wind:
  sinusoid: true
  dryden:
    enabled: true
    wind_speed_20ft: 7.716666
    altitude: 5.0
"""
FLAT_MISSION = """
description: short missions, light Dryden + thesis wind
kind: mission
mission: short
field: realistic
n: 1000
seed: 40441
workers: 2
mission_integrator: rk3_error_controlled
capsule_x: [1.5, 2.5]
capsule_y: [1.0, 2.0]
position_error_max: 1.5
noise_sigma_z: 0.14
imu_sigma: 0.1
imu_bias_max: 0.1
mass_variation: 0.1
inertia_variation: 0.1
rotor_limit: [0.9, 1.0]
wind:
  sinusoid: true
  dryden:
    enabled: true
    wind_speed_20ft: 7.716666
    altitude: 3.0
"""
FLAT_FAULTS = """
description: fault scenarios
kind: faults
mission: short
faults: []
workers: 2
noise_sigma_z: 0.14
wind:
  sinusoid: true
  dryden: {enabled: false}
"""


@pytest.mark.parametrize("text, shipped", [
    (FLAT_LANDING, "mc_landing_dryden_light_imu_aided"),
    (FLAT_MISSION, "mc_mission_dryden_light_imu_aided"),
    (FLAT_FAULTS, "mc_mission_faults")])
def test_a_flat_file_flies_what_its_sectioned_file_flies(text, shipped):
    flat, messages = _flat(yaml.safe_load(text))
    assert messages
    new = mc.load_montecarlo(scenario_file(shipped))
    # The flat files never set the field's texture size (the shipped short
    # missions draw theirs at 256 px to fit 16 missions a worker).
    flat = with_scenario(flat, field=dataclasses.replace(
        flat.scenario.field, texture_px=new.scenario.field.texture_px))
    a, b = mc.config_to_dict(flat), mc.config_to_dict(new)
    assert {k for k in a if a[k] != b[k]} <= {"description"}
    if new.kind == "faults":
        for name in mc.fault_names(new):
            assert resolve_mission(mc.fault_scenario(flat, name)) == \
                resolve_mission(mc.fault_scenario(new, name))
        return
    for i in range(3):
        sample = mc.draw_sample(new, mc.sample_seed(new.seed, i))
        assert mc.draw_sample(flat, sample["seed"]) == sample
        if new.kind == "mission":
            a, b = (dataclasses.replace(mc.mission_scenario_for(c, sample),
                                        description="") for c in (flat, new))
            assert resolve_mission(a) == resolve_mission(b)
            assert print_config_yaml(a) == print_config_yaml(b)


def test_landing_rows_of_a_flat_file_and_its_sectioned_file_agree():
    # Two short landings flown from each form (the same seeds).
    short = {"seed": 9, "workers": 0, "landing_beta": 2.0, "landing_c": 4.0,
             "duration": 8.0, "transfer_time": 2.0, "landing_start": 2.0,
             "wind": {"dryden": {"enabled": True}}}
    flat, messages = _flat(short)
    assert messages
    new = _quiet({"seed": 9, "workers": 0,
                  "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                               "faults": {"turbulence": {}}},
                  "landing": {"duration": 8.0, "transfer_time": 2.0,
                              "descent_start": 2.0}})
    keys = ("seed", "outcome", "landing_error", "touchdown_speed",
            "touchdown_time", "sim_time")
    for i in range(2):
        sample = mc.draw_sample(new, mc.sample_seed(9, i))
        rows = [mc.run_landing_sample(c, sample) for c in (flat, new)]
        assert [{k: r[k] for k in keys} for r in rows][0] == \
            {k: rows[1][k] for k in keys}
        assert rows[1]["outcome"] == "success"


@pytest.mark.parametrize("old, message", [
    ({"kind": "mission", "field": "grass"},
     r"^montecarlo\.field = 'grass'; allowed values: 'realistic', 'flat'$"),
    ({"kind": "mission", "mission": "long"},
     r"^montecarlo\.mission = 'long'; allowed values: 'short', 'default'$"),
    ({"kind": "mission", "mission_integrator": "rk4"},
     r"^montecarlo\.mission_integrator = 'rk4'; allowed values"),
    ({"noise_sigma_z": 0.1, "scenario": {"noise": {"sigma": {"z": 0.2}}}},
     r"^montecarlo\.scenario\.noise\.sigma\.z is given twice"),
])
def test_a_flat_key_with_a_bad_value_is_named(old, message):
    with pytest.raises(ValueError, match=message):
        _flat(old)
