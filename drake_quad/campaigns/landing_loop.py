"""The one retrieval-landing closed loop (Section 5.2.2 after the visual
refinement), built from the mission's own parts and sections, for one
landing or a batch of n (one diagram of width n, drake_quad.plants.width).

:func:`MakeLandingLoopDiagram` wires the same plant (B, without the
capsule), the same :class:`~drake_quad.plants.RotorMixer` (per-rotor limits
of ``faults.rotor_limit_factors``, attitude priority), the same landing
ADRC (``landing_controller``, Table 6.4 ESO on altitude, position loop Eq
4.44-4.45) and accelerometer, the same sensor noise and the same wind
(Eq 3.26 sinusoid + ``faults.turbulence`` Dryden, mission.faults.AddWind)
as ``MakeMissionDiagram``, with the supervisor's descent replaced by its
references: hover over the *stored* point, a minimum-jerk transfer to the
camera's estimate, then Eq 4.85. Camera and supervisor are not simulated.
Given a list of n loops it builds the same systems at width n (signals
component-major: entry i of sample j at i n + j), each sample with its own
rotor limits, mass/inertia, IMU bias, Dryden heading, initial state,
seeded noise streams and (x, y) reference, so a batch and the single loop
draw the same rows (tests/test_campaigns_landing_batch.py states the
tolerance).

The landing Monte Carlo kind and the tests fly it; :func:`fly_landing` runs
it under the one guarded run loop (analysis.guard.run_samples) and reports
each sample's first skid contact.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from pydrake.systems.analysis import (
    ApplySimulatorConfig, Simulator, SimulatorConfig)
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, Demultiplexer, MatrixGain, Multiplexer,
    TrajectorySource, VectorLogSink)
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.analysis.guard import run_samples
from drake_quad.control.adrc import AdrcController
from drake_quad.control.gains import LandingAdrcGains, landing_controller_gains
from drake_quad.control.landing_profile import (
    LandingProfileParams, MakeLandingTrajectory)
from drake_quad.mission import faults
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.supervisor.params import landing_gamma, quintic
from drake_quad.plants.disturbances import SensorNoise
from drake_quad.plants.imu import Accelerometer
from drake_quad.plants.mixer import RotorMixer
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant, hover_state
from drake_quad.plants.width import (
    FROZEN_PORT, AddSampleMask, FreezeSamples, stack_samples)
from drake_quad.scenario.loading import config_values

# [s] the state log's period.
_LOG_PERIOD = 0.02

# What every loop of one batch shares (its diagram builds it once).
_SHARED = ("altitude", "transfer_time", "descent_start", "duration")
_SHARED_SECTIONS = ("wind", "noise", "landing_controller", "landing_beta",
                    "landing_c", "landing_final_height", "controller_rate")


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


def landing_profile_params(loop: LandingLoop) -> LandingProfileParams:
    """Eq 4.85's parameters of ``loop``'s descent."""
    s = loop.sections
    return LandingProfileParams(
        alpha=loop.altitude, beta=s.landing_beta, c=s.landing_c,
        gamma=landing_gamma(loop.altitude, s.landing_final_height),
        start_time=loop.descent_start)


def _check_shared(loops) -> None:
    """ValueError naming the first field (of :data:`_SHARED`, the
    simulator, :data:`_SHARED_SECTIONS`, the IMU's sigma, the turbulence
    scales) in which a loop differs from ``loops[0]``."""
    if not loops:
        raise ValueError("MakeLandingLoopDiagram: loops must hold at least "
                         "one LandingLoop")
    first = loops[0]
    for k, lp in enumerate(loops):
        if not isinstance(lp, LandingLoop):
            raise ValueError(f"MakeLandingLoopDiagram: loops[{k}] must be a "
                             f"LandingLoop, got {type(lp).__name__}")
        for name in _SHARED:
            if getattr(lp, name) != getattr(first, name):
                raise ValueError(f"MakeLandingLoopDiagram: loops[{k}].{name} "
                                 f"differs from loops[0].{name}; a batch "
                                 "shares it")
        if config_values(lp.simulator) != config_values(first.simulator):
            raise ValueError(f"MakeLandingLoopDiagram: loops[{k}].simulator "
                             "differs from loops[0].simulator; a batch "
                             "shares it")
        for name in _SHARED_SECTIONS:
            if getattr(lp.sections, name) != getattr(first.sections, name):
                raise ValueError(
                    f"MakeLandingLoopDiagram: loops[{k}].sections.{name} "
                    "differs from loops[0]'s; a batch shares it")
        a, b = lp.sections, first.sections
        if (a.imu is None) != (b.imu is None) or (
                a.imu is not None and a.imu.sigma != b.imu.sigma):
            raise ValueError(f"MakeLandingLoopDiagram: loops[{k}].sections."
                             "imu.sigma differs from loops[0]'s; a batch "
                             "shares it")
        faults.check_turbulence_shared(
            a.faults.turbulence, b.faults.turbulence,
            f"MakeLandingLoopDiagram: loops[{k}].sections")


def landing_loops(loop_or_list) -> list:
    """The loops of ``loop_or_list``: ``[loop]`` for one LandingLoop, else
    the list (a batch; checked to share what one diagram builds once)."""
    if isinstance(loop_or_list, LandingLoop):
        return [loop_or_list]
    if not isinstance(loop_or_list, (list, tuple)):
        raise ValueError("MakeLandingLoopDiagram: loop_or_list must be a "
                         "LandingLoop or a list of them, got "
                         f"{type(loop_or_list).__name__}")
    loops = list(loop_or_list)
    _check_shared(loops)
    return loops


def _xy_reference(loops) -> TrajectorySource:
    """TrajectorySource of every sample's (x, y) reference (its
    :func:`minimum_jerk_knots`, a cubic Hermite): rows x_0..x_n-1,
    y_0..y_n-1, then their rates and accelerations (n = 1: x, y, x', y',
    x'', y'')."""
    knots = [minimum_jerk_knots(lp.stored_xy, lp.estimate_xy,
                                lp.transfer_time, lp.duration)
             for lp in loops]
    ts = knots[0][0]
    vals = np.vstack([np.stack([k[1][r] for k in knots]) for r in (0, 1)])
    rates = np.vstack([np.stack([k[2][r] for k in knots]) for r in (0, 1)])
    return TrajectorySource(PiecewisePolynomial.CubicHermite(ts, vals, rates),
                            output_derivative_order=2)


def _AddVehicle(b, config, loops, n):
    """Plant B, the attitude-priority RotorMixer (each sample's rotor
    limits), at n > 1 the ``sample_frozen`` flags wired to both, and the
    sensor noise (each sample's stream); the same systems, names and
    wiring as the mission's ``AddVehicle`` at n = 1. Returns (plant, mixer,
    the state port the controller reads)."""
    s = loops[0].sections
    sections = [lp.sections.faults for lp in loops]
    plant = b.AddNamedSystem("plant", QuadrotorPlant(config, n=n))
    mixer = b.AddNamedSystem("mixer", RotorMixer(
        params=config.quad, n=n, limits=faults.rotor_limits(
            sections if n > 1 else sections[0], config.quad)))
    if n > 1:
        # The per-sample frozen flags (plants.width), set by the run loop:
        # a stopped sample holds its state and skips the mixer's fallback.
        mask = AddSampleMask(b, n)
        b.Connect(mask.get_output_port(), plant.GetInputPort(FROZEN_PORT))
        b.Connect(mask.get_output_port(), mixer.GetInputPort(FROZEN_PORT))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    if s.noise is None:
        return plant, mixer, plant.GetOutputPort("state")
    sensor = b.AddNamedSystem("sensor_noise", SensorNoise(
        params=s.noise.params("landing.noise"), n=n,
        seed=_seeds(loops, n)))
    b.Connect(plant.GetOutputPort("state"), sensor.GetInputPort("state"))
    return plant, mixer, sensor.GetOutputPort("measured_state")


def _seeds(loops, n):
    """The noise sources' ``seed``: the loop's at n = 1, one per sample."""
    seeds = [lp.sections.seed for lp in loops]
    return seeds[0] if n == 1 else seeds


def MakeLandingLoopDiagram(loop_or_list):
    """(diagram, handles) of one LandingLoop, or of a list of n of them
    (one diagram of width n, drake_quad.plants.width: every block the
    single loop's own system at width n, signals component-major, entry i
    of sample j at i n + j; the loops must share :data:`_SHARED`, the
    simulator, the sections of :data:`_SHARED_SECTIONS`, the IMU's sigma
    and the turbulence scales, else ValueError naming the field). Each
    sample has its own rotor limits, IMU bias, noise streams, Dryden
    heading and (x, y) reference; the Eq 4.85 descent is shared. handles:
    plant, controller and, at n = 1, the 0.02 s state ``log`` (a batch
    keeps each sample's logged altitudes in :func:`fly_landing`)."""
    loops = landing_loops(loop_or_list)
    n = len(loops)
    first = loops[0]
    s = first.sections
    config = PlantConfig(model="B", payload_attached=False)
    period = 1.0 / s.controller_rate
    b = DiagramBuilder()
    plant, mixer, measured = _AddVehicle(b, config, loops, n)
    lc = landing_controller_gains(s.landing_controller)
    ctrl = b.AddNamedSystem("landing_controller", AdrcController(
        n=n, plant_config=config, gains=lc.gains, landing=LandingAdrcGains(),
        position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
        period=period))
    b.Connect(measured, ctrl.GetInputPort("state"))
    if lc.altitude_imu is not None:
        imu = b.AddNamedSystem("accelerometer", Accelerometer(
            params=s.imu.params(period, "landing.imu"), n=n,
            seed=_seeds(loops, n),
            biases=[lp.sections.imu.bias for lp in loops]))
        b.Connect(plant.GetOutputPort("state"), imu.GetInputPort("state"))
        b.Connect(imu.GetOutputPort("acceleration"),
                  ctrl.GetInputPort("acceleration"))
    b.Connect(ctrl.GetOutputPort("U_command"), mixer.GetInputPort("U_command"))
    sections = [lp.sections.faults for lp in loops]
    wind = faults.AddWind(
        b, None if s.wind is None else s.wind.params("landing.wind"),
        sections if n > 1 else sections[0], mode_port=None, period=period,
        drag=config.quad.drag_translation, seed=_seeds(loops, n), n=n)
    if wind is not None:
        b.Connect(wind, plant.GetInputPort("wind"))

    # Reference (18 n): attitude zeros, the shared Eq 4.85 descent (at
    # n > 1 broadcast to every sample), each sample's x, x', x'', y, y',
    # y'': hover over the stored point, transfer to the estimate, descend.
    xy = b.AddNamedSystem("xy_reference", _xy_reference(loops))
    xy_split = b.AddNamedSystem("xy_split", Demultiplexer([n] * 6))
    b.Connect(xy.get_output_port(), xy_split.get_input_port())
    z = b.AddNamedSystem("z_reference", TrajectorySource(
        MakeLandingTrajectory(landing_profile_params(first),
                              duration=first.duration),
        output_derivative_order=2))
    z_out = z.get_output_port()
    if n > 1:
        z_all = b.AddNamedSystem("z_broadcast", MatrixGain(
            np.kron(np.eye(3), np.ones((n, 1)))))
        b.Connect(z_out, z_all.get_input_port())
        z_out = z_all.get_output_port()
    att = b.AddNamedSystem("attitude_reference",
                           ConstantVectorSource(np.zeros(9 * n)))
    mux = b.AddNamedSystem("reference", Multiplexer([9 * n, 3 * n]
                                                    + [n] * 6))
    b.Connect(att.get_output_port(), mux.get_input_port(0))
    b.Connect(z_out, mux.get_input_port(1))
    # The xy source's rows: x, y, x', y', x'', y'' (n each); the reference
    # wants x, x', x'', y, y', y''.
    for k, src in enumerate((0, 2, 4, 1, 3, 5)):
        b.Connect(xy_split.get_output_port(src), mux.get_input_port(2 + k))
    b.Connect(mux.get_output_port(), ctrl.GetInputPort("reference"))
    handles = {"plant": plant, "controller": ctrl}
    if n == 1:
        log = b.AddNamedSystem("state_log", VectorLogSink(12, _LOG_PERIOD))
        b.Connect(plant.GetOutputPort("state"), log.get_input_port())
        handles["log"] = log
    return b.Build(), handles


def _on_log_tick(t: float) -> bool:
    """Whether the state log samples at ``t`` (a multiple of its period)."""
    k = t / _LOG_PERIOD
    return abs(k - round(k)) < 1e-6


class _Touchdowns:
    """The landings' ``on_step`` (analysis.guard.run_samples), per sample
    still running: the first skid contact (below skid + 5 mm after the
    descent start: t, x, y, speed |z'|, tilt) and the stop ``"landed"``
    0.5 s after it. At n > 1 also each sample's altitude at the state
    log's times (last and least; the n = 1 diagram logs the state)."""

    def __init__(self, loop: LandingLoop, plant, plant_ctx, n: int):
        self.n = n
        self._x = plant_ctx.get_continuous_state_vector()
        self._skid = plant.config().quad.skid_height + 0.005
        self._start = loop.descent_start
        self.touch = [None] * n
        self._touch_t = np.full(n, np.inf)
        if n > 1:
            z = self.states()[6]
            self.z_last, self.z_min = z.copy(), z.copy()

    def states(self) -> np.ndarray:
        """The plants' states, (12, n)."""
        return self._x.value().reshape(12, self.n)

    def __call__(self, root, running):
        t = root.get_time()
        if self.n == 1:  # the single loop's hot path
            touch = self.touch[0]
            if touch is None:
                x = self._x.CopyToVector()
                if x[6] <= self._skid and t > self._start:
                    self.touch[0] = dict(t=t, x=x[8], y=x[10],
                                         speed=abs(x[7]),
                                         tilt=max(abs(x[0]), abs(x[2])))
                return None
            return {0: "landed"} if t > touch["t"] + 0.5 else None
        X = self.states()
        if _on_log_tick(t):
            self.log_altitudes(X[6], running)
        if t > self._start:
            low = running & np.isinf(self._touch_t) & (X[6] <= self._skid)
            for j in np.flatnonzero(low):
                x = X[:, j]
                self._touch_t[j] = t
                self.touch[j] = dict(
                    t=t, x=float(x[8]), y=float(x[10]),
                    speed=abs(float(x[7])),
                    tilt=max(abs(float(x[0])), abs(float(x[2]))))
        done = np.flatnonzero(running & (t > self._touch_t + 0.5))
        return {int(j): "landed" for j in done} if done.size else None

    def log_altitudes(self, z, samples) -> None:
        """Logs the altitudes ``z`` (n) of ``samples`` (an (n,) mask)."""
        self.z_last[samples] = z[samples]
        self.z_min[samples] = np.minimum(self.z_min[samples], z[samples])


def fly_landing(loop_or_list):
    """Builds and runs one LandingLoop, or a list of them as one diagram
    (:func:`MakeLandingLoopDiagram`), each hovering at rest over its stored
    point at t = 0, through the one run loop (analysis.guard.run_samples:
    per sample the guard, the first skid contact and the stop 0.5 s after
    it; a sample that ends while others run is frozen through the
    diagram's ``sample_frozen`` flags) until every sample has ended or
    ``duration``. Per sample a dict: ``touch`` (None or t, x, y, speed,
    tilt at the first contact), the guard ``result`` (GuardResult),
    ``final_altitude`` and ``min_altitude`` of its 0.02 s state log; at
    n = 1 also the ``log`` and the ``diagram``. One dict for a
    LandingLoop, a list for a list."""
    loops = landing_loops(loop_or_list)
    n = len(loops)
    diagram, h = MakeLandingLoopDiagram(loops)
    plant, ctrl = h["plant"], h["controller"]
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    x0 = [hover_state(altitude=lp.altitude, x=lp.stored_xy[0],
                      y=lp.stored_xy[1]) for lp in loops]
    plant.GetMyMutableContextFromRoot(ctx).SetContinuousState(
        stack_samples(x0))
    g = plant.config().quad.gravity
    ctrl.SetInitialEstimate(ctx, x0, [[0.0, 0.0, 0.0, -g]] * n)
    sections = [lp.sections.faults for lp in loops]
    faults.SetFaultInitialState(diagram, ctx,
                                sections[0] if n == 1 else sections)
    ApplySimulatorConfig(loops[0].simulator, sim)
    plant_ctx = plant.GetMyContextFromRoot(ctx)

    def state_of(_):
        return plant_ctx.get_continuous_state_vector().CopyToVector()

    steps = _Touchdowns(loops[0], plant, plant_ctx, n)
    results = run_samples(
        sim, loops[0].duration, state_of=state_of, n=n, on_step=steps,
        freeze=None if n == 1 else (
            lambda j: FreezeSamples(diagram, ctx, [j])))
    if n == 1:
        log = h["log"].FindLog(ctx)
        z = log.data()[6]
        return _flown(loop_or_list, [{
            "touch": steps.touch[0], "result": results[0],
            "final_altitude": float(z[-1]) if z.size else math.nan,
            "min_altitude": float(z.min()) if z.size else math.nan,
            "log": log, "diagram": diagram}])
    # A sample the guard stopped at a log time was logged there (its state
    # is held since: frozen, or the run ended with it).
    z = steps.states()[6]
    steps.log_altitudes(z, np.array([
        r.cause is not None and not r.cause.startswith("simulator_error")
        and _on_log_tick(r.final_time) for r in results]))
    return _flown(loop_or_list, [{
        "touch": steps.touch[j], "result": results[j],
        "final_altitude": float(steps.z_last[j]),
        "min_altitude": float(steps.z_min[j])} for j in range(n)])


def _flown(loop_or_list, flown: list):
    """One dict for a LandingLoop, the list for a list."""
    return flown[0] if isinstance(loop_or_list, LandingLoop) else flown


__all__ = ["LandingLoop", "MakeLandingLoopDiagram", "fly_landing",
           "landing_loops", "landing_profile_params", "minimum_jerk_knots"]
