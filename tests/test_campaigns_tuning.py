"""Gain tuning by SQP (thesis 4.6) against closed forms and re-simulation."""

import json
import math

import numpy as np
import pytest

from drake_quad.campaigns.runner import CampaignPool
from drake_quad.campaigns.tune_scenario import tuning_problem_from_dict
from drake_quad.campaigns.tuning_problems import DEFAULT_SIMULATOR
from drake_quad.campaigns.tuning import (
    StepRequirement, bound_values, step_metrics, tune)
from drake_quad.cli import main

DI = {"problem": "double_integrator_pd", "duration": 10.0, "final": 1.0,
      "step": {"rise_time": 2.0, "settling_time": 5.0,
               "overshoot_percent": 5.0},
      "effort": {"upper": [[0, 10, 6, 6]]},
      "gains": {"kp": {"initial": 0.3, "lower": 0.01, "upper": 100},
                "kd": {"initial": 0.1, "lower": 0.01, "upper": 100}}}


def second_order_step(t, kp, kd):
    """Closed-form step response of y'' + kd y' + kp y = kp (underdamped)."""
    wn, z = math.sqrt(kp), kd / (2 * math.sqrt(kp))
    wd = wn * math.sqrt(1 - z * z)
    return 1 - np.exp(-z * wn * t) * (np.cos(wd * t)
                                      + z / math.sqrt(1 - z * z) * np.sin(wd * t))


def test_step_envelope_is_sdo_style_piecewise_bounds():
    req = StepRequirement(rise_time=2, rise_percent=80, settling_time=5,
                          settling_percent=2, overshoot_percent=10,
                          undershoot_percent=1)
    upper, lower = req.bounds(8.0)
    t = np.array([0.5, 3.0, 6.0])
    np.testing.assert_allclose(bound_values(upper, t), [1.10, 1.10, 1.02])
    np.testing.assert_allclose(bound_values(lower, t), [-0.01, 0.80, 0.98])
    with pytest.raises(ValueError, match="settling_time"):
        StepRequirement(rise_time=3, settling_time=2)


def test_step_metrics_of_a_closed_form_response():
    t = np.linspace(0, 10, 20001)
    kp, kd = 4.0, 1.6  # wn = 2, zeta = 0.4
    y = second_order_step(t, kp, kd)
    m = step_metrics(t, y, initial=0.0, final=1.0, settling_percent=2.0)
    z = 0.4
    assert m["overshoot_percent"] == pytest.approx(
        100 * math.exp(-math.pi * z / math.sqrt(1 - z * z)), rel=1e-4)


def test_sqp_finds_the_known_optimum_of_a_pd_loop():
    # Minimise the ISE of y'' = u, u = kp (1 - y) - kd y', subject to
    # u(0) = kp <= 6 (effort bound) and overshoot <= 5 %: ISE falls with kp
    # and with lower damping, so the optimum is kp = 6 with the overshoot
    # bound active, zeta* = -ln(0.05) / sqrt(pi^2 + ln(0.05)^2) = 0.690.
    problem = tuning_problem_from_dict(DI)
    with CampaignPool(workers=2) as pool:
        result = tune(problem, pool=pool)
    assert result.success
    kp, kd = result.gains["kp"], result.gains["kd"]
    zeta_star = -math.log(0.05) / math.sqrt(math.pi ** 2 + math.log(0.05) ** 2)
    assert kp == pytest.approx(6.0, rel=2e-3)
    assert kd == pytest.approx(2 * zeta_star * math.sqrt(6.0), rel=1e-2)
    # The closed-form response of the tuned gains meets every bound
    # (sampled constraints miss the continuous peak by < 0.1 %).
    t = np.linspace(0, 10, 10001)
    m = step_metrics(t, second_order_step(t, kp, kd), initial=0, final=1)
    assert m["overshoot_percent"] <= 5.05
    assert m["rise_time"] <= 2.0 and m["settling_time"] <= 5.0
    # The poor start violated them; the history records the path.
    assert result.history[0]["worst_margin"] < -0.5
    assert result.history[-1]["worst_margin"] >= 0
    # Gradients were batches of n + 1 = 3 parallel simulations.
    assert result.simulations >= 3 * result.iterations // 2


def test_tune_cli_meets_the_altitude_bounds_with_backstepping(tmp_path):
    from drake_quad.campaigns.channels import simulate_altitude_step
    out = tmp_path / "tune"
    assert main(["tune", "diagrams/tune_altitude_backstepping.yaml",
                 "--out", str(out)]) == 0
    doc = json.loads((out / "result.json").read_text())
    assert doc["success"]
    assert (out / "convergence.png").stat().st_size > 1000
    assert (out / "responses.png").stat().st_size > 1000
    # Independent re-simulation of the tuned and the initial gains.
    setup = dict(initial=4.0, final=5.0, duration=6.0,
                 simulator=dict(DEFAULT_SIMULATOR, max_step_size=0.004),
                 sample_interval=0.01)
    t, z, U1, fail = simulate_altitude_step(
        controller="backstepping", gains=doc["gains"], setup=setup)
    assert fail is None
    m = step_metrics(t, z, initial=4.0, final=5.0)
    assert m["rise_time"] <= 1.5 and m["settling_time"] <= 3.0
    assert m["overshoot_percent"] <= 5.1
    assert U1.max() <= 58.8 * 1.01 and U1.min() >= 0.0
    t, z, U1, fail = simulate_altitude_step(
        controller="backstepping", gains=doc["initial_gains"], setup=setup)
    assert step_metrics(t, z, initial=4.0, final=5.0)["overshoot_percent"] > 5
