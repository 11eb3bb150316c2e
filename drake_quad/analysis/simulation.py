"""Run one scenario: build its closed loop, simulate, return the log."""

from __future__ import annotations

import time
from dataclasses import dataclass

from pydrake.common import RandomGenerator
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import Diagram

from drake_quad.analysis.logging import SimulationLog, log_from_diagram
from drake_quad.scenario import scenario as sc


@dataclass
class RunResult:
    diagram: Diagram
    log: SimulationLog
    # [s] wall-clock time of AdvanceTo.
    wall_time: float


def run_scenario(scenario: sc.Scenario, *, controller_factory=None
                 ) -> RunResult:
    """Simulates ``scenario`` for ``scenario.duration``.

    The random context is seeded with ``scenario.random_seed`` first (it
    re-draws random state), then the plant's initial state is set.
    """
    from drake_quad.control.diagrams import MakeClosedLoopDiagram
    diagram = MakeClosedLoopDiagram(scenario,
                                    controller_factory=controller_factory)
    config = sc.plant_config(scenario)
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    diagram.SetRandomContext(context, RandomGenerator(scenario.random_seed))
    plant = diagram.GetSubsystemByName("plant")
    x0 = sc.initial_state(scenario, config.quad.skid_height)
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(x0)
    controller = diagram.GetSubsystemByName("controller")
    init = getattr(controller, "SetInitialEstimate", None)
    if init is not None:  # ESOs start at the initial state
        init(context, x0)
    simulator.Initialize()
    start = time.perf_counter()
    simulator.AdvanceTo(scenario.duration)
    wall = time.perf_counter() - start
    log = log_from_diagram(diagram, context)
    log.meta.update(duration=scenario.duration, wall_time=wall,
                    realtime_factor=scenario.duration / max(wall, 1e-9))
    return RunResult(diagram=diagram, log=log, wall_time=wall)
