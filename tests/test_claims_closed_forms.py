"""The closed forms of docs/closed_forms.md, each against a case solved
independently: a linear model's steady state by numpy.linalg.solve, a
matrix exponential, a state-space frequency response, dense sampling, a
Monte Carlo; the tolerances are the numerical error of that solution."""

import dataclasses
import math

import numpy as np
import pytest
from scipy.linalg import expm

from drake_quad.control import AdrcGains, BacksteppingGains, PROFILES
from drake_quad.control.backstepping import backstepping_law
from drake_quad.control.eso import eso_matrices
from drake_quad.control.landing_profile import landing_profile
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import make_reference
from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.quadrotor import (
    PlantConfig, ground_effect, quadrotor_dynamics)
from drake_quad.reproduce import closed_forms as cf
from drake_quad.reproduce.claims_landing import std_ratio_interval
from drake_quad.reproduce.claims_payload import step_residual


def _closed_loop_altitude(config, model, payload):
    """(z, z') -> (z', z'') of backstepping_law on quadrotor_dynamics at a
    level hover, everything else at rest, reference z = 5 m."""
    gains = BacksteppingGains()
    ref = make_reference(z=5.0)
    p = config.parameter_vector()

    def f(zs):
        x = np.zeros(12)
        x[6], x[7] = zs
        U, _ = backstepping_law(x, ref, model, gains,
                                use_position_loop=False)
        xd = quadrotor_dynamics(list(x), list(U), p,
                                model_b=config.model == "B",
                                ground_contact=False, Omega_r=0.0,
                                payload=payload)
        return np.array([xd[6], xd[7]])
    return f


def _steady_offset(f, x0=(5.0, 0.0)):
    """Equilibrium of the affine map f by one Newton step from x0, the
    Jacobian by central differences (exact for an affine f)."""
    x0 = np.asarray(x0, float)
    A = np.column_stack([(f(x0 + h) - f(x0 - h)) / (2e-3)
                         for h in np.eye(2) * 1e-3])
    x_eq = x0 - np.linalg.solve(A, f(x0))
    # Affine: f vanishes at the equilibrium to rounding.
    assert np.max(np.abs(f(x_eq))) < 1e-9
    return x_eq[0] - 5.0


@pytest.mark.parametrize("case, plant_payload, model_payload", [
    ("pick-up", 1.0, False), ("drop", 0.0, True)])
def test_backstepping_offset_plant_b_by_linear_solve(case, plant_payload,
                                                     model_payload):
    # Plant B, the controller built with (drop) or without (pick-up) the
    # capsule, the plant the other way.
    config = PlantConfig(model="B", ground_contact=False)
    model = ControllerModel.from_plant_config(config,
                                              payload_attached=model_payload)
    offset = _steady_offset(_closed_loop_altitude(config, model,
                                                  plant_payload))
    g = BacksteppingGains()
    expected = cf.backstepping_altitude_offset(
        gravity=config.quad.gravity,
        plant_mass=config.mass(bool(plant_payload)),
        model_mass=config.mass(model_payload), pa=g.p7, pb=g.p8)
    assert offset == pytest.approx(expected, rel=1e-9)
    # The inverted form is 10 % off: the test tells them apart.
    inverted = config.quad.gravity * (config.mass(model_payload)
                                      / config.mass(bool(plant_payload))
                                      - 1.0) / (g.p7 * g.p8 + 1.0)
    assert abs(inverted / offset - 1.0) > 0.05


def test_backstepping_offset_plant_a_mass_mismatch_by_linear_solve():
    q = QuadrotorParams()
    plant = PlantConfig(model="A", ground_contact=False,
                        quad=dataclasses.replace(q, mass=1.25 * q.mass))
    model = ControllerModel.from_plant_config(
        PlantConfig(model="A", ground_contact=False))
    offset = _steady_offset(_closed_loop_altitude(plant, model, None))
    g = BacksteppingGains()
    assert offset == pytest.approx(cf.backstepping_altitude_offset(
        gravity=q.gravity, plant_mass=1.25 * q.mass, model_mass=q.mass,
        pa=g.p7, pb=g.p8), rel=1e-9)
    assert offset == pytest.approx(-0.1641, abs=5e-5)


@pytest.mark.parametrize("tau", [0.5, 2.0, 4.0, 8.0])
def test_step_residual_against_the_matrix_exponential(tau):
    g = BacksteppingGains()
    a, b = g.p7 + g.p8, g.p7 * g.p8 + 1.0
    # e'' + a e' + b e = d from rest: the affine system's exact solution.
    M = np.zeros((3, 3))
    M[0, 1], M[1, 0], M[1, 1], M[1, 2] = 1.0, -b, -a, 1.0
    e = (expm(M * tau) @ np.array([0.0, 0.0, 1.0]))[0]
    share = abs(1.0 - e * b)
    assert step_residual(g.p7, g.p8, tau) == pytest.approx(share, rel=1e-9,
                                                           abs=1e-15)


