"""Dryden turbulence (MIL-F-8785C low altitude) against its closed forms."""

import math

import numpy as np
import pytest
import scipy.integrate
import scipy.signal
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import VectorLogSink

from drake_quad.plants.turbulence import (
    FT, KNOT, DrydenParams, DrydenTurbulence, dryden_low_altitude,
    dryden_psd, dryden_state_space, mean_wind_log_profile)


def test_low_altitude_scales_follow_the_spec():
    W20 = 15 * KNOT
    # At 1000 ft the low-altitude model meets the medium/high-altitude one:
    # L_u = L_v = L_w = 1000 ft and isotropic intensities.
    s = dryden_low_altitude(altitude=1000 * FT, wind_speed_20ft=W20,
                            advection_speed=10.0)
    assert s.L_u == pytest.approx(1000 * FT, rel=1e-12)
    assert s.L_w == pytest.approx(1000 * FT, rel=1e-12)
    assert s.sigma_u == pytest.approx(s.sigma_w, rel=1e-12)
    # sigma_w = 0.1 W20 at every altitude.
    s5 = dryden_low_altitude(altitude=5.0, wind_speed_20ft=W20,
                             advection_speed=10.0)
    assert s5.sigma_w == pytest.approx(0.1 * W20)
    # Hand evaluation at h = 5 m = 16.404 ft.
    h = 5.0 / 0.3048
    assert s5.L_u == pytest.approx(h / (0.177 + 0.000823 * h) ** 1.2 * 0.3048)
    assert s5.sigma_u / s5.sigma_w == pytest.approx(
        (0.177 + 0.000823 * h) ** -0.4)
    assert s5.L_w == pytest.approx(5.0)
    # Below 10 ft the formulas are held at 10 ft.
    s1 = dryden_low_altitude(altitude=1.0, wind_speed_20ft=W20,
                             advection_speed=10.0)
    assert s1.L_w == pytest.approx(10 * FT)
    # The log profile gives W20 at 20 ft.
    assert mean_wind_log_profile(20 * FT, W20) == pytest.approx(W20)


def test_advection_speed_has_a_floor_at_hover():
    p = DrydenParams(airspeed=0.0)
    assert p.advection_speed() == pytest.approx(
        mean_wind_log_profile(5.0, p.wind_speed_20ft))
    assert DrydenParams(airspeed=12.0).advection_speed() == 12.0
    assert DrydenParams(min_advection_speed=3.0).advection_speed() == 3.0


@pytest.mark.parametrize("V", [3.0, 30.0])
def test_filter_gain_squared_is_the_dryden_spectrum(V):
    s = dryden_low_altitude(altitude=5.0, wind_speed_20ft=15 * KNOT,
                            advection_speed=V)
    A, B, C = dryden_state_space(s)
    for w in (0.01, 0.3, 1.0, 7.0, 40.0):
        H = C @ np.linalg.solve(1j * w * np.eye(len(A)) - A, B)
        for k, (comp, sig, L) in enumerate((("u", s.sigma_u, s.L_u),
                                            ("v", s.sigma_v, s.L_v),
                                            ("w", s.sigma_w, s.L_w))):
            # Driving noise of intensity pi = one-sided unit spectrum.
            assert abs(H[k, k]) ** 2 == pytest.approx(
                dryden_psd(w, sigma=sig, L=L, V=V, component=comp), rel=1e-9)
            # Channels are independent.
            assert abs(H[k, (k + 1) % 3]) == 0.0


def test_wind_port_is_drag_times_gust_rotated_to_the_heading():
    chi = 0.7
    turb = DrydenTurbulence(params=DrydenParams(heading=chi))
    ctx = turb.CreateDefaultContext()
    turb.SetStationaryState(ctx, np.random.default_rng(3))
    gust = turb.GetOutputPort("gust_velocity").Eval(ctx)
    wind = turb.GetOutputPort("wind").Eval(ctx)
    u, v, w = gust
    k = 0.3729
    np.testing.assert_allclose(wind[:3], 0.0)
    np.testing.assert_allclose(wind[3], k * w, rtol=1e-12)
    np.testing.assert_allclose(wind[4], k * (u * math.cos(chi)
                                             - v * math.sin(chi)), rtol=1e-12)
    np.testing.assert_allclose(wind[5], k * (u * math.sin(chi)
                                             + v * math.cos(chi)), rtol=1e-12)


