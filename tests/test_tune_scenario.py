"""The tuning scenario loads with the one typed loader; errors name the
field path from ``tune``; defaults are the tuning dataclasses' own."""

import pytest

from drake_quad.campaigns.tune_scenario import (
    TuneScenario, load_tuning_problem, tuning_problem_from_dict)
from drake_quad.campaigns.tuning import SolverOptions, StepRequirement
from drake_quad.scenario.deprecated import DeprecatedKeyWarning


def test_shipped_tuning_scenarios_load_as_written():
    p = load_tuning_problem("diagrams/tune_altitude_adrc.yaml")
    assert p.problem == "altitude_adrc"
    assert (p.initial, p.final, p.duration) == (4.0, 5.0, 6.0)
    assert p.gains["k1z"].table == 10.5246          # Table 6.3
    assert p.fixed == {"p1": 29.5659, "p2": 2907.0, "p3": 3000.0}
    assert p.effort.upper == ((0.0, 6.0, 58.8, 58.8),)
    # Not in the file: the dataclasses' defaults.
    assert p.solver.objective == SolverOptions().objective
    b = load_tuning_problem("diagrams/tune_altitude_backstepping.yaml")
    assert set(b.gains) == {"p7", "p8"}
    # The integrator is Drake's SimulatorConfig, written as in every file.
    for problem in (p, b):
        assert problem.simulator["integration_scheme"] == "runge_kutta3"
        assert problem.simulator["max_step_size"] == 0.004
        assert problem.simulator["use_error_control"] is False


def test_the_old_time_step_key_is_the_simulator_step_with_a_warning():
    with pytest.warns(DeprecatedKeyWarning, match=r"^tune\.time_step is "
                      r"deprecated; use tune\.simulator\.max_step_size"):
        p = load_tuning_problem("diagrams/tune_altitude_backstepping.yaml",
                                "{time_step: 0.003}")
    assert p.simulator["max_step_size"] == 0.003
    assert p.simulator["integration_scheme"] == "runge_kutta3"


def test_schema_defaults_are_the_dataclasses_defaults():
    s = TuneScenario()
    step = StepRequirement()
    assert s.step.rise_time == step.rise_time
    assert s.step.overshoot_percent == step.overshoot_percent
    assert s.solver.max_iterations == SolverOptions().max_iterations


@pytest.mark.parametrize("text, match", [
    ("{duration: -1}", r"tune\.duration = -1\.0 is outside"),
    ("{step: {rise_time: 0}}", r"tune\.step\.rise_time = 0\.0"),
    ("{solver: {max_iterations: 0}}", r"tune\.solver\.max_iterations = 0"),
    ("{solver: {tolerance: 1.0e-5, tolerence: 1}}",
     r"tune\.solver\.tolerence: unknown field"),
    ("{gains: {k9: {initial: 1, lower: 0.5, upper: 2}}}", r"gains\.k9"),
    ("{problem: x}", r"tune\.problem = 'x'; allowed values"),
    ("{simulator: {max_step_size: 0.5}}",
     r"^tune\.simulator\.max_step_size = 0\.5 is outside \[1e-05, 0\.05\] s$"),
    ("{duration: null}", r"tune\.duration must not be null"),
])
def test_bad_tuning_input_names_the_field(text, match):
    with pytest.raises(ValueError, match=match):
        load_tuning_problem("diagrams/tune_altitude_backstepping.yaml", text)


def test_a_gain_needs_initial_lower_upper():
    with pytest.raises(ValueError, match=r"tune\.gains\.kp: missing "
                       r"required field\(s\): lower, upper"):
        tuning_problem_from_dict({"problem": "double_integrator_pd",
                                  "gains": {"kp": {"initial": 1.0}}})