def test_eso_lag_against_the_state_space():
    A, By, _, layout = eso_matrices(AdrcGains())
    k = layout.channels.index("z")
    for w in (0.5, 2.0, 10.0):
        s = 1j * w
        x = np.linalg.solve(s * np.eye(A.shape[0]) - A, By[:, k])
        H = x[layout.disturbance("z")] / s ** 2
        assert cf.eso_disturbance_lag(AdrcGains().eso_gains(), w) == \
            pytest.approx(abs(1.0 - H), rel=1e-9)
    assert cf.eso_disturbance_lag(AdrcGains().eso_gains(), 2.0) == \
        pytest.approx(0.896, abs=5e-4)
    w0 = cf.bandwidth_for_lag(0.2, 2.0)
    assert cf.eso_disturbance_lag((3 * w0, 3 * w0 ** 2, w0 ** 3), 2.0) == \
        pytest.approx(0.2, rel=1e-9)
    with pytest.raises(ValueError, match="lag"):
        cf.bandwidth_for_lag(1.5, 2.0)


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_landing_profile_peak_rate_and_end_height(name):
    p = PROFILES[name]
    t = np.linspace(0.0, 3.0 * max(1.0, p.c / p.beta), 300001)
    _, dz, _ = landing_profile(t, p)
    assert np.max(-dz) == pytest.approx(
        cf.profile_peak_rate(p.alpha, p.beta, p.gamma), rel=1e-6)
    assert float(landing_profile(60.0, p)[0]) == pytest.approx(
        cf.profile_final_height(p.alpha, p.gamma), abs=1e-9)


def test_held_noise_integral_by_monte_carlo():
    rng = np.random.default_rng(3)
    sigma, h, N, draws = 0.14, 0.01, 600, 20000
    n = rng.normal(0.0, sigma, size=(draws, N))
    integral = h * n.sum(axis=1)
    closed = cf.held_noise_integral_std(sigma, h, N * h)
    # Standard error of a std estimate: 1 / sqrt(2 (draws - 1)) = 0.5 %.
    assert np.std(integral) == pytest.approx(closed, rel=3 * 0.005)
    # The change over a 1 s window (100 samples) against sigma x 1 s.
    w = h * n[:, :100].sum(axis=1)
    assert np.std(w) / (sigma * 1.0) == pytest.approx(math.sqrt(h),
                                                      rel=3 * 0.005)


def test_std_ratio_interval_covers_95_percent():
    rng = np.random.default_rng(5)
    lo, hi = std_ratio_interval(12)
    assert (lo, hi) == pytest.approx((0.589, 1.412), abs=1e-3)
    s = np.std(rng.normal(size=(20000, 12)), axis=1, ddof=1)
    inside = np.mean((s >= lo) & (s <= hi))
    assert inside == pytest.approx(0.95, abs=3 * math.sqrt(0.95 * 0.05
                                                            / 20000))


@pytest.mark.parametrize("z", [0.2, 0.3, 0.5, 1.0, 2.0])
def test_ground_effect_hover_thrust_holds_the_plant(z):
    config = PlantConfig(model="B", ground_contact=False)
    q = config.quad
    m = config.mass(True)
    G = ground_effect(z, config.ground_effect_rho(), q.rotor_radius,
                      q.ground_effect_max)
    x = np.zeros(12)
    x[6] = z
    U = [cf.ground_effect_hover_thrust(m, q.gravity, G), 0.0, 0.0, 0.0]
    xd = quadrotor_dynamics(list(x), U, config.parameter_vector(),
                            model_b=True, ground_contact=False, Omega_r=0.0,
                            payload=1.0)
    assert abs(xd[7]) < 1e-12


def test_free_body_wind_amplitude():
    from drake_quad.reproduce.claims_tracking import sinusoid_amplitude
    beta, n = 0.25, 2.0
    t = np.linspace(0.0, 20.0, 200001)
    dt = t[1] - t[0]
    a = beta * np.sin(n * t)
    # The exact double integral of the sampled acceleration (trapezoid on a
    # 0.1 ms grid: error ~ (n dt)^2 / 12).
    v = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * dt)])
    x = np.concatenate([[0.0], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt)])
    # From rest the free body also drifts by (beta / n) t: remove it.
    x = x - (beta / n) * t
    assert sinusoid_amplitude(t, x, n) == pytest.approx(beta / n ** 2,
                                                        rel=1e-6)
