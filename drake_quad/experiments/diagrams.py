"""Closed-loop diagram factories: one scenario -> one Drake Diagram.

:func:`MakeClosedLoopDiagram` wires the thesis's Simulink models (Figs
6.68-6.75) as Drake subsystems, each named, so the exported Graphviz graph
reads like the figure:

    reference -> controller -> mixer -> plant -> [sensor_noise] -> controller
    wind -> plant.wind                      (Plant B, Eq 3.26; Fig 6.69/6.71)
    payload_schedule -> plant.payload_attached   (capsule drop / pick-up)
    ground_coupling -> plant.external_force      (Eq 6.1, pick-up)
    arm_reference -> arm_controller -> arm       (Eq 4.100; Fig 6.74)
    true_disturbance: Eq 4.63's f from the plant model (for the logs)
    logger_*: VectorLogSinks of every signal the thesis plots

Every output a user may want is exported as ``<subsystem>.<port>`` (e.g.
``plant.state``, ``controller.total_disturbance``). Logger names are listed
in :data:`LOGGERS`.
"""

from __future__ import annotations

from typing import Callable

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, System
from pydrake.systems.primitives import (
    Adder, ConstantVectorSource, LogVectorOutput, MatrixGain,
    TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.control.adrc import AdrcController
from drake_quad.control.arm_pd import ArmPdController
from drake_quad.control.backstepping import BacksteppingController
from drake_quad.control.landing_profile import (
    LandingProfileParams, MakeLandingTrajectory)
from drake_quad.control.reference import make_reference
from drake_quad.experiments import scenario as sc
from drake_quad.experiments.disturbance import TotalDisturbanceMonitor
from drake_quad.plants import (
    PlantConfig, PrismaticArm, QuadrotorPlant, RotorMixer, SensorNoise,
    SinusoidalWind)

# logger name -> what it records (all sampled every scenario.log_period).
LOGGERS = {
    "logger_state": "plant.state: true state (12, thesis order)",
    "logger_measured_state": "state fed to the controller (12; noisy "
                             "when sensor_noise is on)",
    "logger_reference": "reference (18, channel-major value/rate/acc)",
    "logger_U_command": "controller.U_command (4)",
    "logger_U": "mixer.U: achieved U1..U4 (4)",
    "logger_rotor_speeds": "mixer.rotor_speeds [rad/s] (4)",
    "logger_saturated": "mixer.saturated (1)",
    "logger_true_disturbance": "true total disturbance f = x''(U) - b0 "
                               "U_command (6)",
    "logger_ground_effect": "G(z) of Eq 3.25 (1)",
    "logger_estimated_state": "controller.estimated_state (12; ADRC)",
    "logger_total_disturbance": "controller.total_disturbance (6; ADRC ESO)",
    "logger_attitude_setpoint": "controller.attitude_setpoint [rad] (2): "
                                "roll/pitch set-points of Eq 4.44 in use",
    "logger_payload": "payload_schedule (1; Plant B)",
    "logger_arm_state": "arm.arm_state [m, m/s] (2)",
    "logger_arm_U": "arm_controller.U_tau [N] (1)",
}

# (scenario, plant_config) -> a controller System with inputs `state`,
# `reference` and output `U_command` (the Interfaces contract).
ControllerFactory = Callable[[sc.Scenario, PlantConfig], System]


def controller_period(scenario: sc.Scenario) -> float | None:
    """[s] the controller's sample period; None: continuous."""
    rate = scenario.controller.rate
    return None if rate == 0 else 1.0 / rate


def default_controller(scenario: sc.Scenario, config: PlantConfig) -> System:
    """The controller the scenario names: backstepping (Section 4.2) or
    ADRC (Section 4.3), from drake_quad.control."""
    c = scenario.controller
    gains = sc.controller_gains(scenario)
    if c.type == "backstepping":
        return BacksteppingController(
            plant_config=config, gains=gains,
            use_position_loop=c.position_loop,
            period=controller_period(scenario))
    return AdrcController(
        plant_config=config, gains=gains, landing=sc.landing_gains(scenario),
        use_position_loop=c.position_loop, period=controller_period(scenario),
        initial_state=sc.initial_state(scenario, config.quad.skid_height))


def _feedthrough(system: System, output: str) -> bool:
    return system.HasDirectFeedthrough(
        int(system.GetOutputPort(output).get_index()))


def _step_source(times_values, size: int):
    """A piecewise-constant source from [(t, value-vector), ...]."""
    times = [t for t, _ in times_values]
    values = np.column_stack([np.asarray(v, float).reshape(size)
                              for _, v in times_values])
    if len(times) == 1:
        return ConstantVectorSource(values[:, 0])
    # ZeroOrderHold needs a breakpoint after the last switch.
    times = times + [times[-1] + 1e6]
    values = np.column_stack([values, values[:, -1]])
    return TrajectorySource(PiecewisePolynomial.ZeroOrderHold(times, values))


def _reference_system(scenario: sc.Scenario):
    """Set-point steps (Section 6.2); with a landing profile the altitude
    block is Eq 4.85 with its derivatives (a C++ TrajectorySource)."""
    v = sc.reference_values(scenario)
    channels = dict(zip(sc.CHANNELS, v))
    if scenario.reference.landing is None:
        return ConstantVectorSource(make_reference(**channels))
    L = scenario.reference.landing
    traj = MakeLandingTrajectory(
        LandingProfileParams(alpha=L.alpha, beta=L.beta, c=L.c,
                             gamma=L.gamma),
        duration=scenario.duration + 1.0)
    channels["z"] = 0.0
    ref = make_reference(**channels)
    b = DiagramBuilder()
    profile = b.AddNamedSystem("landing_profile", TrajectorySource(
        traj, output_derivative_order=2))
    setpoints = b.AddNamedSystem("setpoints", ConstantVectorSource(ref))
    # reference = setpoints + [0 x9, z_L, z_L', z_L'', 0 x6]
    embed = b.AddNamedSystem("embed_altitude", MatrixGain(
        np.vstack([np.zeros((9, 3)), np.eye(3), np.zeros((6, 3))])))
    total = b.AddNamedSystem("sum", Adder(2, 18))
    b.Connect(profile.get_output_port(), embed.get_input_port())
    b.Connect(embed.get_output_port(), total.get_input_port(0))
    b.Connect(setpoints.get_output_port(), total.get_input_port(1))
    b.ExportOutput(total.get_output_port(), "reference")
    return b.Build()


def MakeClosedLoopDiagram(scenario: sc.Scenario, *,
                          controller_factory: ControllerFactory | None = None
                          ) -> Diagram:
    """The closed loop of ``scenario``, every subsystem named.

    Args:
      scenario: a validated :class:`drake_quad.experiments.Scenario` (it is
        validated again here; it is not mutated).
      controller_factory: builds the flight controller; default: the one the
        scenario names (backstepping or ADRC from drake_quad.control).
    """
    sc.validate(scenario)
    config = sc.plant_config(scenario)
    model_b = config.model == "B"
    period = scenario.log_period
    b = DiagramBuilder()

    plant = b.AddNamedSystem("plant", QuadrotorPlant(config))
    mixer = b.AddNamedSystem("mixer", RotorMixer(params=config.quad))
    reference = b.AddNamedSystem("reference", _reference_system(scenario))
    factory = controller_factory or default_controller
    controller = b.AddNamedSystem("controller", factory(scenario, config))

    b.Connect(reference.get_output_port(),
              controller.GetInputPort("reference"))
    b.Connect(controller.GetOutputPort("U_command"),
              mixer.GetInputPort("U_command"))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))

    noise = sc.noise_params(scenario)
    if noise is not None:
        sensor = b.AddNamedSystem("sensor_noise", SensorNoise(
            params=noise, seed=scenario.seed))
        b.Connect(plant.GetOutputPort("state"), sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("measured_state")
    else:
        measured = plant.GetOutputPort("state")
    b.Connect(measured, controller.GetInputPort("state"))

    monitor = b.AddNamedSystem("true_disturbance", TotalDisturbanceMonitor(
        config=config, landing=scenario.controller.landing_eso))
    b.Connect(plant.GetOutputPort("state"), monitor.GetInputPort("state"))
    b.Connect(mixer.GetOutputPort("U"), monitor.GetInputPort("U"))
    b.Connect(controller.GetOutputPort("U_command"),
              monitor.GetInputPort("U_command"))
    b.Connect(mixer.GetOutputPort("Omega_r"),
              monitor.GetInputPort("Omega_r"))

    wind = sc.wind_params(scenario)
    if wind is not None:
        w = b.AddNamedSystem("wind", SinusoidalWind(params=wind))
        b.Connect(w.GetOutputPort("wind"), plant.GetInputPort("wind"))
        b.Connect(w.GetOutputPort("wind"), monitor.GetInputPort("wind"))
        # Backstepping for Plant B is designed with the wind known (Section
        # 4.2.5); ADRC has no wind port (it estimates it).
        if controller.HasInputPort("wind"):
            b.Connect(w.GetOutputPort("wind"), controller.GetInputPort("wind"))
    if controller.HasInputPort("Omega_r") and not _feedthrough(
            controller, "U_command"):
        # The gyroscopic term with the achieved rotor speeds; only a sampled
        # controller can take it (a continuous one would close an algebraic
        # loop through the mixer).
        b.Connect(mixer.GetOutputPort("Omega_r"),
                  controller.GetInputPort("Omega_r"))

    ev = scenario.payload
    payload = None
    if model_b and (ev.drop_time is not None or ev.attach_time is not None):
        start = 1.0 if scenario.plant.payload_attached else 0.0
        switch = ev.drop_time if ev.drop_time is not None else ev.attach_time
        payload = b.AddNamedSystem("payload_schedule", _step_source(
            [(0.0, [start]), (switch, [1.0 - start])], 1))
        b.Connect(payload.get_output_port(),
                  plant.GetInputPort("payload_attached"))
        b.Connect(payload.get_output_port(),
                  monitor.GetInputPort("payload_attached"))
    if model_b and ev.coupling_force > 0.0:
        # Eq 6.1: 0.98 N pulling the vehicle down for t < coupling_duration.
        coupling = b.AddNamedSystem("ground_coupling", _step_source(
            [(0.0, [0.0, 0.0, -ev.coupling_force]),
             (ev.coupling_duration, [0.0, 0.0, 0.0])], 3))
        b.Connect(coupling.get_output_port(),
                  plant.GetInputPort("external_force"))
        b.Connect(coupling.get_output_port(),
                  monitor.GetInputPort("external_force"))

    arm = arm_ctrl = None
    if scenario.arm is not None:
        arm = b.AddNamedSystem("arm", PrismaticArm(
            config.arm, config.quad.gravity))
        arm_ref = b.AddNamedSystem("arm_reference", ConstantVectorSource(
            np.array([scenario.arm.reference, 0.0])))
        arm_ctrl = b.AddNamedSystem("arm_controller", ArmPdController(
            arm=config.arm, gains=sc.arm_gains(scenario),
            gravity=config.quad.gravity, target=scenario.arm.reference,
            period=controller_period(scenario)))
        b.Connect(arm_ref.get_output_port(),
                  arm_ctrl.GetInputPort("arm_reference"))
        b.Connect(arm.GetOutputPort("arm_state"),
                  arm_ctrl.GetInputPort("arm_state"))
        b.Connect(arm_ctrl.GetOutputPort("U_tau"), arm.GetInputPort("U_tau"))

    def log(port, name):
        sink = LogVectorOutput(port, b, period)
        sink.set_name(name)

    log(plant.GetOutputPort("state"), "logger_state")
    log(measured, "logger_measured_state")
    log(reference.get_output_port(), "logger_reference")
    log(controller.GetOutputPort("U_command"), "logger_U_command")
    log(mixer.GetOutputPort("U"), "logger_U")
    log(mixer.GetOutputPort("rotor_speeds"), "logger_rotor_speeds")
    log(mixer.GetOutputPort("saturated"), "logger_saturated")
    log(monitor.GetOutputPort("total_disturbance"), "logger_true_disturbance")
    log(monitor.GetOutputPort("ground_effect"), "logger_ground_effect")
    if controller.HasOutputPort("estimated_state"):
        log(controller.GetOutputPort("estimated_state"),
            "logger_estimated_state")
    if controller.HasOutputPort("total_disturbance"):
        log(controller.GetOutputPort("total_disturbance"),
            "logger_total_disturbance")
    if controller.HasOutputPort("attitude_setpoint"):
        log(controller.GetOutputPort("attitude_setpoint"),
            "logger_attitude_setpoint")
    if payload is not None:
        log(payload.get_output_port(), "logger_payload")
    if arm is not None:
        log(arm.GetOutputPort("arm_state"), "logger_arm_state")
        log(arm_ctrl.GetOutputPort("U_tau"), "logger_arm_U")

    # Exported outputs, named <subsystem>.<port>.
    for system in (plant, mixer, controller, monitor):
        for i in range(system.num_output_ports()):
            port = system.get_output_port(i)
            b.ExportOutput(port, f"{system.get_name()}.{port.get_name()}")
    if noise is not None:
        b.ExportOutput(measured, "sensor_noise.measured_state")
    if arm is not None:
        b.ExportOutput(arm.GetOutputPort("arm_state"), "arm.arm_state")

    diagram = b.Build()
    diagram.set_name(f"closed_loop_{scenario.controller.type}_plant_"
                     f"{config.model}")
    return diagram
