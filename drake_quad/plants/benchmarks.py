"""Benchmark rows of the plants: derivative cost per call and the
20 s closed-loop real-time factor of Plant B under an LQR, beside Drake's C++
QuadrotorPlant + StabilizingLQRController with the same integrator."""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.controllers import LinearQuadraticRegulator
from pydrake.systems.framework import DiagramBuilder

from drake_quad.plants.quadrotor import (
    PlantConfig, QuadrotorPlant, ground_effect, hover_state)

# The integrator every closed-loop row uses: fixed-step RK3 at 1 ms (the
# thesis's Simulink runs are fixed-step too).
FIXED_STEP = SimulatorConfig(integration_scheme="runge_kutta3",
                             max_step_size=1e-3, use_error_control=False,
                             target_realtime_rate=0.0)
ERROR_CONTROLLED = SimulatorConfig(integration_scheme="runge_kutta3",
                                   max_step_size=0.1, accuracy=1e-4,
                                   use_error_control=True)


def derivative_cost_us(model: str, n: int = 20000) -> float:
    """[us] one float CalcTimeDerivatives of Plant A or B (inputs fixed)."""
    cfg = PlantConfig(model=model)
    plant = QuadrotorPlant(cfg)
    context = plant.CreateDefaultContext()
    x = hover_state(3.0)
    x[[0, 1, 3, 9]] = 0.1, 0.2, -0.1, 0.5
    context.SetContinuousState(x)
    plant.get_input_port(0).FixValue(context, [cfg.hover_thrust(), 0.1, 0, 0])
    derivatives = plant.AllocateTimeDerivatives()
    for _ in range(200):
        plant.CalcTimeDerivatives(context, derivatives)
    t0 = time.perf_counter()
    for _ in range(n):
        plant.CalcTimeDerivatives(context, derivatives)
    return (time.perf_counter() - t0) / n * 1e6


def _lqr_plant_b_diagram():
    cfg = PlantConfig(model="B")
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", QuadrotorPlant(cfg))
    q = cfg.quad
    z = 5.0
    G = ground_effect(z, q.ground_effect_rho, q.rotor_radius,
                      q.ground_effect_max)
    context = plant.CreateDefaultContext()
    context.SetContinuousState(hover_state(z))
    plant.get_input_port(0).FixValue(context, [cfg.hover_thrust() / G, 0, 0, 0])
    plant.get_input_port(1).FixValue(context, [0.0])
    Q = np.diag([10, 1] * 6)
    R = np.eye(4)
    lqr = builder.AddNamedSystem("lqr", LinearQuadraticRegulator(
        plant, context, Q, R,
        input_port_index=plant.get_input_port(0).get_index()))
    builder.Connect(plant.get_output_port(0), lqr.get_input_port(0))
    builder.Connect(lqr.get_output_port(0), plant.get_input_port(0))
    x0 = hover_state(z)
    x0[[6, 8, 10]] = z - 1.0, 1.0, -1.0
    return builder.Build(), x0


def _cpp_quadrotor_lqr_diagram():
    from pydrake.examples import QuadrotorPlant as CppQuadrotorPlant
    from pydrake.examples import StabilizingLQRController
    builder = DiagramBuilder()
    plant = builder.AddNamedSystem("plant", CppQuadrotorPlant())
    lqr = builder.AddNamedSystem("lqr", StabilizingLQRController(
        plant, [0.0, 0.0, 5.0]))
    builder.Connect(plant.get_output_port(0), lqr.get_input_port(0))
    builder.Connect(lqr.get_output_port(0), plant.get_input_port(0))
    x0 = np.zeros(12)
    x0[:3] = 1.0, -1.0, 4.0
    return builder.Build(), x0


def realtime_factor(diagram, x0, config: SimulatorConfig,
                    duration: float = 20.0, check=None) -> float:
    """Simulated seconds per wall-clock second for ``duration`` seconds."""
    simulator = Simulator(diagram)
    ApplySimulatorConfig(config, simulator)
    context = simulator.get_mutable_context()
    context.SetContinuousState(x0)
    simulator.Initialize()
    t0 = time.perf_counter()
    simulator.AdvanceTo(duration)
    wall = time.perf_counter() - t0
    if check is not None:
        check(context)
    return duration / wall


def _check_plant_b_converged(context):
    x = context.get_continuous_state_vector().CopyToVector()
    err = np.abs(x[[6, 8, 10]] - [5.0, 0.0, 0.0]).max()
    if err > 0.05:
        raise RuntimeError(f"bench: Plant B + LQR did not settle (err {err})")


def bench_rows(quick: bool) -> list[dict]:
    duration = 5.0 if quick else 20.0
    rows = []
    for model in ("A", "B"):
        rows.append(dict(
            name=f"plant {model}: float derivative cost",
            value=derivative_cost_us(model, 2000 if quick else 20000),
            unit="us/call", target=None,
            note="CalcTimeDerivatives, inputs fixed"))
    for label, cfg in (("RK3 fixed 1 ms", FIXED_STEP),
                       ("RK3 error-controlled 1e-4", ERROR_CONTROLLED)):
        d_py, x_py = _lqr_plant_b_diagram()
        rtf_py = realtime_factor(d_py, x_py, cfg, duration,
                                 check=_check_plant_b_converged if not quick
                                 else None)
        d_cpp, x_cpp = _cpp_quadrotor_lqr_diagram()
        rtf_cpp = realtime_factor(d_cpp, x_cpp, cfg, duration)
        rows.append(dict(
            name=f"Plant B + LQR, {duration:g} s, {label}",
            value=rtf_py, unit="x real time", target=None,
            note="Python TemplateSystem plant, C++ LQR (AffineSystem)"))
        rows.append(dict(
            name=f"C++ QuadrotorPlant + StabilizingLQRController, {label}",
            value=rtf_cpp, unit="x real time", target=None,
            note="pydrake.examples, same integrator"))
        rows.append(dict(
            name=f"ratio Plant B / C++ quadrotor, {label}",
            value=rtf_py / rtf_cpp, unit="-", target=None,
            note="same run, same integrator settings"))
    return rows
