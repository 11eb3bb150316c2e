"""The one retrieval-landing closed loop (Section 5.2.2 after the visual
refinement), built from the mission's own parts and sections.

:func:`MakeLandingLoopDiagram` wires the same plant (B, without the
capsule), the same :class:`~drake_quad.plants.RotorMixer` (per-rotor limits
of ``faults.rotor_limit_factors``, attitude priority), the same landing
ADRC (``landing_controller``, Table 6.4 ESO on altitude, position loop Eq
4.44-4.45) and accelerometer, the same sensor noise and the same wind
(Eq 3.26 sinusoid + ``faults.turbulence`` Dryden, mission.faults.AddWind)
as ``MakeMissionDiagram``, with the supervisor's descent replaced by its
references: hover over the *stored* point, a minimum-jerk transfer to the
camera's estimate, then Eq 4.85. Camera and supervisor are not simulated.

The landing Monte Carlo kind and the tests fly it; :func:`fly_landing` runs
it under the one guarded loop (analysis.guard.run_guarded) and reports the
first skid contact.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, Demultiplexer, Multiplexer, TrajectorySource,
    VectorLogSink)
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.analysis.guard import SimulationGuard, run_guarded
from drake_quad.control.adrc import AdrcController
from drake_quad.control.gains import LandingAdrcGains, landing_controller_gains
from drake_quad.control.landing_profile import (
    LandingProfileParams, MakeLandingTrajectory)
from drake_quad.mission import faults
from drake_quad.mission.diagram import AddVehicle
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.supervisor.params import landing_gamma, quintic
from drake_quad.plants.imu import Accelerometer
from drake_quad.plants.quadrotor import PlantConfig, hover_state


@dataclass(frozen=True, kw_only=True)
class LandingLoop:
    """One retrieval landing. ``sections`` carries the mission sections it
    flies with: ``wind``, ``noise``, ``imu``, ``faults`` (mass, inertia,
    rotor limits, turbulence; no gust or blackout: there is no supervisor),
    ``landing_controller``, ``landing_beta``/``landing_c``/
    ``landing_final_height`` (Eq 4.85), ``controller_rate`` and ``seed``."""
    sections: MissionScenario
    # [m] hover altitude before the descent.
    altitude: float
    # [m] (x, y) start (the stored point) and target (the camera estimate).
    stored_xy: tuple
    estimate_xy: tuple
    # [s] minimum-jerk transfer time; [s] start of the descent.
    transfer_time: float
    descent_start: float
    # [s] longest simulated time.
    duration: float
    # The integrator (Drake's SimulatorConfig, which defines no ``==``: a
    # batch compares it by config_values); default fixed-step RK2 at 5 ms.
    simulator: SimulatorConfig = field(
        default_factory=lambda: SimulatorConfig(
            integration_scheme="runge_kutta2", max_step_size=0.005,
            use_error_control=False), compare=False)

    def __post_init__(self):
        f = self.sections.faults
        if f.gust is not None or f.camera_blackout is not None:
            raise ValueError("LandingLoop.sections.faults: gust and "
                             "camera_blackout need the mission's supervisor")


def minimum_jerk_knots(p0, p1, T, t_end):
    """Knots (times, values (2, K), rates (2, K)) of the (x, y) reference
    from p0 to p1 over [0, T] (the quintic), then held to ``t_end``."""
    ts = np.linspace(0.0, T, 41)
    vals, rates = [], []
    for t in ts:
        v, dv, _ = quintic(p0, p1, t, T)
        vals.append(v)
        rates.append(dv)
    ts = np.append(ts, max(t_end, T + 1.0))
    vals.append(np.asarray(p1, float))
    rates.append(np.zeros(2))
    return ts, np.array(vals).T, np.array(rates).T


def _minimum_jerk_xy(p0, p1, T, t_end):
    """PiecewisePolynomial (cubic Hermite) of :func:`minimum_jerk_knots`."""
    return PiecewisePolynomial.CubicHermite(
        *minimum_jerk_knots(p0, p1, T, t_end))


def landing_profile_params(loop: LandingLoop) -> LandingProfileParams:
    """Eq 4.85's parameters of ``loop``'s descent."""
    s = loop.sections
    return LandingProfileParams(
        alpha=loop.altitude, beta=s.landing_beta, c=s.landing_c,
        gamma=landing_gamma(loop.altitude, s.landing_final_height),
        start_time=loop.descent_start)


def MakeLandingLoopDiagram(loop: LandingLoop):
    """(diagram, handles) of ``loop``; handles: plant, controller, log."""
    s = loop.sections
    config = PlantConfig(model="B", payload_attached=False)
    period = 1.0 / s.controller_rate
    b = DiagramBuilder()
    plant, mixer, measured = AddVehicle(
        b, config, fault_section=s.faults,
        noise=None if s.noise is None else s.noise.params("landing.noise"),
        seed=s.seed)
    lc = landing_controller_gains(s.landing_controller)
    ctrl = b.AddNamedSystem("landing_controller", AdrcController(
        plant_config=config, gains=lc.gains, landing=LandingAdrcGains(),
        position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
        period=period))
    b.Connect(measured, ctrl.GetInputPort("state"))
    if lc.altitude_imu is not None:
        imu = b.AddNamedSystem("accelerometer", Accelerometer(
            params=s.imu.params(period, "landing.imu"), seed=s.seed))
        b.Connect(plant.GetOutputPort("state"), imu.GetInputPort("state"))
        b.Connect(imu.GetOutputPort("acceleration"),
                  ctrl.GetInputPort("acceleration"))
    b.Connect(ctrl.GetOutputPort("U_command"), mixer.GetInputPort("U_command"))
    wind = faults.AddWind(
        b, None if s.wind is None else s.wind.params("landing.wind"),
        s.faults, mode_port=None, period=period,
        drag=config.quad.drag_translation, seed=s.seed)
    if wind is not None:
        b.Connect(wind, plant.GetInputPort("wind"))

    # Reference: hover over the stored point, transfer to the estimate,
    # descend along Eq 4.85.
    xy = b.AddNamedSystem("xy_reference", TrajectorySource(
        _minimum_jerk_xy(loop.stored_xy, loop.estimate_xy, loop.transfer_time,
                         loop.duration), output_derivative_order=2))
    xy_split = b.AddNamedSystem("xy_split", Demultiplexer([1] * 6))
    b.Connect(xy.get_output_port(), xy_split.get_input_port())
    z = b.AddNamedSystem("z_reference", TrajectorySource(
        MakeLandingTrajectory(landing_profile_params(loop),
                              duration=loop.duration),
        output_derivative_order=2))
    att = b.AddNamedSystem("attitude_reference",
                           ConstantVectorSource(np.zeros(9)))
    mux = b.AddNamedSystem("reference", Multiplexer([9, 3] + [1] * 6))
    b.Connect(att.get_output_port(), mux.get_input_port(0))
    b.Connect(z.get_output_port(), mux.get_input_port(1))
    # TrajectorySource output: [x, y, x', y', x'', y'']; reference wants
    # x, x', x'', y, y', y''.
    for k, src in enumerate((0, 2, 4, 1, 3, 5)):
        b.Connect(xy_split.get_output_port(src), mux.get_input_port(2 + k))
    b.Connect(mux.get_output_port(), ctrl.GetInputPort("reference"))
    log = b.AddNamedSystem("state_log", VectorLogSink(12, 0.02))
    b.Connect(plant.GetOutputPort("state"), log.get_input_port())
    return b.Build(), {"plant": plant, "controller": ctrl, "log": log}


def fly_landing(loop: LandingLoop) -> dict:
    """Builds and runs ``loop`` (hovering at rest over the stored point at
    t = 0) until 0.5 s after the first skid contact or ``duration``.
    Returns ``touch`` (None or t, x, y, speed |z'|, tilt at the first
    contact), the guard ``result``, the ``log`` and the ``diagram``."""
    diagram, h = MakeLandingLoopDiagram(loop)
    plant, ctrl = h["plant"], h["controller"]
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    x0 = hover_state(altitude=loop.altitude, x=loop.stored_xy[0],
                     y=loop.stored_xy[1])
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(x0)
    g = plant.config().quad.gravity
    ctrl.SetInitialEstimate(ctx, x0, [0.0, 0.0, 0.0, -g])
    faults.SetFaultInitialState(diagram, ctx, loop.sections.faults)
    ApplySimulatorConfig(loop.simulator, sim)
    plant_ctx = plant.GetMyContextFromRoot(ctx)

    def state_of(_):
        return plant_ctx.get_continuous_state_vector().CopyToVector()

    guard = SimulationGuard(state_of=state_of)
    skid = plant.config().quad.skid_height
    touch = {}

    def on_step(root):
        x, t = state_of(root), root.get_time()
        if not touch and x[6] <= skid + 0.005 and t > loop.descent_start:
            touch.update(t=t, x=x[8], y=x[10], speed=abs(x[7]),
                         tilt=max(abs(x[0]), abs(x[2])))
        if touch and t > touch["t"] + 0.5:
            return "landed"
        return None

    result = run_guarded(sim, loop.duration, guard, on_step=on_step)
    return {"touch": touch or None, "result": result,
            "log": h["log"].FindLog(ctx), "diagram": diagram}


__all__ = ["LandingLoop", "MakeLandingLoopDiagram", "fly_landing",
           "landing_profile_params", "minimum_jerk_knots"]
