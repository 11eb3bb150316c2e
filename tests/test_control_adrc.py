"""ADRC (Section 4.3): the ESO against closed forms, the total-disturbance
estimate against the plant's own equations, the yaw estimate of 6.4.1, and
the C++ closed loop against the Python one."""

import numpy as np
import pytest
import scipy.linalg
import scipy.signal
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, LinearSystem, LogVectorOutput, Multiplexer, Sine)

from drake_quad.control import (
    AdrcController, AdrcGains, LandingAdrcGains, MakeEsoLinearSystem,
    make_reference, true_total_disturbance)
from drake_quad.control.eso import eso_matrices
from drake_quad.control.benchmarks import (
    MakeAdrcClosedLoop, set_closed_loop_state)
from closed_loop import simulate_fixed_step
from drake_quad.plants import PlantConfig, WindParams, hover_state


@pytest.mark.parametrize("landing", [None, LandingAdrcGains()])
def test_eso_converges_to_an_injected_constant_disturbance(landing):
    # Four double integrators c'' = d_c + v_c with known v_c = sin t and an
    # unknown constant d_c; the ESO (C++ LinearSystem) must estimate d_c,
    # and its error must follow the closed form of its error dynamics.
    d = np.array([0.7, -1.2, 0.3, -9.81])
    A, By, Bv, layout = eso_matrices(AdrcGains(), landing)
    b = DiagramBuilder()
    # Plant states (c, c') per channel; input v (4) + disturbance (4).
    Ap = np.kron(np.eye(4), [[0.0, 1.0], [0.0, 0.0]])
    Bp = np.kron(np.eye(4), [[0.0], [1.0]])
    plant = b.AddSystem(LinearSystem(Ap, np.hstack([Bp, Bp]),
                                     np.kron(np.eye(4), [[1.0, 0.0]]),
                                     np.zeros((4, 8))))
    v = b.AddSystem(Sine(np.ones(4), np.ones(4), np.zeros(4)))
    dist = b.AddSystem(ConstantVectorSource(d))
    mux_p = b.AddSystem(Multiplexer([4, 4]))
    b.Connect(v.get_output_port(0), mux_p.get_input_port(0))
    b.Connect(dist.get_output_port(), mux_p.get_input_port(1))
    b.Connect(mux_p.get_output_port(), plant.get_input_port())
    eso = b.AddSystem(MakeEsoLinearSystem(landing=landing))
    mux_e = b.AddSystem(Multiplexer([4, 4]))
    b.Connect(plant.get_output_port(), mux_e.get_input_port(0))
    b.Connect(v.get_output_port(0), mux_e.get_input_port(1))
    b.Connect(mux_e.get_output_port(), eso.get_input_port())
    log = LogVectorOutput(eso.get_output_port(), b, publish_period=0.01)
    diagram = b.Build()
    ctx = diagram.CreateDefaultContext()
    x_plant0 = np.array([0.1, 0.0, -0.2, 0.3, 0.0, 0.0, 5.0, 0.0])
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x_plant0)
    T = 10.0
    simulate_fixed_step(diagram, ctx, T)
    est = log.FindLog(ctx).data()[:, -1]
    for k, ch in enumerate(("phi", "theta", "psi", "z")):
        assert est[layout.disturbance(ch)] == pytest.approx(d[k], abs=1e-3)
    # Closed form: error e = (true extended state) - estimate obeys
    # e' = A e (+ the fictitious integrator's), from e(0) = (c0, c0', d).
    for k, ch in enumerate(("phi", "theta", "psi", "z")):
        s = layout.start[ch]
        n = 4 if layout.value(ch) != s else 3
        e0 = ([0.0] if n == 4 else []) + [x_plant0[2 * k],
                                          x_plant0[2 * k + 1], d[k]]
        e_T = scipy.linalg.expm(A[s:s + n, s:s + n] * T) @ np.array(e0)
        assert d[k] - est[layout.disturbance(ch)] == pytest.approx(
            e_T[-1], abs=1e-6)


def _run_plant_b(*, wind, T, reference, landing=None, dt=0.002):
    cfg = PlantConfig(model="B", ground_contact=False)
    loop = MakeAdrcClosedLoop(plant_config=cfg, fast=False, period=None,
                              wind=wind, noise=None, reference=reference,
                              landing=landing)
    b = DiagramBuilder()
    b.AddSystem(loop)
    logs = [LogVectorOutput(loop.GetOutputPort(name), b, publish_period=dt)
            for name in ("state", "U_command", "total_disturbance")]
    d = b.Build()
    ctx = d.CreateDefaultContext()
    set_closed_loop_state(loop, ctx, hover_state(5.0))
    simulate_fixed_step(d, ctx, T)
    X, U, F = (log.FindLog(ctx).data().T for log in logs)
    # Uniform grid (lsim needs exactly equal steps).
    return cfg, dt * np.arange(X.shape[0]), X, U, F


