"""Run one scenario: build its closed loop, simulate, return the log."""

from __future__ import annotations

import time
from dataclasses import dataclass

from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram

from drake_quad.analysis.guard import SimulationGuard, advance_guarded
from drake_quad.analysis.logging import SimulationLog, log_from_diagram
from drake_quad.experiments import scenario as sc
from drake_quad.experiments.diagrams import MakeClosedLoopDiagram


@dataclass
class RunResult:
    diagram: Diagram
    log: SimulationLog
    # [s] wall-clock time of AdvanceTo.
    wall_time: float
    # None, or the named numerical fault that stopped the run early
    # (drake_quad.analysis.guard: non_finite_state, diverged_*, ...).
    fault: str | None = None
    # [s] when the fault stopped the run.
    fault_time: float | None = None


def run_scenario(scenario: sc.Scenario, *, controller_factory=None,
                 initial_disturbance=None) -> RunResult:
    """Simulates ``scenario`` for ``scenario.duration``.

    The sensor noise draws the seeded stream of ``scenario.seed``
    (drake_quad.plants.noise); the plant starts at the scenario's initial
    state.
    ``initial_disturbance``: the ESO's starting total-disturbance estimate
    (roll, pitch, yaw, altitude); None starts it at zero (told nothing).
    """
    diagram = MakeClosedLoopDiagram(scenario,
                                    controller_factory=controller_factory)
    config = sc.plant_config(scenario)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    plant = diagram.GetSubsystemByName("plant")
    x0 = sc.initial_state(scenario, config.quad.skid_height)
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(x0)
    controller = diagram.GetSubsystemByName("controller")
    init = getattr(controller, "SetInitialEstimate", None)
    if init is not None:  # ESOs start at the initial state
        init(context, x0, initial_disturbance)
    simulator.Initialize()
    plant_context = plant.GetMyContextFromRoot(context)
    guard = SimulationGuard(
        state_of=lambda c: plant_context.get_continuous_state_vector()
        .CopyToVector())
    start = time.perf_counter()
    fault = advance_guarded(simulator, guard, scenario.duration)
    wall = time.perf_counter() - start
    log = log_from_diagram(diagram, context)
    simulated = context.get_time()
    log.meta.update(duration=scenario.duration, wall_time=wall,
                    simulated=simulated, fault=fault,
                    fault_time=guard.fault_time,
                    realtime_factor=simulated / max(wall, 1e-9))
    return RunResult(diagram=diagram, log=log, wall_time=wall, fault=fault,
                     fault_time=guard.fault_time)
