"""Step-response metrics against closed-form first/second-order responses."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from drake_quad.analysis.metrics import control_effort, step_metrics

T = np.linspace(0.0, 30.0, 300001)  # 0.1 ms grid: interpolation error ~1e-8


def test_first_order_closed_forms():
    tau = 0.7
    y = 1.0 - np.exp(-T / tau)
    m = step_metrics(T, y, 1.0)
    assert m["rise_time"] == pytest.approx(tau * math.log(9.0), rel=1e-6)
    assert m["settling_time"] == pytest.approx(tau * math.log(50.0), rel=1e-6)
    assert m["overshoot_percent"] == 0.0
    assert m["IAE"] == pytest.approx(tau, rel=1e-6)        # int e^-t/tau
    assert m["ISE"] == pytest.approx(tau / 2.0, rel=1e-6)  # int e^-2t/tau
    assert abs(m["steady_state_error"]) < 1e-9


def _second_order(zeta, wn, t):
    wd = wn * math.sqrt(1 - zeta ** 2)
    return 1 - np.exp(-zeta * wn * t) / math.sqrt(1 - zeta ** 2) * np.sin(
        wd * t + math.acos(zeta))


def test_second_order_underdamped_overshoot_and_settling():
    zeta, wn = 0.3, 2.0
    y = _second_order(zeta, wn, T)
    m = step_metrics(T, y, 1.0)
    expected_os = 100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta ** 2))
    assert m["overshoot_percent"] == pytest.approx(expected_os, rel=1e-6)
    # Settling: the last root of |y - 1| = 0.02, found on the closed form.
    def f(t):
        return abs(_second_order(zeta, wn, np.array([t]))[0] - 1) - 0.02
    grid = np.linspace(0.01, 20, 200001)
    vals = np.array([f(t) for t in grid[::100]])
    last = np.nonzero(vals > 0)[0][-1]
    t_s = brentq(f, grid[::100][last], grid[::100][last + 1])
    assert m["settling_time"] == pytest.approx(t_s, abs=1e-4)
    # Rise time 10-90 % from the closed form roots.
    def g(t, lv):
        return _second_order(zeta, wn, np.array([t]))[0] - lv
    t10, t90 = brentq(g, 0, 1.0, args=(0.1,)), brentq(g, 0, 1.5, args=(0.9,))
    assert m["rise_time"] == pytest.approx(t90 - t10, abs=1e-6)


def test_critically_damped_integrals_and_scaled_step():
    wn, step, y0 = 3.0, 4.0, 1.0
    y = y0 + step * (1 - np.exp(-wn * T) * (1 + wn * T))
    m = step_metrics(T, y, y0 + step)
    assert m["IAE"] == pytest.approx(step * 2.0 / wn, rel=1e-6)
    assert m["ISE"] == pytest.approx(step ** 2 * 5.0 / (4.0 * wn), rel=1e-6)
    assert m["overshoot_percent"] == 0.0


def test_negative_step_and_steady_state_error():
    y = 5.0 - 4.0 * (1 - np.exp(-T))  # 5 -> 1.0 but the reference is 0.5
    m = step_metrics(T, y, 0.5)
    assert m["steady_state_error"] == pytest.approx(-0.5, abs=1e-6)
    assert math.isnan(m["settling_time"])   # never enters the 2 % band
    # Never reaches 90 % of the way (0.889 of it): no rise time.
    assert math.isnan(m["rise_time"])


def test_control_effort_of_a_sinusoid():
    t = np.linspace(0, 2 * math.pi, 200001)
    e = control_effort(t, 3.0 * np.sin(t))
    assert e["effort_u2"] == pytest.approx(9.0 * math.pi, rel=1e-8)
    assert e["effort_abs"] == pytest.approx(12.0, rel=1e-8)


def test_bad_input_is_rejected():
    with pytest.raises(ValueError, match="same length"):
        step_metrics([0.0, 1.0, 2.0], [0.0, 1.0], 1.0)
