"""The transit plan settings are declared once
(planning/transit_settings.py: TransitPlanSettings) and used by both the
mission's ``transit`` section and the trajopt transit scenario: both
resolve the same defaults from it, neither declares a plan field of its
own, and a bad value in either YAML fails naming the field path and the
range before any leg is planned."""

import dataclasses
import math
import pathlib

import pytest

from drake_quad.cli import main
from drake_quad.mission.resolve import resolve_mission
from drake_quad.mission.scenario import MissionScenario, load_mission
from drake_quad.mission.transit.controller import _plan_leg
from drake_quad.mission.transit.section import (ResolvedTransit,
                                                TransitSection)
from drake_quad.planning.transit import TransitSettings
from drake_quad.planning.transit_scenario import (TransitScenario,
                                                  load_transit, to_settings)
from drake_quad.planning.transit_settings import (TransitPlan,
                                                  TransitPlanSettings)
from drake_quad.scenario.catalog import scenario_file

ROOT = pathlib.Path(__file__).resolve().parents[1]
MISSION = scenario_file("mission_transit")
TRAJOPT = scenario_file("trajopt_transit")
PLAN_FIELDS = [f.name for f in dataclasses.fields(TransitPlanSettings)]


def _plan(resolved) -> dict:
    return {name: getattr(resolved, name) for name in PLAN_FIELDS}


def test_the_plan_fields_are_declared_once():
    # The frozen form has the schema's fields, in its order.
    assert [f.name for f in dataclasses.fields(TransitPlan)] == PLAN_FIELDS
    # The four classes that carry them inherit them: none declares one.
    for cls, base in ((TransitSection, TransitPlanSettings),
                      (TransitScenario, TransitPlanSettings),
                      (ResolvedTransit, TransitPlan),
                      (TransitSettings, TransitPlan)):
        assert issubclass(cls, base)
        own = set(cls.__dict__.get("__annotations__", {}))
        assert not own & set(PLAN_FIELDS), (cls.__name__, own)


def test_mission_and_trajopt_resolve_the_same_defaults():
    mission = resolve_mission(MissionScenario()).transit
    trajopt = to_settings(TransitScenario())
    assert _plan(mission) == _plan(trajopt)
    # ... the declaration's, the disputed default settled once.
    assert _plan(mission) == TransitPlanSettings().plan_fields()
    assert mission.num_segments == trajopt.num_segments == 30
    assert mission.obstacles == () and mission.duration_bounds == (1.0, 60.0)
    assert mission.max_tilt == pytest.approx(math.radians(25.0), abs=1e-7)


def test_the_two_transit_yaml_files_plan_the_same_legs():
    # mission_transit.yaml places the cylinders of trajopt_transit.yaml
    # (its comment says so): the same plan settings, obstacle by obstacle.
    mission = resolve_mission(load_mission(MISSION)).transit
    trajopt = to_settings(load_transit(TRAJOPT))
    assert _plan(mission) == _plan(trajopt)
    assert [o.center for o in trajopt.obstacles] == [(6.0, 8.0),
                                                     (11.0, 14.9)]
    assert mission.cruise_altitude == trajopt.cruise_altitude == 5.0


RANGE = r"is outside \(0\.0, 1\.5707963267948966\) rad"


@pytest.mark.parametrize("value", ["2.0", "0.0", "-0.1", "1.5707963267948966"])
def test_a_bad_max_tilt_in_the_mission_yaml_fails_before_planning(
        value, tmp_path, capsys):
    misses = _plan_leg.cache_info().misses
    with pytest.raises(ValueError, match=rf"^mission\.transit\.max_tilt = "
                                         rf"{value} {RANGE}$"):
        load_mission(MISSION, overrides=f"{{transit: {{max_tilt: {value}}}}}")
    out = tmp_path / "m"
    assert main(["mission", str(MISSION), "--scenario-text",
                 f"{{transit: {{max_tilt: {value}}}}}", "--no-meshcat",
                 "--no-progress", "--out", str(out)]) == 2
    assert f"mission.transit.max_tilt = {value} is outside " \
        "(0.0, 1.5707963267948966) rad" in capsys.readouterr().err
    # No leg was planned and nothing was written.
    assert _plan_leg.cache_info().misses == misses
    assert not out.exists() or not any(out.iterdir())


@pytest.mark.parametrize("value", ["2.0", "0.0"])
def test_a_bad_max_tilt_in_the_trajopt_yaml_fails_before_planning(
        value, tmp_path, capsys):
    with pytest.raises(ValueError, match=rf"^transit\.max_tilt = {value} "
                                         rf"{RANGE}$"):
        load_transit(TRAJOPT, f"{{max_tilt: {value}}}")
    out = tmp_path / "t"
    assert main(["trajopt", str(TRAJOPT), "--transit", "--scenario-text",
                 f"{{max_tilt: {value}}}", "--out", str(out)]) == 2
    assert f"transit.max_tilt = {value}" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("text, match", [
    ("{num_segments: 3}", r"^transit\.num_segments = 3 is outside "
     r"\[4, 200\]$"),
    ("{min_replan_horizon: -1}", r"^transit\.min_replan_horizon = -1\.0 is "
     r"outside \[0\.0, 100\.0\] s$"),
    ("{duration_bounds: [5, 2]}", r"^transit\.duration_bounds\[1\] = 2\.0 "
     r"is outside \(5\.0, 1000\.0\] s; the upper bound must exceed the "
     r"lower$"),
    ("{obstacles: [{center: [0.5, 0], radius: 0.5}]}",
     r"^transit\.obstacles\[0\] .* covers transit\.base \(0\.00, 0\.00\), "
     r"0\.50 m from its axis; allowed: more than 1\.50 m$"),
    ("{obstacles: [{x: 1, y: 1}]}",
     r"transit\.obstacles\[0\]\.x: unknown field; known fields: center, "
     r"radius, height"),
])
def test_the_shared_checks_name_the_trajopt_path(text, match):
    with pytest.raises(ValueError, match=match):
        load_transit(TRAJOPT, text)


def test_the_same_bad_value_names_each_schema_path():
    for text, load, path in (
            ("{transit: {replan_error: 0}}",
             lambda t: load_mission(overrides=t), "mission.transit"),
            ("{replan_error: 0}", lambda t: load_transit(TRAJOPT, t),
             "transit")):
        with pytest.raises(ValueError) as e:
            load(text)
        assert str(e.value) == (f"{path}.replan_error = 0.0 is outside "
                                "(0.0, 100.0] m")