def test_total_disturbance_estimate_tracks_the_true_one():
    wind = WindParams()
    ref = make_reference(z=5.0, x=1.0, y=1.0, psi=np.radians(5.0))
    cfg, t, X, U, F_hat = _run_plant_b(wind=wind, T=4.0, reference=ref)
    F_true = np.array([true_total_disturbance(
        X[k], U[k], cfg, wind=wind.value(t[k])) for k in range(t.size)])
    # Linear ESO: F^ = p3/(s^3 + p1 s^2 + p2 s + p3) F exactly, from rest.
    p1, p2, p3 = AdrcGains().eso_gains()
    H = scipy.signal.lti([p3], [1.0, p1, p2, p3])
    for k, ch in enumerate(("phi", "theta", "psi", "z")):
        _, F_filt, _ = scipy.signal.lsim(H, F_true[:, k], t)
        scale = max(1.0, np.max(np.abs(F_true[:, k])))
        assert np.max(np.abs(F_filt - F_hat[:, k])) < 2e-3 * scale, ch
    # ... so the estimate converges to the true disturbance (the altitude's
    # is gravity plus drag, Fig 6.25): within 2 % at the end.
    assert F_hat[-1, 3] == pytest.approx(F_true[-1, 3], rel=0.02)
    assert F_true[-1, 3] == pytest.approx(-9.81, abs=0.5)


def test_yaw_disturbance_estimate_is_about_zero_when_a5_is_zero():
    # Section 6.4.1: Plant B's J-bar has Ixx = Iyy, so a5 = 0; without wind
    # the yaw total disturbance is only drag on psi' (and the CoM term),
    # tiny next to the altitude's (gravity).
    cfg = PlantConfig(model="B")
    assert cfg.quad.Ixx_bar == cfg.quad.Iyy_bar
    ref = make_reference(z=5.0, psi=np.radians(5.0))
    _, t, X, U, F_hat = _run_plant_b(wind=None, T=3.0, reference=ref)
    assert np.max(np.abs(X[:, 5])) > 0.05        # yaw really moved
    assert np.max(np.abs(F_hat[:, 2])) < 0.05    # rad/s^2
    assert abs(F_hat[-1, 2]) < 5e-3
    assert abs(X[-1, 4] - np.radians(5.0)) < np.radians(0.5)


def test_landing_altitude_uses_ground_effect_in_b0():
    from drake_quad.control.adrc_law import input_gains
    from drake_quad.control.model import ControllerModel
    from drake_quad.plants import ground_effect
    cfg = PlantConfig(model="B")
    m = ControllerModel.from_plant_config(cfg)
    x = hover_state(0.25)
    q = cfg.quad
    G = ground_effect(0.25, q.ground_effect_rho, q.rotor_radius,
                      q.ground_effect_max)
    assert G > 1.2
    assert input_gains(x, m, landing=True)[3] == pytest.approx(G / m.m)
    assert input_gains(x, m, landing=False)[3] == pytest.approx(1.0 / m.m)


def test_fast_cxx_closed_loop_matches_the_python_one():
    cfg = PlantConfig(model="B")
    out = {}
    for fast in (False, True):
        d = MakeAdrcClosedLoop(plant_config=cfg, fast=fast, period=None,
                               landing=LandingAdrcGains())
        ctx = d.CreateDefaultContext()
        set_closed_loop_state(d, ctx, hover_state(5.0), seed=7)
        simulate_fixed_step(d, ctx, 1.0)
        out[fast] = (d.GetOutputPort("state").Eval(ctx).copy(),
                     d.GetOutputPort("total_disturbance").Eval(ctx).copy())
    assert np.max(np.abs(out[True][0] - out[False][0])) < 1e-9
    assert np.max(np.abs(out[True][1] - out[False][1])) < 1e-7


def test_fast_discrete_controller_stays_close_to_the_python_discrete_one():
    cfg = PlantConfig(model="B")
    out = {}
    for fast in (False, True):
        d = MakeAdrcClosedLoop(plant_config=cfg, fast=fast, period=0.001,
                               noise=None)
        ctx = d.CreateDefaultContext()
        set_closed_loop_state(d, ctx, hover_state(5.0))
        simulate_fixed_step(d, ctx, 1.0)
        out[fast] = d.GetOutputPort("state").Eval(ctx).copy()
    # Exact ZOH ESO vs continuous ESO on held v: O(period) apart (rates of
    # up to 2.6 rad/s or m/s here; 2e-2 is under 1 %).
    assert np.max(np.abs(out[True] - out[False])) < 2e-2


