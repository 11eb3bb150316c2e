"""Backstepping (Section 4.2, z-up): linearised poles, Lyapunov decrease,
exactness of the Plant B inversion, the position loop's signs."""

import dataclasses

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, Linearize, LogVectorOutput)

from drake_quad.control import (
    BacksteppingController, BacksteppingGains, make_reference)
from drake_quad.control.backstepping import lyapunov
from closed_loop import simulate_fixed_step
from drake_quad.plants import (
    PlantConfig, QuadrotorParams, QuadrotorPlant, SinusoidalWind, hover_state,
    quadrotor_dynamics)

G = BacksteppingGains()


def _loop(cfg, ref, *, period=None, use_position_loop=True, wind=False):
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(cfg))
    ctl = b.AddNamedSystem("backstepping", BacksteppingController(
        plant_config=cfg, period=period, use_position_loop=use_position_loop))
    src = b.AddNamedSystem("reference", ConstantVectorSource(ref))
    b.Connect(plant.get_output_port(), ctl.GetInputPort("state"))
    b.Connect(src.get_output_port(), ctl.GetInputPort("reference"))
    b.Connect(ctl.GetOutputPort("U_command"), plant.GetInputPort("U"))
    if wind:
        w = b.AddNamedSystem("wind", SinusoidalWind())
        b.Connect(w.get_output_port(), plant.GetInputPort("wind"))
        b.Connect(w.get_output_port(), ctl.GetInputPort("wind"))
    log = LogVectorOutput(plant.get_output_port(), b, publish_period=0.001)
    return b.Build(), plant, ctl, log


def _pair(pa, pb):
    return np.roots([1.0, pa + pb, pa * pb + 1.0])


def _cascade(pa, pb, kp, kd):
    # Attitude loop (e'' design) under the position loop, linearised at
    # hover: s^2 (s^2 + (pa+pb) s + c) + c (kd s + kp) = 0, c = pa pb + 1.
    c = pa * pb + 1.0
    return np.roots([1.0, pa + pb, c, c * kd, c * kp])


def _poles(cfg, *, use_position_loop):
    d, *_ = _loop(cfg, make_reference(z=5.0), use_position_loop=use_position_loop)
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(hover_state(5.0))
    lin = Linearize(d, ctx, equilibrium_check_tolerance=1e-8)
    return np.sort_complex(np.linalg.eigvals(lin.A()))


def _assert_same_poles(a, b):
    a, b = np.sort_complex(a), np.sort_complex(np.asarray(b, complex))
    assert a.shape == b.shape
    for p in b:  # match each design pole to the nearest closed-loop pole
        assert np.min(np.abs(a - p)) < 1e-6 * max(1.0, abs(p)), (p, a)


def test_plant_a_linearised_poles_equal_the_design_poles():
    cfg = PlantConfig(model="A", ground_contact=False)
    design = np.concatenate([
        _pair(G.p5, G.p6), _pair(G.p7, G.p8),
        _cascade(G.p3, G.p4, G.kpx, G.kdx),     # x through pitch
        _cascade(G.p1, G.p2, G.kpy, G.kdy)])    # y through roll
    _assert_same_poles(_poles(cfg, use_position_loop=True), design)


def test_plant_b_linearised_attitude_altitude_poles_are_the_design_poles():
    # Eq 4.59-4.62 invert the full coupled model; x, y (position loop off)
    # keep their drag poles 0 and -kt.
    cfg = PlantConfig(model="B", ground_contact=False)
    kt = cfg.quad.drag_translation
    design = np.concatenate([
        _pair(G.p1, G.p2), _pair(G.p3, G.p4), _pair(G.p5, G.p6),
        _pair(G.p7, G.p8), [0.0, -kt, 0.0, -kt]])
    _assert_same_poles(_poles(cfg, use_position_loop=False), design)


