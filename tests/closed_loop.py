"""Closed loops shared by the controller tests (a helper module, no tests)."""

from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource

from drake_quad.control import make_reference
from drake_quad.plants import PlantConfig, QuadrotorPlant, RotorMixer


def hover_loop(controller, *, z: float, cfg: PlantConfig | None = None):
    """Plant B (no capsule) -> mixer -> ``controller`` -> plant, holding a
    constant hover reference at ``z``. Returns (builder, plant, mixer,
    controller) so a test adds its own inputs before ``Build``."""
    return reference_loop(controller, reference=make_reference(z=z), cfg=cfg)


def reference_loop(controller, *, reference, cfg: PlantConfig | None = None):
    """:func:`hover_loop` with a constant ``reference`` (make_reference)."""
    cfg = PlantConfig(model="B", payload_attached=False) if cfg is None \
        else cfg
    b = DiagramBuilder()
    plant = b.AddSystem(QuadrotorPlant(cfg))
    mixer = b.AddSystem(RotorMixer(params=cfg.quad))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    ctrl = b.AddSystem(controller)
    b.Connect(plant.GetOutputPort("state"), ctrl.GetInputPort("state"))
    b.Connect(ctrl.GetOutputPort("U_command"), mixer.GetInputPort("U_command"))
    ref = b.AddSystem(ConstantVectorSource(reference))
    b.Connect(ref.get_output_port(), ctrl.GetInputPort("reference"))
    return b, plant, mixer, ctrl


def simulate_fixed_step(diagram, context, duration: float, *,
                        step: float = 0.001, scheme: str = "runge_kutta3"):
    """Advances ``context`` by ``duration`` with a fixed-step integrator.

    Call it once per run and keep the returned Simulator for further
    ``AdvanceTo`` calls (docs/decisions.md, "One Simulator per run").
    """
    sim = Simulator(diagram, context)
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme=scheme, max_step_size=step,
        use_error_control=False), sim)
    sim.Initialize()
    sim.AdvanceTo(context.get_time() + duration)
    return sim
