"""The online planner in a closed loop of its own: Plant B, the rotor
mixer, the backstepping flight controller (with its position loop, thesis
Eq 4.44-4.45) tracking the planner's reference, the wind of Eq 3.26 and
Dryden turbulence, and the obstacle monitor; one transfer from a hover at
``start`` to a hover at ``goal``. Used by the tests and the bench; the
mission wires the same planner between its supervisor and its flight
controller.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import (ApplySimulatorConfig, Simulator,
                                      SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (Adder, ConstantVectorSource,
                                        LogVectorOutput)

from drake_quad.control.backstepping import BacksteppingController
from drake_quad.control.gains import BacksteppingGains
from drake_quad.control.reference import make_reference
from drake_quad.planning.obstacle_monitor import COLLISION, ObstacleMonitor
from drake_quad.planning.online_planner import OnlinePlanner
from drake_quad.planning.online_settings import PlannerSettings
from drake_quad.plants import (PlantConfig, QuadrotorPlant, RotorMixer,
                               SinusoidalWind, WindParams, hover_state)
from drake_quad.plants.turbulence import DrydenParams, DrydenTurbulence


@dataclasses.dataclass(frozen=True, kw_only=True)
class PlannerLoop:
    """One transfer of the standalone loop."""
    settings: PlannerSettings
    obstacles: tuple = ()
    # Which obstacles are on the map (None: all).
    known: tuple | None = None
    start: tuple = (0.0, 0.0, 5.0)             # [m] hover at t = 0
    goal: tuple = (20.0, 10.0, 5.0)            # [m]
    # [s] simulated time.
    duration: float = 30.0
    # Eq 3.26 wind (None: none) and Dryden turbulence (None: none).
    wind: WindParams | None = None
    dryden: DrydenParams | None = None
    seed: int = 0
    # Capsule on board (mass of the plant and of the controller's model).
    with_capsule: bool = True
    # [s] flight controller period (the mission's 100 Hz).
    control_period: float = 0.01
    # Flight controller gains (Table 6.2).
    gains: BacksteppingGains = BacksteppingGains()


def MakePlannerLoopDiagram(loop: PlannerLoop):
    """The diagram of ``loop``; subsystems ``plant``, ``mixer``,
    ``flight_controller``, ``online_planner``, ``obstacle_monitor``,
    ``reference_source``, ``segment_source`` (and ``wind_*``), loggers
    ``logger_state``, ``logger_reference``, ``logger_U``,
    ``logger_attitude_setpoint`` (the position loop's phi_r, theta_r)."""
    cfg = PlantConfig(model="B", ground_contact=False,
                      payload_attached=loop.with_capsule)
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(cfg))
    mixer = b.AddNamedSystem("mixer", RotorMixer(params=cfg.quad))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    ctrl = b.AddNamedSystem("flight_controller", BacksteppingController(
        plant_config=cfg, gains=loop.gains,
        period=loop.control_period, payload_attached=loop.with_capsule))
    planner = b.AddNamedSystem("online_planner", OnlinePlanner(
        settings=loop.settings, obstacles=loop.obstacles, known=loop.known))
    monitor = b.AddNamedSystem("obstacle_monitor", ObstacleMonitor(
        obstacles=loop.obstacles, body_radius=loop.settings.body_radius))
    x0, y0, z0 = loop.start
    ref = b.AddNamedSystem("reference_source", ConstantVectorSource(
        make_reference(x=x0, y=y0, z=z0)))
    seg = b.AddNamedSystem("segment_source", ConstantVectorSource(
        np.array([*loop.start, *loop.goal, 0.0, loop.duration], float)))
    b.Connect(plant.GetOutputPort("state"), ctrl.GetInputPort("state"))
    b.Connect(plant.GetOutputPort("state"), planner.GetInputPort("state"))
    b.Connect(plant.GetOutputPort("state"), monitor.GetInputPort("state"))
    b.Connect(ref.get_output_port(), planner.GetInputPort("reference"))
    b.Connect(seg.get_output_port(), planner.GetInputPort("segment"))
    b.Connect(planner.GetOutputPort("reference"),
              ctrl.GetInputPort("reference"))
    b.Connect(mixer.GetOutputPort("Omega_r"), ctrl.GetInputPort("Omega_r"))
    b.Connect(ctrl.GetOutputPort("U_command"),
              mixer.GetInputPort("U_command"))
    winds = []
    if loop.wind is not None:
        winds.append(b.AddNamedSystem("wind_sinusoid", SinusoidalWind(
            params=loop.wind)).GetOutputPort("wind"))
    if loop.dryden is not None:
        winds.append(b.AddNamedSystem("wind_dryden", DrydenTurbulence(
            params=loop.dryden, seed=loop.seed)).GetOutputPort("wind"))
    if winds:
        total = b.AddNamedSystem("wind", Adder(len(winds), 6))
        for i, port in enumerate(winds):
            b.Connect(port, total.get_input_port(i))
        b.Connect(total.get_output_port(), plant.GetInputPort("wind"))
        b.Connect(total.get_output_port(), ctrl.GetInputPort("wind"))
        b.Connect(total.get_output_port(), planner.GetInputPort("wind"))
    for port, name in ((plant.GetOutputPort("state"), "logger_state"),
                       (planner.GetOutputPort("reference"),
                        "logger_reference"),
                       (mixer.GetOutputPort("U"), "logger_U"),
                       (ctrl.GetOutputPort("attitude_setpoint"),
                        "logger_attitude_setpoint")):
        LogVectorOutput(port, b, 0.01).set_name(name)
    diagram = b.Build()
    diagram.set_name("planner_loop")
    return diagram


def fly_planner_loop(loop: PlannerLoop) -> dict:
    """Flies ``loop`` (fixed-step RK3 at 5 ms) and returns its logs
    (name -> (t, data[rows, n])), the planner's statistics and events, the
    obstacle monitor's result, whether the run ended by a collision, and
    the wall time and real-time factor."""
    diagram = MakePlannerLoopDiagram(loop)
    sim = Simulator(diagram)
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme="runge_kutta3", max_step_size=0.005,
        use_error_control=False), sim)
    ctx = sim.get_mutable_context()
    diagram.SetRandomContext(ctx, RandomGenerator(loop.seed))
    plant = diagram.GetSubsystemByName("plant")
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(
        hover_state(loop.start[2], loop.start[0], loop.start[1]))
    wall = time.perf_counter()
    status = sim.AdvanceTo(loop.duration)
    wall = time.perf_counter() - wall
    planner = diagram.GetSubsystemByName("online_planner")
    monitor = diagram.GetSubsystemByName("obstacle_monitor")
    logs = {}
    for s in diagram.GetSystems():
        if s.get_name().startswith("logger_"):
            log = s.FindLog(ctx)
            logs[s.get_name()] = (log.sample_times().copy(),
                                  log.data().T.copy())
    pctx = planner.GetMyContextFromRoot(ctx)
    return {"logs": logs, "statistics": planner.statistics(pctx),
            "events": planner.events(pctx), "route": planner.route(pctx),
            "monitor": monitor.result(monitor.GetMyContextFromRoot(ctx)),
            "crashed": status.message() == COLLISION,
            "final_time": ctx.get_time(), "wall_time": wall,
            "real_time_factor": ctx.get_time() / max(wall, 1e-9)}


__all__ = ["MakePlannerLoopDiagram", "PlannerLoop", "fly_planner_loop"]
