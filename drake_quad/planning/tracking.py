"""Playing an optimised trajectory through the plant (thesis Section 6.5).

- open loop: ``TrajectorySource(u*)`` -> plant (feedforward only);
- closed loop ``lqr``: u = u*(t) - K(t) (x - x*(t)), the time-varying LQR of
  the linearisation along the trajectory (Drake's
  ``MakeFiniteHorizonLinearQuadraticRegulator``, a C++ system);
- closed loop ``backstepping`` (Plant A only): the project's backstepping
  controller (drake_quad.control) fed the trajectory as its 18-entry
  reference (values, rates and accelerations of the optimised states).
  Its position loop (Eq 4.44-4.45) bounds roll and pitch each to
  ``max_tilt`` (20 deg by default, Section 4.2.4); a plan made with a
  larger bound needs more (``trajopt_full``: 45 deg per axis, beyond 20
  deg for 38 % of the manoeuvre), so the loop saturates and falls behind
  (rms 3.74 m). The tracking diagram gives the position loop the plan's
  own bound, the problem's ``max_tilt`` (docs/online_planner.md: rms
  0.31 m on ``trajopt_full``).

Metrics (:func:`simulate_tracking`): RMS and maximum tracking error of the
position (Plant A, [m]) or the channel coordinate, the final error, and the
control effort, the integral of u'u dt.
"""

from __future__ import annotations

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import (
    FiniteHorizonLinearQuadraticRegulatorOptions,
    MakeFiniteHorizonLinearQuadraticRegulator)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.planning.dynamics import ChannelPlant, MakeSymbolicPlantA
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant

MODES = ("open_loop", "lqr", "backstepping")


def _plant_and_model(result, config):
    if result.problem.model == "plant_a":
        return QuadrotorPlant(config), MakeSymbolicPlantA(config)
    plant = ChannelPlant(result.problem.model, config)
    return plant, plant


def _reference_trajectory(result):
    """The 18-entry controller reference along the optimised states."""
    xs = result.state_trajectory
    dxs = xs.derivative(1)
    t = np.linspace(xs.start_time(), xs.end_time(),
                    4 * len(result.knot_times))
    rows = []
    for ti in t:
        x, dx = xs.value(ti).ravel(), dxs.value(ti).ravel()
        ref = []
        for i in (0, 2, 4, 6, 8, 10):  # phi, theta, psi, z, x, y
            ref += [x[i], x[i + 1], dx[i + 1]]
        rows.append(ref)
    return PiecewisePolynomial.FirstOrderHold(t, np.array(rows).T)


def MakeTrackingDiagram(result, *, mode: str = "lqr",
                        config: PlantConfig | None = None):
    """Diagram: trajectory -> (controller) -> plant, with loggers.

    Returns (diagram, state_logger, input_logger). Subsystems are named
    ``plant``, ``feedforward``, ``controller`` (closed loop only).
    """
    if mode not in MODES:
        raise ValueError(f"mode = {mode!r}; allowed values: {list(MODES)}")
    if mode == "backstepping" and result.problem.model != "plant_a":
        raise ValueError("mode = 'backstepping' needs model = 'plant_a'")
    config = (PlantConfig(model="A", ground_contact=False)
              if config is None else config)
    builder = DiagramBuilder()
    plant_sys, model = _plant_and_model(result, config)
    plant = builder.AddNamedSystem("plant", plant_sys)
    u_src = builder.AddNamedSystem(
        "feedforward", TrajectorySource(result.input_trajectory))
    if mode == "open_loop":
        u_port = u_src.get_output_port()
    elif mode == "lqr":
        n, _m = result.problem.num_states, result.problem.num_inputs
        opts = FiniteHorizonLinearQuadraticRegulatorOptions()
        opts.x0 = result.state_trajectory
        opts.u0 = result.input_trajectory
        if n == 12:
            Q = np.diag([10, 1, 10, 1, 10, 1, 100, 10, 100, 10, 100, 10.0])
            R = np.diag([0.1, 1.0, 1.0, 10.0])
        else:
            Q, R = np.diag([100.0, 10.0]), np.eye(1) * 0.01
        opts.Qf = Q
        ctrl = builder.AddNamedSystem(
            "controller", MakeFiniteHorizonLinearQuadraticRegulator(
                model, model.CreateDefaultContext(),
                t0=result.knot_times[0], tf=result.knot_times[-1],
                Q=Q, R=R, options=opts))
        builder.Connect(plant.get_output_port(), ctrl.get_input_port())
        u_port = ctrl.get_output_port()
    else:
        import dataclasses
        from drake_quad.control.backstepping import BacksteppingController
        from drake_quad.control.gains import BacksteppingGains
        gains = BacksteppingGains()
        gains = dataclasses.replace(gains, max_tilt=max(
            gains.max_tilt, result.problem.max_tilt))
        ctrl = builder.AddNamedSystem("controller", BacksteppingController(
            plant_config=config, gains=gains, period=None))
        ref = builder.AddNamedSystem(
            "reference", TrajectorySource(_reference_trajectory(result)))
        builder.Connect(plant.get_output_port(),
                        ctrl.GetInputPort("state"))
        builder.Connect(ref.get_output_port(),
                        ctrl.GetInputPort("reference"))
        u_port = ctrl.GetOutputPort("U_command")
    builder.Connect(u_port, plant.get_input_port(0))
    x_log = LogVectorOutput(plant.get_output_port(), builder, 0.01)
    u_log = LogVectorOutput(u_port, builder, 0.01)
    x_log.set_name("state_logger")
    u_log.set_name("input_logger")
    return builder.Build(), x_log, u_log


def simulate_tracking(result, *, mode: str = "lqr",
                      config: PlantConfig | None = None,
                      initial_state=None) -> dict:
    """Simulates :func:`MakeTrackingDiagram` over the trajectory's duration.

    ``initial_state`` None: the trajectory's own start. Returns a dict with
    times, states, inputs and the metrics rms_error, max_error, final_error
    (position [m] for Plant A, the channel coordinate otherwise) and
    control_effort (integral of u'u dt).
    """
    diagram, x_log, u_log = MakeTrackingDiagram(result, mode=mode,
                                                config=config)
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant = diagram.GetSubsystemByName("plant")
    x0 = (result.knot_states[:, 0] if initial_state is None
          else np.asarray(initial_state, float))
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    sim.get_mutable_integrator().set_target_accuracy(1e-6)
    sim.AdvanceTo(result.final_time)
    xl, ul = x_log.FindLog(ctx), u_log.FindLog(ctx)
    t, X, U = xl.sample_times(), xl.data(), ul.data()
    X_ref = np.column_stack([result.state_trajectory.value(ti).ravel()
                             for ti in t])
    rows = [8, 10, 6] if result.problem.model == "plant_a" else [0]
    err = np.linalg.norm(X[rows] - X_ref[rows], axis=0)
    effort = float(np.trapezoid(np.sum(U * U, axis=0), ul.sample_times()))
    return {
        "mode": mode, "times": t, "states": X, "inputs": U,
        "rms_error": float(np.sqrt(np.mean(err ** 2))),
        "max_error": float(np.max(err)),
        "final_error": float(err[-1]),
        "control_effort": effort,
        "error_unit": "m" if result.problem.model == "plant_a" else
        ("m" if result.problem.model == "altitude" else "rad"),
    }
