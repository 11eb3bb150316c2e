"""The roll channel's noise-modified ESO (Eq 4.80/4.81, Section 4.3.2):
its poles and measurement-to-estimate transfer function against the closed
forms, and in closed loop it keeps more measurement noise out of the roll
estimate than the plain Eq 4.66 ESO while tracking Section 6.2's 5 deg."""

import math

import numpy as np
import pytest

from drake_quad.analysis.simulation import run_scenario
from drake_quad.control import AdrcGains
from drake_quad.control.adrc import AdrcController
from drake_quad.control.eso import NoiseModifiedEsoGains, eso_matrices
from drake_quad.experiments import load_scenario
from drake_quad.scenario.catalog import scenario_file


def _phi_block(roll):
    A, By, Bv, layout = eso_matrices(AdrcGains(), roll=roll)
    s, n = layout.start["phi"], layout.start["theta"]
    return A[s:n, s:n], By[s:n, 0], layout


def test_roll_eso_poles_are_the_roots_of_eq_4_81s_polynomial():
    g = NoiseModifiedEsoGains()
    A, _, layout = _phi_block(g)
    assert layout.size == 13 and layout.value("phi") == 1
    poles = np.sort_complex(np.linalg.eigvals(A))
    roots = np.sort_complex(np.roots([1.0, g.p1, g.p2, g.p3, g.p4]))
    assert np.allclose(poles, roots, rtol=1e-9, atol=1e-9)
    # The other channels keep Eq 4.66 (the same blocks as without it).
    A0, _, _, lay0 = eso_matrices(AdrcGains())
    A1, _, _, _ = eso_matrices(AdrcGains(), roll=g)
    assert np.array_equal(A1[4:, 4:], A0[3:, 3:])


def test_measurement_to_estimate_transfer_function_closed_form():
    # Eq 4.81 with v = 0: phi^/y = (p2 s^2 + p3 s + p4) / (s^4 + p1 s^3 +
    # p2 s^2 + p3 s + p4): one order steeper than Eq 4.66's
    # (p1 s^2 + p2 s + p3) / (s^3 + p1 s^2 + p2 s + p3).
    g = NoiseModifiedEsoGains()
    A, b, layout = _phi_block(g)
    p0 = AdrcGains()
    for w in (0.5, 5.0, 50.0, 500.0):
        s = 1j * w
        x = np.linalg.solve(s * np.eye(4) - A, b)
        closed = (g.p2 * s ** 2 + g.p3 * s + g.p4) / (
            s ** 4 + g.p1 * s ** 3 + g.p2 * s ** 2 + g.p3 * s + g.p4)
        assert x[1] == pytest.approx(closed, rel=1e-9)
        plain = (p0.p1 * s ** 2 + p0.p2 * s + p0.p3) / (
            s ** 3 + p0.p1 * s ** 2 + p0.p2 * s + p0.p3)
        if w >= 500.0:   # noise band: the modified ESO passes less
            assert abs(closed) < 0.1 * abs(plain)
    assert abs(np.linalg.solve(1e-9j * np.eye(4) - A, b)[1]) == \
        pytest.approx(1.0, rel=1e-6)        # unit DC gain


def _roll_run(roll):
    def factory(scenario, config):
        from drake_quad.experiments import initial_state
        return AdrcController(
            plant_config=config, gains=AdrcGains(), roll_eso=roll,
            use_position_loop=False, period=0.001,
            initial_state=initial_state(scenario, config.quad.skid_height))
    s = load_scenario(scenario_file("attitude_5deg"),
                      scenario_text="{duration: 5.0, controller: {type: "
                      "adrc}, noise: {sigma: {phi: 0.01}, "
                      "sampling_interval: 0.001}}")
    return run_scenario(s, controller_factory=factory).log


def test_closed_loop_roll_noise_is_attenuated_and_5deg_tracked():
    plain, modified = _roll_run(None), _roll_run(NoiseModifiedEsoGains())
    k = plain.t >= 3.0
    std = {}
    for name, log in (("plain", plain), ("modified", modified)):
        phi = log.channel("state", "phi")
        est = log.channel("estimated_state", "phi")
        std[name] = float(np.std(est[k] - phi[k]))
        err = math.radians(5.0) - phi[k]
        assert abs(float(np.mean(err))) < math.radians(0.2), name
    assert std["modified"] < 0.7 * std["plain"], std