def test_plant_b_law_gives_the_design_accelerations_exactly():
    # The plant's own equations at the controller's U must produce each
    # channel's designed acceleration c_r'' + pa e_a' + e_a - pb e_b.
    quad = dataclasses.replace(QuadrotorParams(), rotor_inertia=0.0)
    cfg = PlantConfig(model="B", quad=quad, ground_contact=False)
    ctl = BacksteppingController(plant_config=cfg, period=None,
                                 use_position_loop=False)
    ctx = ctl.CreateDefaultContext()
    rng = np.random.default_rng(0)
    p = cfg.parameter_vector().tolist()
    for _ in range(20):
        x = rng.normal(scale=0.2, size=12)
        x[6] = rng.uniform(0.3, 6.0)
        ref = rng.normal(scale=0.2, size=18)
        wind = rng.normal(scale=0.3, size=6)
        ctl.GetInputPort("state").FixValue(ctx, x)
        ctl.GetInputPort("reference").FixValue(ctx, ref)
        ctl.GetInputPort("wind").FixValue(ctx, wind)
        U = ctl.GetOutputPort("U_command").Eval(ctx)
        xdot = quadrotor_dynamics(x.tolist(), U.tolist(), p, model_b=True,
                                  ground_contact=False, Omega_r=0.0,
                                  wind=wind.tolist(), payload=1.0)
        for i, j, (pa, pb) in ((0, 0, (G.p1, G.p2)), (2, 3, (G.p3, G.p4)),
                               (4, 6, (G.p5, G.p6)), (6, 9, (G.p7, G.p8))):
            e_a, de_a = ref[j] - x[i], ref[j + 1] - x[i + 1]
            e_b = x[i + 1] - ref[j + 1] - pa * e_a
            want = ref[j + 2] + pa * de_a + e_a - pb * e_b
            assert xdot[i + 1] == pytest.approx(want, abs=1e-9)


def test_lyapunov_function_decreases_along_a_simulation():
    quad = dataclasses.replace(QuadrotorParams(), rotor_inertia=0.0)
    cfg = PlantConfig(model="B", quad=quad, ground_contact=False)
    d5 = np.radians(5.0)
    ref = make_reference(z=5.0, phi=d5, theta=d5, psi=d5)
    d, plant, ctl, log = _loop(cfg, ref, use_position_loop=False, wind=True)
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(hover_state(4.0))
    simulate_fixed_step(d, ctx, 3.0)
    data = log.FindLog(ctx)
    t, X = data.sample_times(), data.data()
    V, W = np.array([lyapunov(X[:, k], ref, G) for k in range(t.size)]).T
    assert V[0] > 0.4
    assert np.all(np.diff(V) < 0.0)                 # strictly decreasing
    dV = np.gradient(V, t)
    # V' = -W (Eq 4.22, 4.36): the design holds exactly on Plant B.
    assert np.allclose(dV[5:-5], -W[5:-5], rtol=2e-3, atol=1e-9)
    assert V[-1] < 1e-3 * V[0]


@pytest.mark.parametrize("period", [None, 0.001])
def test_position_loop_reaches_x_y_with_bounded_tilt(period):
    cfg = PlantConfig(model="A", ground_contact=False)
    d, plant, ctl, log = _loop(cfg, make_reference(z=5.0, x=1.0, y=-1.0),
                               period=period)
    ctx = d.CreateDefaultContext()
    ctx.SetContinuousState(hover_state(5.0))
    simulate_fixed_step(d, ctx, 5.0)
    X = log.FindLog(ctx).data()
    assert np.max(np.abs(X[[0, 2]])) <= np.radians(20.0) + 1e-3
    # +x needs positive pitch, -y positive roll (z-up convention).
    assert np.max(X[2]) > 0.05 and np.max(X[0]) > 0.05
    assert abs(X[8, -1] - 1.0) < 0.1 and abs(X[10, -1] + 1.0) < 0.1
    assert abs(X[6, -1] - 5.0) < 0.01


def test_bad_period_is_rejected():
    with pytest.raises(ValueError, match="period"):
        BacksteppingController(period=-1.0)


def test_payload_port_tells_backstepping_the_mass():
    """Told the capsule is gone (payload_attached = 0), the Plant B law
    hovers 1.8 kg; disconnected, it keeps the 2.0 kg it was built with."""
    from drake_quad.control.backstepping import BacksteppingController
    from drake_quad.control.reference import make_reference
    from drake_quad.plants import PlantConfig, ground_effect, hover_state
    cfg = PlantConfig(model="B", payload_attached=True)
    ctrl = BacksteppingController(plant_config=cfg, period=None,
                                  use_position_loop=False)
    context = ctrl.CreateDefaultContext()
    ctrl.GetInputPort("state").FixValue(context, hover_state(5.0))
    ctrl.GetInputPort("reference").FixValue(context, make_reference(z=5.0))
    G = ground_effect(5.0, 8.6, 0.1905, 2.0)
    U_built = ctrl.GetOutputPort("U_command").Eval(context)[0]
    assert U_built == pytest.approx(2.0 * 9.81 / G, rel=1e-9)
    ctrl.GetInputPort("payload_attached").FixValue(context, [0.0])
    assert ctrl.GetOutputPort("U_command").Eval(context)[0] == \
        pytest.approx(1.8 * 9.81 / G, rel=1e-9)