def test_ports_follow_the_contract():
    for period in (None, 0.002):
        c = AdrcController(plant_config=PlantConfig(model="A"), period=period)
        assert c.GetInputPort("state").size() == 12
        assert c.GetInputPort("reference").size() == 18
        assert c.GetOutputPort("U_command").size() == 4
        assert c.GetOutputPort("estimated_state").size() == 12
        assert c.GetOutputPort("total_disturbance").size() == 6
    with pytest.raises(ValueError, match="landing"):
        AdrcController(landing=AdrcGains())


def _hover_with_backstepping_and_passive_adrc(connect_applied: bool):
    """Backstepping flies Plant B; an ADRC rides along, its command unused,
    with or without the applied U fed to its ESO."""
    from pydrake.systems.analysis import Simulator
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource
    from drake_quad.control import AdrcController, BacksteppingController
    from drake_quad.control.reference import make_reference
    from drake_quad.plants import PlantConfig, QuadrotorPlant, hover_state
    cfg = PlantConfig(model="B")
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(cfg))
    bs = b.AddNamedSystem("bs", BacksteppingController(
        plant_config=cfg, use_position_loop=False, period=0.001))
    adrc = b.AddNamedSystem("adrc", AdrcController(
        plant_config=cfg, use_position_loop=False, period=0.001,
        initial_state=hover_state(5.0)))
    ref = b.AddNamedSystem("ref", ConstantVectorSource(make_reference(z=5.2)))
    b.Connect(plant.get_output_port(0), bs.GetInputPort("state"))
    b.Connect(plant.get_output_port(0), adrc.GetInputPort("state"))
    b.Connect(ref.get_output_port(), bs.GetInputPort("reference"))
    b.Connect(ref.get_output_port(), adrc.GetInputPort("reference"))
    b.Connect(bs.GetOutputPort("U_command"), plant.get_input_port(0))
    if connect_applied:
        b.Connect(bs.GetOutputPort("U_command"),
                  adrc.GetInputPort("U_applied"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(hover_state(5.0))
    sim.AdvanceTo(4.0)
    U_bs = bs.GetOutputPort("U_command").Eval(bs.GetMyContextFromRoot(ctx))
    U_adrc = adrc.GetOutputPort("U_command").Eval(
        adrc.GetMyContextFromRoot(ctx))
    F = adrc.GetOutputPort("total_disturbance").Eval(
        adrc.GetMyContextFromRoot(ctx))
    return U_bs, U_adrc, F


def test_U_applied_keeps_a_passive_adrc_ready_to_take_over():
    # Fed the applied U, the passive ESO estimates the altitude disturbance
    # (about -g at hover) and the ADRC would command what flies the plant.
    U_bs, U_adrc, F = _hover_with_backstepping_and_passive_adrc(True)
    assert F[3] == pytest.approx(-9.81, rel=0.05)
    assert U_adrc[0] == pytest.approx(U_bs[0], rel=0.05)
    # Not fed, its ESO integrates its own (unapplied) commands and drifts.
    U_bs, U_adrc, F = _hover_with_backstepping_and_passive_adrc(False)
    assert abs(U_adrc[0] - U_bs[0]) > 0.2 * U_bs[0]


def _hover_in_constant_wind(position_eso, wind_xy, T):
    """Plant B hovering at 5 m under a constant horizontal wind acceleration;
    (final state, final total_disturbance output)."""
    from pydrake.systems.analysis import Simulator

    from closed_loop import hover_loop
    cfg = PlantConfig(model="B", payload_attached=False)
    b, plant, _, ctrl = hover_loop(AdrcController(
        plant_config=cfg, gains=AdrcGains(), landing=LandingAdrcGains(),
        position_eso=position_eso, period=0.01), z=5.0, cfg=cfg)
    wind = b.AddSystem(ConstantVectorSource(
        np.array([0.0, 0.0, 0.0, 0.0, *wind_xy])))
    b.Connect(wind.get_output_port(), plant.GetInputPort("wind"))
    diagram = b.Build()
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    x0 = hover_state(5.0)
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    ctrl.SetInitialEstimate(ctx, x0, [0.0, 0.0, 0.0, -9.81])
    sim.AdvanceTo(T)
    x = plant.GetMyContextFromRoot(ctx).get_continuous_state_vector() \
        .CopyToVector()
    d = ctrl.GetOutputPort("total_disturbance").Eval(
        ctrl.GetMyContextFromRoot(ctx))
    return x, d


def test_position_esos_remove_the_pd_offset_of_a_constant_wind():
    from drake_quad.control import PositionEsoGains
    w = (0.5, -0.3)  # [m/s^2]
    g = AdrcGains()
    # Thesis PD position loop: offset w / k1 (Eq 4.45 at rest, no drag once
    # the vehicle has stopped).
    x, d = _hover_in_constant_wind(None, w, 20.0)
    assert x[8] == pytest.approx(w[0] / g.k1_x, rel=0.03)
    assert x[10] == pytest.approx(w[1] / g.k1_y, rel=0.03)
    assert d[4] == 0.0 and d[5] == 0.0
    # With the ESOs: the estimate converges to the wind, the offset vanishes.
    x, d = _hover_in_constant_wind(PositionEsoGains(bandwidth=8.0), w, 12.0)
    assert abs(x[8]) < 0.01 * w[0] / g.k1_x
    assert abs(x[10]) < 0.01 * abs(w[1]) / g.k1_y
    assert d[4] == pytest.approx(w[0], rel=0.01)
    assert d[5] == pytest.approx(w[1], rel=0.01)


def test_position_eso_gains_and_variants_validate():
    from drake_quad.control import PositionEsoGains
    from drake_quad.control.gains import landing_controller_gains
    p1, p2, p3 = PositionEsoGains(bandwidth=2.0).eso_gains()
    # Triple pole at -w.
    assert np.allclose(np.roots([1.0, p1, p2, p3]), -2.0, atol=1e-4)
    with pytest.raises(ValueError, match="bandwidth"):
        PositionEsoGains(bandwidth=-1.0)
    with pytest.raises(ValueError, match="landing_controller.*allowed"):
        landing_controller_gains("fast")
    lc = landing_controller_gains("gust_rejecting")
    # Critically damped roll/pitch at 10 rad/s.
    for ch in ("phi", "theta"):
        k1, k2 = lc.gains.pd_gains(ch)
        assert np.allclose(np.roots([1.0, k2, k1]), -10.0)
    assert lc.altitude_imu is None
    thesis = landing_controller_gains("thesis")
    assert (thesis.gains, thesis.position_eso) == (AdrcGains(), None)
    imu = landing_controller_gains("imu_aided")
    assert imu.position_eso == lc.position_eso
    for ch in ("phi", "theta", "psi", "z"):
        assert imu.gains.pd_gains(ch) == lc.gains.pd_gains(ch)
    # The position loop critically damped at 5 rad/s (Eq 4.45).
    for ch in ("x", "y"):
        k1, k2 = imu.gains.pd_gains(ch)
        assert np.allclose(np.roots([1.0, k2, k1]), -5.0)
    assert imu.altitude_imu is not None
    with pytest.raises(ValueError, match="position_eso"):
        AdrcController(position_eso=AdrcGains())


@pytest.mark.parametrize("applied", [True, False])
def test_the_sampled_adrc_converts_to_autodiff_and_symbolic(applied):
    # After a tick the held law (U_applied connected: the lazy flag is 1,
    # the law of the sampled inputs; else the U held in the state) is what
    # the float system outputs, in AutoDiffXd and in Expression.
    cfg = PlantConfig(model="B", payload_attached=False)
    ctrl = AdrcController(plant_config=cfg, gains=AdrcGains(),
                          landing=LandingAdrcGains(), period=0.01)
    inputs = {"state": hover_state(5.0) + 0.01 * np.arange(12),
              "reference": make_reference(z=5.2, x=0.1),
              "U_applied": np.array([9.0, 0.01, -0.02, 0.0])}
    if not applied:
        del inputs["U_applied"]
    ctx = ctrl.CreateDefaultContext()
    for name, v in inputs.items():
        ctrl.GetInputPort(name).FixValue(ctx, v)
    ctx.SetDiscreteState(ctrl.EvalUniquePeriodicDiscreteUpdate(ctx))
    assert ctx.get_discrete_state_vector().CopyToVector()[-1] == float(applied)
    ports = ("U_command", "attitude_setpoint")
    want = {p: ctrl.GetOutputPort(p).Eval(ctx) for p in ports}
    for system in (ctrl.ToAutoDiffXd(), ctrl.ToSymbolic()):
        c = system.CreateDefaultContext()
        c.SetTimeStateAndParametersFrom(ctx)
        for name, v in inputs.items():
            system.GetInputPort(name).FixValue(c, v.astype(object))
        for p in ports:
            got = [float(e.value()) if hasattr(e, "value") else e.Evaluate()
                   for e in system.GetOutputPort(p).Eval(c)]
            np.testing.assert_allclose(got, want[p], rtol=0, atol=1e-12)
