"""Single-channel closed loops for gain tuning: the altitude step response
of the full 12-state Plant B under the project's backstepping or ADRC
controller (drake_quad.control), attitude and position held at zero.

The step starts at rest at ``setup["initial"]`` altitude (ground contact
off, so the skids do not enter) and the reference jumps to
``setup["final"]`` at t = 0 with zero rate and acceleration (a raw step, as
Simulink Design Optimization applies it). The integrator is
``setup["simulator"]`` (SimulatorConfig fields; the tune file's fixed-step
RK3), the controllers are continuous (``period=None``), so the response is
a smooth function of the gains.
"""

from __future__ import annotations


from drake_quad.campaigns.runner import SimulationGuard, advance_guarded

_BACKSTEPPING_NAMES = {"p7": "p7", "p8": "p8"}
_ADRC_NAMES = {"k1z": "k1_z", "k2z": "k2_z", "p1": "p1", "p2": "p2",
               "p3": "p3"}


def make_altitude_loop(*, controller: str, gains: dict, initial: float,
                       final: float, log_interval: float):
    """(diagram, plant, logger_state, logger_U) of the altitude loop."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

    from drake_quad.control.reference import make_reference
    from drake_quad.plants.quadrotor import (
        PlantConfig, QuadrotorPlant, hover_state)
    config = PlantConfig(model="B", ground_contact=False)
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(config))
    if controller == "backstepping":
        from drake_quad.control.gains import BacksteppingGains
        from drake_quad.control.backstepping import BacksteppingController
        kw = {_BACKSTEPPING_NAMES[k]: float(v) for k, v in gains.items()}
        ctrl = BacksteppingController(
            plant_config=config, gains=BacksteppingGains(**kw),
            use_position_loop=False, period=None)
    elif controller == "adrc":
        from drake_quad.control.gains import AdrcGains
        from drake_quad.control.adrc import AdrcController
        kw = {_ADRC_NAMES[k]: float(v) for k, v in gains.items()}
        ctrl = AdrcController(
            plant_config=config, gains=AdrcGains(**kw),
            use_position_loop=False, period=None,
            initial_state=hover_state(altitude=initial))
    else:
        raise ValueError(f"controller = {controller!r}; allowed values: "
                         "'backstepping', 'adrc'")
    ctrl = b.AddNamedSystem("controller", ctrl)
    ref = b.AddNamedSystem("reference", ConstantVectorSource(
        make_reference(z=final)))
    log_x = b.AddNamedSystem("state_log", VectorLogSink(12, log_interval))
    log_u = b.AddNamedSystem("U_log", VectorLogSink(4, log_interval))
    b.Connect(plant.GetOutputPort("state"), ctrl.GetInputPort("state"))
    b.Connect(ref.get_output_port(), ctrl.GetInputPort("reference"))
    b.Connect(ctrl.GetOutputPort("U_command"), plant.GetInputPort("U"))
    b.Connect(plant.GetOutputPort("state"), log_x.get_input_port())
    b.Connect(ctrl.GetOutputPort("U_command"), log_u.get_input_port())
    return b.Build(), plant, log_x, log_u


def simulate_altitude_step(*, controller: str, gains: dict, setup: dict):
    """(t, z, U1, failure) of one altitude step; failure is a named cause
    (see :class:`~drake_quad.campaigns.runner.SimulationGuard`) or None."""
    from pydrake.systems.analysis import (
        ApplySimulatorConfig, Simulator, SimulatorConfig)

    from drake_quad.plants.quadrotor import hover_state
    diagram, plant, log_x, log_u = make_altitude_loop(
        controller=controller, gains=gains, initial=setup["initial"],
        final=setup["final"], log_interval=setup["sample_interval"])
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(
        hover_state(altitude=setup["initial"]))
    ApplySimulatorConfig(SimulatorConfig(**setup["simulator"]), sim)
    guard = SimulationGuard(state_of=lambda c: plant.GetMyContextFromRoot(c)
                            .get_continuous_state_vector().CopyToVector())
    sim.Initialize()
    failure = advance_guarded(sim, guard, setup["duration"])
    lx, lu = log_x.FindLog(ctx), log_u.FindLog(ctx)
    n = min(lx.num_samples(), lu.num_samples())
    return (lx.sample_times()[:n], lx.data()[6, :n], lu.data()[0, :n],
            failure)
