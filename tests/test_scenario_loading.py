"""Strict scenario loading: every diagrams/ file, misspelt keys, ranges,
layering defaults <- file <- overrides."""

import dataclasses
import math

import pytest
from pydrake.common.yaml import yaml_dump_typed

from drake_quad.scenario.deprecated import DeprecatedKeyWarning
from drake_quad.scenario.loading import load_typed
from drake_quad.experiments import (
    Scenario, diagrams_dir, list_scenarios, load_scenario,
    noise_params, plant_config, reference_values, wind_params)

EXPECTED = {"backstepping_plant_a", "backstepping_plant_b", "capsule_drop",
            "capsule_pickup", "adrc_plant_a", "adrc_plant_b_wind",
            "adrc_landing", "arm_pd"}


def test_every_thesis_scenario_loads():
    names = {n for n, _ in list_scenarios()}
    assert EXPECTED <= names
    for name in EXPECTED:
        s = load_scenario(diagrams_dir() / f"{name}.yaml")
        assert s.figures, name
        assert s.section.startswith("6."), name


def test_thesis_numbers_in_the_files():
    s = load_scenario(diagrams_dir() / "adrc_plant_b_wind.yaml")
    w = wind_params(s)
    assert w.alpha == (0.1,) * 6 and w.beta == (0.25,) * 6
    assert w.frequency == 2.0
    assert s.payload.coupling_force == 0.98           # Eq 6.1
    ref = reference_values(s)
    assert ref[3:] .tolist() == [5.0, 5.0, 5.0]       # Section 6.2
    assert ref[2] == pytest.approx(math.radians(5.0))
    land = load_scenario(diagrams_dir() / "adrc_landing.yaml")
    assert noise_params(land).sigma[6] == 0.14        # Table 6.1
    L = land.reference.landing
    assert (L.alpha, L.beta, L.c, L.gamma) == (5.0, 5.0, 5.0, 0.031)  # L1
    drop = load_scenario(diagrams_dir() / "capsule_drop.yaml")
    assert drop.payload.drop_time == 5.0
    cfg = plant_config(drop)
    assert cfg.mass(True) == pytest.approx(2.0)
    assert cfg.mass(False) == pytest.approx(1.8)      # 6.3.3


def test_misspelt_key_names_the_full_path(tmp_path):
    with pytest.raises(ValueError, match=r"scenario\.wind\.alpah: unknown"):
        load_scenario(scenario_text="{plant: {model: B}, wind: {alpah: [1]}}")
    f = tmp_path / "bad.yaml"
    f.write_text("durration: 3\n")
    with pytest.raises(ValueError, match=r"bad\.yaml: scenario\.durration"):
        load_scenario(f)


def test_wrong_types_and_ranges_name_the_field():
    with pytest.raises(ValueError, match=r"scenario\.duration must be a number"):
        load_scenario(scenario_text="{duration: abc}")
    with pytest.raises(ValueError, match=r"scenario\.duration = -1"):
        load_scenario(scenario_text="{duration: -1}")
    with pytest.raises(ValueError, match=r"scenario\.reference\.phi_deg = 30"):
        load_scenario(scenario_text="{reference: {phi_deg: 30}}")
    with pytest.raises(ValueError, match=r"scenario\.controller\.type"):
        load_scenario(scenario_text="{controller: {type: pid}}")
    with pytest.raises(ValueError, match=r"scenario\.plant\.quad\.mas: unknown"):
        load_scenario(scenario_text="{plant: {quad: {mas: 2}}}")
    with pytest.raises(ValueError, match=r"^scenario\.plant\.quad\.mass = -2\.0 "
                       r"is outside \(0\.0, 100\.0\]$"):
        load_scenario(scenario_text="{plant: {quad: {mass: -2}}}")
    with pytest.raises(ValueError, match=r"^scenario\.plant\.arm\.reach_radius "
                       r"= 3\.0 is outside"):
        load_scenario(scenario_text="{plant: {arm: {reach_radius: 3}}}")
    with pytest.raises(ValueError, match=r"^scenario\.controller\.gains\.p3 = "
                       r"5\.0 is outside \(0\.0, 1\.0\)"):
        # Not Hurwitz: p1 p2 <= p3 (Eq 4.66).
        load_scenario(scenario_text="{controller: {type: adrc, gains: "
                                    "{p1: 1, p2: 1, p3: 5}}}")
    with pytest.raises(ValueError, match=r"scenario\.wind needs"):
        load_scenario(scenario_text="{plant: {model: A}, wind: {}}")
    with pytest.raises(ValueError, match=r"scenario\.noise\.sigma\.height: unknown name"):
        load_scenario(scenario_text="{noise: {sigma: {height: 1}}}")
    with pytest.raises(ValueError, match=r"scenario\.payload\.drop_time"):
        load_scenario(scenario_text="{plant: {model: A}, "
                                    "payload: {drop_time: 1}}")


def test_layers_defaults_file_overrides(tmp_path):
    f = tmp_path / "s.yaml"
    f.write_text("duration: 7\nreference: {z: 3}\n")
    s = load_scenario(f, scenario_text="{reference: {x: 1}}")
    assert (s.duration, s.reference.z, s.reference.x) == (7.0, 3.0, 1.0)
    assert s.reference.y == Scenario().reference.y     # default kept
    base = Scenario()
    t = load_scenario(defaults=base, scenario_text="{duration: 2}")
    assert t.duration == 2.0 and base.duration == 20.0  # defaults untouched


def test_dump_round_trip():
    s = load_scenario(diagrams_dir() / "adrc_landing.yaml")
    text = yaml_dump_typed(s, schema=Scenario)
    again = load_scenario(scenario_text=text)
    assert yaml_dump_typed(again, schema=Scenario) == text
    assert again.reference.landing.gamma == 0.031


def test_load_typed_for_other_schemas():
    @dataclasses.dataclass(kw_only=True)
    class Mission:
        altitude: float = 2.0
        names: list[str] = dataclasses.field(default_factory=list)

    m = load_typed(Mission, overrides="{altitude: 3, names: [a]}",
                   root="mission")
    assert m.altitude == 3.0 and m.names == ["a"]
    with pytest.raises(ValueError, match=r"mission\.altitud: unknown"):
        load_typed(Mission, overrides="{altitud: 3}", root="mission")


def test_the_old_random_seed_key_is_the_seed_with_a_warning(tmp_path):
    f = tmp_path / "old.yaml"
    f.write_text("random_seed: 6\nduration: 2\n")
    with pytest.warns(DeprecatedKeyWarning, match=r"^scenario\.random_seed "
                      r"is deprecated; use scenario\.seed\."):
        s = load_scenario(f)
    assert s.seed == 6
    with pytest.warns(DeprecatedKeyWarning), \
            pytest.raises(ValueError, match=r"scenario\.seed is given twice"):
        load_scenario(scenario_text="{random_seed: 1, seed: 2}")