def test_simulated_gusts_match_the_dryden_variance_and_spectrum():
    # Fast advection (30 m/s) keeps the correlation times short (L_u/V =
    # 1.2 s), so a 1500 s run holds ~600 independent u samples.
    V, T, dt = 30.0, 1500.0, 0.01
    params = DrydenParams(min_advection_speed=V, noise_interval=dt)
    b = DiagramBuilder()
    turb = b.AddSystem(DrydenTurbulence(params=params, seed=11))
    log = b.AddSystem(VectorLogSink(3, dt))
    b.Connect(turb.GetOutputPort("gust_velocity"), log.get_input_port())
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    turb.SetStationaryState(turb.GetMyMutableContextFromRoot(ctx),
                            np.random.default_rng(11))
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme="runge_kutta2", max_step_size=dt,
        use_error_control=False), sim)
    sim.AdvanceTo(T)
    data = log.FindLog(ctx).data()
    s = turb.scales
    for k, (comp, sig, L) in enumerate((("u", s.sigma_u, s.L_u),
                                        ("v", s.sigma_v, s.L_v),
                                        ("w", s.sigma_w, s.L_w))):
        x = data[k]
        phi = lambda w: dryden_psd(w, sigma=sig, L=L, V=V, component=comp)  # noqa
        # Standard error of a variance estimate from a record of length T:
        # var(s^2) ~ (2/T) int R(tau)^2 dtau = (2 pi / T) int_0^inf Phi^2.
        int_phi2 = scipy.integrate.quad(lambda w: phi(w) ** 2, 0, np.inf,
                                        limit=200)[0]
        se = math.sqrt(2 * math.pi / T * int_phi2)
        assert abs(np.var(x) - sig ** 2) < 4 * se, (comp, np.var(x), sig**2)
        # Welch PSD in rad/s (one-sided): Phi(w) = P(f) / (2 pi).
        nper = 4096
        f, P = scipy.signal.welch(x, fs=1 / dt, nperseg=nper)
        w, est = 2 * math.pi * f, P / (2 * math.pi)
        segments = 2 * len(x) // nper - 1
        for lo, hi in ((0.3 * V / L, V / L), (V / L, 3 * V / L),
                       (3 * V / L, 10 * V / L)):
            m = (w >= lo) & (w < hi)
            ratio = np.mean(est[m] / phi(w[m]))
            # Each Welch bin has relative sd ~ 1/sqrt(segments) (Hann, 50 %
            # overlap: ~1.1x that); neighbouring bins are correlated by the
            # window, so count half the bins as independent.
            tol = 4 * 1.1 / math.sqrt(segments * max(1, m.sum() / 2))
            assert abs(ratio - 1) < tol + 0.01, (comp, lo, ratio, tol)


def test_bad_parameters_name_the_field():
    with pytest.raises(ValueError, match="wind_speed_20ft"):
        DrydenParams(wind_speed_20ft=-1.0)
    with pytest.raises(ValueError, match="altitude"):
        DrydenParams(altitude=float("nan"))
    with pytest.raises(ValueError, match="noise_interval"):
        # 0.5 s cannot drive filters with L_w / V = 5 m / 7.4 m/s = 0.68 s.
        DrydenParams(noise_interval=0.5)
    with pytest.raises(ValueError, match="component"):
        dryden_psd(1.0, sigma=1, L=1, V=1, component="x")


def test_a_batch_refuses_samples_whose_turbulence_scales_differ():
    # The Dryden filters of a batch are one system: its samples share the
    # wind speed, altitude and advection (their headings are their own).
    import dataclasses
    from drake_quad.campaigns.landing_loop import landing_loops
    from drake_quad.campaigns.mc_schema import load_montecarlo
    from drake_quad.campaigns.sampling import (
        draw_sample, landing_loop_for, sample_seed)
    from drake_quad.mission.diagram import check_shared
    from drake_quad.mission.resolve import resolve_mission
    from drake_quad.mission.scenario import FaultSection, short_scenario
    from drake_quad.scenario.sections import DrydenSection
    light = short_scenario(faults=FaultSection(turbulence=DrydenSection()))
    strong = short_scenario(faults=FaultSection(
        turbulence=DrydenSection(wind_speed_20ft=15.0)))
    check_shared([resolve_mission(light), resolve_mission(light)])
    with pytest.raises(ValueError, match=r"missions\[1\]\.faults\."
                       r"turbulence .*differs"):
        check_shared([resolve_mission(light), resolve_mission(strong)])
    cfg = load_montecarlo("mc_landing_dryden_light_imu_aided")
    a = landing_loop_for(cfg, draw_sample(cfg, sample_seed(cfg.seed, 0)))
    b = dataclasses.replace(a, sections=dataclasses.replace(
        a.sections, faults=dataclasses.replace(
            a.sections.faults, turbulence=DrydenSection(altitude=3.0))))
    with pytest.raises(ValueError, match=r"loops\[1\]\.sections\.faults\."
                       r"turbulence .*differs"):
        landing_loops([a, b])
