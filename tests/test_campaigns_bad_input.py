"""Malformed and extreme campaign files: a clean ValueError (exit code 2)
naming the field, never a traceback, never an output folder."""

import copy
import math

import pytest
import yaml
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from drake_quad.campaigns.montecarlo import montecarlo_from_dict
from drake_quad.campaigns.tune_scenario import tuning_problem_from_dict
from drake_quad.cli import main

MC_VALID = yaml.safe_load(open("diagrams/mc_landing_dryden_light_imu_aided.yaml"))
TUNE_VALID = yaml.safe_load(open("diagrams/tune_altitude_backstepping.yaml"))

# Values that no numeric field accepts.
JUNK = st.one_of(
    st.text(max_size=8), st.none(), st.booleans(),
    st.sampled_from([math.nan, math.inf, -math.inf, -1e12, 1e12]),
    st.lists(st.integers(), max_size=3),
    st.dictionaries(st.text(max_size=3), st.integers(), max_size=2))
# Anything at all (some valid, some not).
ANY = st.one_of(JUNK, st.integers(-10**6, 10**6),
                st.floats(allow_nan=True, allow_infinity=True))


def _numeric_paths(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _numeric_paths(v, prefix + (k,))
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            yield prefix + (k,)


# Numeric fields where null has a meaning (default derived elsewhere).
OPTIONAL = ("table", "min_advection_speed")
MC_NUMERIC = sorted(_numeric_paths(MC_VALID))
TUNE_NUMERIC = sorted(_numeric_paths(TUNE_VALID))


def _set(d, path, value):
    d = copy.deepcopy(d)
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return d


@settings(max_examples=60, deadline=None, database=None)
@given(path=st.sampled_from(MC_NUMERIC), value=JUNK)
def test_montecarlo_numeric_fields_reject_junk_by_name(path, value):
    assume(not (value is None and path[-1] in OPTIONAL))
    with pytest.raises(ValueError) as e:
        montecarlo_from_dict(_set(MC_VALID, path, value))
    assert path[-1] in str(e.value)


@settings(max_examples=60, deadline=None, database=None)
@given(path=st.sampled_from(TUNE_NUMERIC), value=JUNK)
def test_tuning_numeric_fields_reject_junk_by_name(path, value):
    assume(not (value is None and path[-1] in OPTIONAL))
    with pytest.raises(ValueError) as e:
        tuning_problem_from_dict(_set(TUNE_VALID, path, value))
    assert path[-1] in str(e.value) or path[-2] in str(e.value)


@settings(max_examples=80, deadline=None, database=None)
@given(path=st.sampled_from(MC_NUMERIC + [
    ("kind",), ("scenario", "wind"), ("scenario", "faults", "turbulence"),
    ("draws", "rotor_limit"), ("draws", "capsule_x"),
    ("landing", "simulator")]),
       value=ANY)
def test_montecarlo_any_value_is_accepted_or_a_value_error(path, value):
    try:
        montecarlo_from_dict(_set(MC_VALID, path, value))
    except ValueError:
        pass  # anything else (TypeError, KeyError, ...) fails the test


@settings(max_examples=80, deadline=None, database=None)
@given(path=st.sampled_from(TUNE_NUMERIC + [("problem",), ("gains",),
                                            ("step",), ("effort", "upper")]),
       value=ANY)
def test_tuning_any_value_is_accepted_or_a_value_error(path, value):
    try:
        tuning_problem_from_dict(_set(TUNE_VALID, path, value))
    except ValueError:
        pass


@settings(max_examples=25, deadline=None, database=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(["montecarlo", "tune"]),
       path_value=st.one_of(
           st.tuples(st.just("numeric"), st.integers(0, 10**6), JUNK),
           st.tuples(st.just("text"), st.just(0),
                     st.text(max_size=40)),
           st.tuples(st.just("unknown_key"), st.just(0),
                     st.text(min_size=1, max_size=6))))
def test_cli_exits_2_and_writes_nothing(tmp_path_factory, command, path_value):
    tmp = tmp_path_factory.mktemp("bad")
    kind, k, v = path_value
    valid = MC_VALID if command == "montecarlo" else TUNE_VALID
    paths = MC_NUMERIC if command == "montecarlo" else TUNE_NUMERIC
    scenario = tmp / "scenario.yaml"
    if kind == "numeric":
        path = paths[k % len(paths)]
        if v is None and path[-1] in OPTIONAL:
            v = "null?"
        scenario.write_text(yaml.safe_dump(_set(valid, path, v)))
    elif kind == "text":
        # Random text: not YAML, not a mapping, or a mapping of unknown keys.
        scenario.write_text("not_a_field_" + v if ":" in v else v)
    else:
        scenario.write_text(yaml.safe_dump(dict(valid, **{"zz_" + v: 1})))
    out = tmp / "out"
    assert main([command, str(scenario), "--out", str(out)]) == 2
    assert not out.exists()
    assert list(tmp.iterdir()) == [scenario]


def test_cli_rejects_bad_options_before_any_output(tmp_path):
    out = tmp_path / "out"
    assert main(["montecarlo", "diagrams/mc_landing_thesis_conditions_imu_aided.yaml", "--n", "0",
                 "--out", str(out)]) == 2
    assert main(["montecarlo", "diagrams/mc_landing_thesis_conditions_imu_aided.yaml", "--workers",
                 "-3", "--out", str(out)]) == 2
    assert main(["tune", "diagrams/tune_altitude_adrc.yaml", "--scheduler",
                 "nonsense", "--out", str(out)]) == 2
    assert main(["montecarlo", str(tmp_path / "missing.yaml"),
                 "--out", str(out)]) == 2
    assert not out.exists()


def test_messages_name_the_field():
    turbulence = ("scenario", "faults", "turbulence")
    with pytest.raises(ValueError, match=r"^montecarlo\.scenario\.faults\."
                       r"turbulence\.wind_speed_20ft = -3\.0 is outside"):
        montecarlo_from_dict(_set(MC_VALID, turbulence + ("wind_speed_20ft",),
                                  -3.0))
    with pytest.raises(ValueError, match=r"^montecarlo\.scenario\.imu\."
                       r"sigma\[0\] = -0\.1 is outside \[0\.0, 10\.0\] m/s\^2$"):
        montecarlo_from_dict(_set(MC_VALID, ("scenario", "imu", "sigma"),
                                  [-0.1, 0.1, 0.1]))
    with pytest.raises(ValueError, match=r"^montecarlo\.scenario\."
                       r"landing_controller = 'imu'; allowed values"):
        montecarlo_from_dict(_set(MC_VALID, ("scenario", "landing_controller"),
                                  "imu"))
    with pytest.raises(ValueError, match=r"^montecarlo\.scenario\.faults\."
                       r"turbulence\.gust: unknown field"):
        montecarlo_from_dict(_set(MC_VALID, turbulence + ("gust",), 1))
    with pytest.raises(ValueError, match=r"gains\.p7\.initial"):
        tuning_problem_from_dict(_set(TUNE_VALID, ("gains", "p7", "initial"),
                                      500.0))
    with pytest.raises(ValueError, match=r"gains\.q9"):
        tuning_problem_from_dict(_set(TUNE_VALID, ("gains", "q9"),
                                      {"initial": 1, "lower": 0.1,
                                       "upper": 2}))
