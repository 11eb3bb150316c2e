"""The IMU accelerometer (plants.imu) and the accelerometer-aided altitude
observer of the imu_aided landing controller: the sensor against closed-form
kinematics and its declared statistics, the observer's error polynomial, its
bias and disturbance estimates in closed loop, and touchdown speeds against
the position-only observer under the same noise and turbulence."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    LogVectorOutput, TrajectorySource, ZeroOrderHold)
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.control import AdrcController, AdrcGains, LandingAdrcGains
from drake_quad.control.eso import eso_matrices
from drake_quad.control.gains import ImuAltitudeGains
from drake_quad.plants import PlantConfig, hover_state
from drake_quad.plants.imu import Accelerometer, ImuParams

DT = 0.01


def _sampled_imu(params, state_traj, T, seed=1):
    """IMU readings as a discrete consumer at the IMU's period sees them
    (a ZeroOrderHold sampling at the same ticks): (times, readings)."""
    b = DiagramBuilder()
    src = b.AddSystem(TrajectorySource(state_traj))
    imu = b.AddSystem(Accelerometer(params=params, seed=seed))
    zoh = b.AddSystem(ZeroOrderHold(params.period, 3))
    b.Connect(src.get_output_port(), imu.GetInputPort("state"))
    b.Connect(imu.GetOutputPort("acceleration"), zoh.get_input_port())
    log = LogVectorOutput(zoh.get_output_port(), b, params.period)
    d = b.Build()
    sim = Simulator(d)
    sim.AdvanceTo(T)
    lg = log.FindLog(sim.get_context())
    return lg.sample_times(), lg.data()


def _state_trajectory(T, z_acc=1.3, wx=2.0):
    """x' = sin(wx t), z' = z_acc t + 0.2 (cubic Hermite, dense knots)."""
    t = np.arange(0.0, T + 1e-9, DT / 4)
    X = np.zeros((12, t.size))
    dX = np.zeros((12, t.size))
    X[9], dX[9] = np.sin(wx * t), wx * np.cos(wx * t)
    X[7], dX[7] = z_acc * t + 0.2, z_acc
    return PiecewisePolynomial.CubicHermite(t, X, dX)


def test_accelerometer_reports_the_mean_acceleration_over_each_tick():
    bias = (0.05, -0.02, 0.15)
    t, a = _sampled_imu(ImuParams(sigma=(0.0,) * 3, bias=bias, period=DT),
                        _state_trajectory(1.0), 1.0)
    # The ZOH samples at tick t_j what a discrete controller updating then
    # reads: (v(t_j) - v(t_{j-1})) / dt + b. The logger publishes at t_k
    # before that tick's discrete updates, so it shows the sample of
    # t_j = t_{k-1}. (The first tick reads b: no motion history yet.)
    k = t > 2.5 * DT
    tk = np.round(t[k] / DT) * DT - DT
    mean_ax = (np.sin(2.0 * tk) - np.sin(2.0 * (tk - DT))) / DT
    assert np.allclose(a[0, k], mean_ax + bias[0], atol=1e-6)
    assert np.allclose(a[1, k], bias[1], atol=1e-9)
    assert np.allclose(a[2, k], 1.3 + bias[2], atol=1e-6)


def test_accelerometer_noise_is_seeded_with_the_declared_sigma():
    params = ImuParams(sigma=(0.2, 0.3, 0.5), bias=(0.0,) * 3, period=DT)
    traj = PiecewisePolynomial(np.zeros((12, 1)))
    t, a = _sampled_imu(params, traj, 30.0, seed=7)
    # 3000 white samples: the sample std is within 4 % (about 3 sigma).
    assert np.allclose(a.std(axis=1), params.sigma, rtol=0.04)
    assert np.allclose(a.mean(axis=1), 0.0, atol=4 * 0.5 / np.sqrt(3000))
    # Samples are white: the lag-1 correlation is about zero.
    r1 = [np.corrcoef(a[i, 1:], a[i, :-1])[0, 1] for i in range(3)]
    assert np.all(np.abs(r1) < 0.06)
    _, again = _sampled_imu(params, traj, 30.0, seed=7)
    _, other = _sampled_imu(params, traj, 30.0, seed=8)
    assert np.array_equal(a, again) and not np.allclose(a, other)


def test_imu_params_validate_with_the_field_named():
    with pytest.raises(ValueError, match=r"ImuParams.sigma\[2\]"):
        ImuParams(sigma=(0.1, 0.1, -1.0))
    with pytest.raises(ValueError, match=r"^ImuParams\.bias has 2 entries; "
                       r"need 3 \(x, y, z\)$"):
        ImuParams(bias=(0.0, 0.0))
    with pytest.raises(ValueError, match="ImuAltitudeGains.bandwidth"):
        ImuAltitudeGains(bandwidth=0.0)
    with pytest.raises(ValueError, match="altitude_imu needs landing"):
        AdrcController(altitude_imu=ImuAltitudeGains(), period=0.01)
    with pytest.raises(ValueError, match="sampled"):
        AdrcController(landing=LandingAdrcGains(),
                       altitude_imu=ImuAltitudeGains(), period=None)


def test_imu_observer_error_polynomial_has_the_design_poles():
    g = ImuAltitudeGains(bandwidth=2.0, disturbance_bandwidth=15.0)
    A, By, Bv, layout = eso_matrices(AdrcGains(), LandingAdrcGains(), None, g)
    s = layout.start["z"]
    poles = np.sort_complex(np.linalg.eigvals(A[s:s + 4, s:s + 4]))
    # Triple pole at -2 (complementary filter on z^, w^, b^) and the
    # disturbance low-pass at -15.
    assert poles[0].real == pytest.approx(-15.0, abs=1e-9)
    assert np.allclose(poles[1:], -2.0, atol=1e-4)
    # The filter sees z and a_m, the low-pass d_m; v does not enter.
    assert layout.measurement_size() == 6
    assert not np.any(Bv[s:s + 4])


def _hover_with_imu(mass_factor, bias_z, T):
    """Plant B (mass scaled) hovering at 1 m under the imu_aided altitude
    observer with a biased accelerometer; no noise. Returns (true state,
    observer states (z^, w^, b^, F^), reference height)."""
    from closed_loop import hover_loop
    from drake_quad.campaigns.montecarlo import perturbed_parameters
    b, plant, mixer, ctrl = hover_loop(AdrcController(
        plant_config=PlantConfig(model="B", payload_attached=False),
        gains=AdrcGains(), landing=LandingAdrcGains(),
        altitude_imu=ImuAltitudeGains(), period=DT), z=1.0)
    imu = b.AddSystem(Accelerometer(params=ImuParams(
        sigma=(0.0,) * 3, bias=(0.0, 0.0, bias_z), period=DT)))
    b.Connect(plant.GetOutputPort("state"), imu.GetInputPort("state"))
    b.Connect(imu.GetOutputPort("acceleration"),
              ctrl.GetInputPort("acceleration"))
    b.Connect(mixer.GetOutputPort("U"), ctrl.GetInputPort("U_applied"))
    d = b.Build()
    sim = Simulator(d)
    ctx = sim.get_mutable_context()
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    pctx.get_mutable_numeric_parameter(0).SetFromVector(perturbed_parameters(
        plant, dict(mass_factor=mass_factor, inertia_factor_x=1.0,
                    inertia_factor_y=1.0, inertia_factor_z=1.0)))
    x0 = hover_state(1.0)
    pctx.SetContinuousState(x0)
    ctrl.SetInitialEstimate(ctx, x0, [0.0, 0.0, 0.0, -9.81])
    sim.AdvanceTo(T)
    x = pctx.get_continuous_state_vector().CopyToVector()
    v = ctrl.GetMyContextFromRoot(ctx).get_discrete_state(0).CopyToVector()
    s = ctrl.layout.start["z"]
    return x, v[s:s + 4], 1.0


def test_imu_observer_finds_the_bias_and_the_mass_error_in_closed_loop():
    x, (zh, wh, bh, Fh), zr = _hover_with_imu(1.1, 0.15, 25.0)
    # Bias estimated; altitude estimate and vehicle unbiased (a biased
    # accelerometer without the b^ state would leave z^ off by b / l2).
    assert bh == pytest.approx(0.15, rel=0.03)
    assert zh == pytest.approx(x[6], abs=2e-3)
    assert x[6] == pytest.approx(zr, abs=2e-3)
    assert abs(wh) < 1e-3 and abs(x[7]) < 1e-3
    # F^ is the total disturbance of z'' = F + U1 cos cos / m_nominal at
    # rest: -g times the true/nominal mass ratio of the hover thrust.
    m = PlantConfig(model="B", payload_attached=False).mass(False)
    from drake_quad.plants.quadrotor import ground_effect
    q = PlantConfig().quad
    G = ground_effect(x[6], q.ground_effect_rho, q.rotor_radius,
                      q.ground_effect_max)
    U1 = 1.1 * m * 9.81 / G
    assert Fh == pytest.approx(-U1 / m, rel=0.01)


def test_imu_aided_landings_touch_down_slower_than_position_only():
    # Same six light-Dryden retrievals (sigma_z = 0.14 m, mass +-10 %):
    # the position-only observer (gust_rejecting) against the imu_aided one.
    import drake_quad.campaigns.montecarlo as mc
    from drake_quad.campaigns.mc_schema import with_scenario
    cfg0 = mc.load_montecarlo("mc_landing_dryden_light_imu_aided")
    speeds = {}
    for name in ("gust_rejecting", "imu_aided"):
        cfg = with_scenario(cfg0, landing_controller=name)
        rows = [mc.run_landing_sample(cfg, mc.draw_sample(
            cfg, mc.sample_seed(cfg.seed, i))) for i in range(6)]
        assert all(r["outcome"] == "success" for r in rows)
        speeds[name] = np.array([r["touchdown_speed"] for r in rows])
    assert speeds["imu_aided"].max() < 0.2
    assert np.median(speeds["imu_aided"]) < 0.5 * np.median(
        speeds["gust_rejecting"])
