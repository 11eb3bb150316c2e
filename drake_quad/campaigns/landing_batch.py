"""The retrieval landing of N samples as ONE Drake diagram (the batched
path of landing campaigns).

:func:`MakeLandingBatchDiagram` wires the batched blocks of the single
landing loop (drake_quad.campaigns.landing_loop): the plant (the same
``quadrotor_dynamics`` on (N,) arrays), the attitude-priority mixer with
each sample's rotor limits, the sampled landing ADRC (the same law and
ESO matrices), each sample's accelerometer (its bias, its noise stream),
sensor noise, Eq 3.26 wind plus its own Dryden filters (its heading, its
stationary initial state, its white-noise stream), its own (x, y)
reference (stored point -> camera estimate, the same cubic Hermite knots)
and the shared Eq 4.85 descent. The plant-side blocks are the single
loop's own systems at width N (drake_quad.plants.width: signals
component-major, entry i of sample j at i N + j).

:func:`fly_landing_batch` runs it under one monitor that applies, per
sample and per step, what the single loop's guard and ``on_step`` do:
the numerical guard (analysis.guard: a fault freezes that sample with its
cause), the first skid contact, the stop 0.5 s after it, and the state
log's altitude samples (every 0.02 s). A finished sample is frozen through the
context (drake_quad.plants.width: zero derivatives); the run ends when
every sample has.

Batch and single runs of the same seeds give the same rows (the noise
streams are per sample, drake_quad.plants.noise); the tolerance is stated
in tests/test_campaigns_landing_batch.py.
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
from pydrake.systems.framework import DiagramBuilder, EventStatus
from pydrake.systems.primitives import (
    ConstantVectorSource, Demultiplexer, MatrixGain, Multiplexer,
    TrajectorySource)
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.analysis.guard import (
    GuardResult, SimulationGuard, flagged_samples)
from drake_quad.campaigns.kinds import landing_row
from drake_quad.campaigns.landing_loop import (
    LandingLoop, landing_profile_params, minimum_jerk_knots)
from drake_quad.campaigns.mc_schema import MonteCarloConfig
from drake_quad.campaigns.sampling import landing_loop_for
from drake_quad.control.adrc import AdrcController
from drake_quad.control.gains import LandingAdrcGains, landing_controller_gains
from drake_quad.control.landing_profile import MakeLandingTrajectory
from drake_quad.mission import faults
from drake_quad.plants.disturbances import SensorNoise
from drake_quad.plants.imu import Accelerometer
from drake_quad.plants.mixer import RotorMixer
from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant, hover_state
from drake_quad.plants.width import FROZEN_PORT, AddSampleMask, FreezeSamples
from drake_quad.scenario.loading import config_values

# [s] the state log's period (landing_loop: VectorLogSink(12, 0.02)).
_LOG_PERIOD = 0.02

# What every loop of one batch shares (the batch builds it once).
_SHARED = ("altitude", "transfer_time", "descent_start", "duration")
_SHARED_SECTIONS = ("wind", "noise", "landing_controller", "landing_beta",
                    "landing_c", "landing_final_height", "controller_rate")


def _check_shared(loops) -> None:
    if not loops:
        raise ValueError("landing batch: loops must hold at least one "
                         "LandingLoop")
    first = loops[0]
    for k, lp in enumerate(loops):
        if not isinstance(lp, LandingLoop):
            raise ValueError(f"landing batch: loops[{k}] must be a "
                             f"LandingLoop, got {type(lp).__name__}")
        for name in _SHARED:
            if getattr(lp, name) != getattr(first, name):
                raise ValueError(f"landing batch: loops[{k}].{name} differs "
                                 f"from loops[0].{name}; a batch shares it")
        if config_values(lp.simulator) != config_values(first.simulator):
            raise ValueError(f"landing batch: loops[{k}].simulator differs "
                             "from loops[0].simulator; a batch shares it")
        for name in _SHARED_SECTIONS:
            if getattr(lp.sections, name) != getattr(first.sections, name):
                raise ValueError(
                    f"landing batch: loops[{k}].sections.{name} differs "
                    f"from loops[0]'s; a batch shares it")
        a, b = lp.sections, first.sections
        if (a.imu is None) != (b.imu is None) or (
                a.imu is not None and a.imu.sigma != b.imu.sigma):
            raise ValueError(f"landing batch: loops[{k}].sections.imu.sigma "
                             "differs from loops[0]'s; a batch shares it")
        if not faults.turbulence_shared(a.faults.turbulence,
                                        b.faults.turbulence):
            raise ValueError(f"landing batch: loops[{k}].sections.faults."
                             "turbulence (speed, altitude, advection) "
                             "differs from loops[0]'s; a batch shares it")


def _xy_reference(loops):
    """TrajectorySource of every sample's (x, y) reference: rows x_0..x_N-1,
    y_0..y_N-1 (the single loop's cubic Hermite knots per sample)."""
    knots = [minimum_jerk_knots(lp.stored_xy, lp.estimate_xy,
                                lp.transfer_time, lp.duration)
             for lp in loops]
    ts = knots[0][0]
    vals = np.vstack([np.stack([k[1][r] for k in knots]) for r in (0, 1)])
    rates = np.vstack([np.stack([k[2][r] for k in knots]) for r in (0, 1)])
    return TrajectorySource(PiecewisePolynomial.CubicHermite(ts, vals, rates),
                            output_derivative_order=2)


def MakeLandingBatchDiagram(loops: list):
    """(diagram, handles) of the landing ``loops`` (one batch; they must
    share :data:`_SHARED` and the sections of :data:`_SHARED_SECTIONS`).
    handles: plant, controller."""
    _check_shared(loops)
    n = len(loops)
    first = loops[0]
    s = first.sections
    seeds = [lp.sections.seed for lp in loops]
    config = PlantConfig(model="B", payload_attached=False)
    period = 1.0 / s.controller_rate
    b = DiagramBuilder()
    sections = [lp.sections.faults for lp in loops]
    plant = b.AddNamedSystem("plant", QuadrotorPlant(config, n=n))
    mixer = b.AddNamedSystem("mixer", RotorMixer(
        params=config.quad, n=n,
        limits=faults.rotor_limits(sections, config.quad)))
    # The per-sample frozen flags (plants.width), set by the run loop: a
    # stopped sample holds its state and skips the mixer's fallback.
    mask = AddSampleMask(b, n)
    b.Connect(mask.get_output_port(), plant.GetInputPort(FROZEN_PORT))
    b.Connect(mask.get_output_port(), mixer.GetInputPort(FROZEN_PORT))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    measured = plant.GetOutputPort("state")
    if s.noise is not None:
        sensor = b.AddNamedSystem("sensor_noise", SensorNoise(
            params=s.noise.params("landing.noise"), seed=seeds, n=n))
        b.Connect(measured, sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("measured_state")
    lc = landing_controller_gains(s.landing_controller)
    ctrl = b.AddNamedSystem("landing_controller", AdrcController(
        n=n, plant_config=config, gains=lc.gains, landing=LandingAdrcGains(),
        position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
        period=period))
    b.Connect(measured, ctrl.GetInputPort("state"))
    if lc.altitude_imu is not None:
        imu = b.AddNamedSystem("accelerometer", Accelerometer(
            params=s.imu.params(period, "landing.imu"), seed=seeds, n=n,
            biases=[lp.sections.imu.bias for lp in loops]))
        b.Connect(plant.GetOutputPort("state"), imu.GetInputPort("state"))
        b.Connect(imu.GetOutputPort("acceleration"),
                  ctrl.GetInputPort("acceleration"))
    b.Connect(ctrl.GetOutputPort("U_command"),
              mixer.GetInputPort("U_command"))
    wind = faults.AddWind(
        b, None if s.wind is None else s.wind.params("landing.wind"),
        sections, mode_port=None, period=period,
        drag=config.quad.drag_translation, seed=seeds, n=n)
    if wind is not None:
        b.Connect(wind, plant.GetInputPort("wind"))

    # Reference (18 N): attitude zeros, the shared Eq 4.85 descent
    # broadcast to every sample, each sample's x, x', x'', y, y', y''.
    xy = b.AddNamedSystem("xy_reference", _xy_reference(loops))
    xy_split = b.AddNamedSystem("xy_split", Demultiplexer([n] * 6))
    b.Connect(xy.get_output_port(), xy_split.get_input_port())
    z = b.AddNamedSystem("z_reference", TrajectorySource(
        MakeLandingTrajectory(landing_profile_params(first),
                              duration=first.duration),
        output_derivative_order=2))
    z_all = b.AddNamedSystem("z_broadcast", MatrixGain(
        np.kron(np.eye(3), np.ones((n, 1)))))
    b.Connect(z.get_output_port(), z_all.get_input_port())
    att = b.AddNamedSystem("attitude_reference",
                           ConstantVectorSource(np.zeros(9 * n)))
    mux = b.AddNamedSystem("reference", Multiplexer([9 * n, 3 * n]
                                                    + [n] * 6))
    b.Connect(att.get_output_port(), mux.get_input_port(0))
    b.Connect(z_all.get_output_port(), mux.get_input_port(1))
    for k, src in enumerate((0, 2, 4, 1, 3, 5)):
        b.Connect(xy_split.get_output_port(src), mux.get_input_port(2 + k))
    b.Connect(mux.get_output_port(), ctrl.GetInputPort("reference"))
    return b.Build(), {"plant": plant, "controller": ctrl}


class _BatchMonitor:
    """Per sample, what the single loop's guard and on_step do at each
    step (landing_loop.fly_landing): guard first, then the first skid
    contact below skid + 5 mm after the descent start, then the stop
    0.5 s after it; the altitude log every 0.02 s up to the stop."""

    def __init__(self, loops, plant, plant_ctx, freeze):
        self.n = len(loops)
        self.plant, self.plant_ctx = plant, plant_ctx
        self._freeze = freeze
        self.guard = SimulationGuard(state_of=lambda _: None)
        self.skid = plant.config().quad.skid_height
        self.landing_start = loops[0].descent_start
        self.active = np.ones(self.n, dtype=bool)
        self.touch = [None] * self.n
        self.touch_t = np.full(self.n, np.inf)
        self.cause = [None] * self.n
        self.fault_time = [None] * self.n
        self.stop_reason = [None] * self.n
        self.final_time = np.full(self.n, loops[0].duration)
        x0 = self.states()
        self.z_last = x0[6].copy()
        self.z_min = x0[6].copy()

    def states(self) -> np.ndarray:
        return self.plant_ctx.get_continuous_state_vector().value() \
            .reshape(12, self.n)

    def _finish(self, j, t, reason=None, cause=None):
        self.active[j] = False
        self._freeze(j)
        self.final_time[j] = t
        self.stop_reason[j], self.cause[j] = reason, cause
        if cause is not None:
            self.fault_time[j] = t

    def __call__(self, root):
        t = root.get_time()
        X = self.states()
        act = self.active
        for j in np.flatnonzero(flagged_samples(self.guard.limits, X) & act):
            cause = self.guard.check(X[:, j].tolist())
            if cause is not None:
                self._finish(j, t, cause=cause)
        k = t / _LOG_PERIOD
        if abs(k - round(k)) < 1e-6:
            # The log samples this step (also the stopping one).
            logged = act | (self.final_time == t)
            self.z_last[logged] = X[6, logged]
            self.z_min[logged] = np.minimum(self.z_min[logged], X[6, logged])
        if t > self.landing_start:
            low = act & np.isinf(self.touch_t) & (X[6] <= self.skid + 0.005)
            for j in np.flatnonzero(low):
                x = X[:, j]
                self.touch_t[j] = t
                self.touch[j] = dict(
                    t=t, x=float(x[8]), y=float(x[10]),
                    speed=abs(float(x[7])),
                    tilt=max(abs(float(x[0])), abs(float(x[2]))))
        for j in np.flatnonzero(act & (t > self.touch_t + 0.5)):
            self._finish(j, t, reason="landed")
        if not self.active.any():
            return EventStatus.ReachedTermination(self.plant, "all_done")
        return EventStatus.Succeeded()

    def results(self) -> list:
        return [{"touch": self.touch[j],
                 "result": GuardResult(
                     cause=self.cause[j], fault_time=self.fault_time[j],
                     stop_reason=self.stop_reason[j],
                     final_time=float(self.final_time[j])),
                 "final_altitude": float(self.z_last[j]),
                 "min_altitude": float(self.z_min[j])}
                for j in range(self.n)]


def fly_landing_batch(loops: list) -> list:
    """Builds and runs the batch of ``loops`` (each hovering at rest over
    its stored point at t = 0); one dict per loop: ``touch``, the guard
    ``result`` (GuardResult), ``final_altitude`` and ``min_altitude`` of
    its 0.02 s state log (as landing_loop.fly_landing)."""
    diagram, h = MakeLandingBatchDiagram(loops)
    plant, ctrl = h["plant"], h["controller"]
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    x0 = np.stack([hover_state(altitude=lp.altitude, x=lp.stored_xy[0],
                               y=lp.stored_xy[1]) for lp in loops], axis=1)
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    pctx.SetContinuousState(x0.ravel())
    ctrl.SetInitialEstimate(ctx, x0.T, np.tile(
        [0.0, 0.0, 0.0, -plant.config().quad.gravity], (len(loops), 1)))
    faults.SetFaultInitialState(diagram, ctx,
                                [lp.sections.faults for lp in loops])
    ApplySimulatorConfig(loops[0].simulator, sim)
    monitor = _BatchMonitor(loops, plant, plant.GetMyContextFromRoot(ctx),
                            lambda j: FreezeSamples(diagram, ctx, [j]))
    sim.set_monitor(monitor)
    try:
        sim.AdvanceTo(loops[0].duration)
    except RuntimeError as e:  # the integrator threw: every open sample
        msg = str(e).splitlines()[0][:200]
        for j in np.flatnonzero(monitor.active):
            monitor._finish(j, ctx.get_time(),
                            cause=f"simulator_error: {msg}")
    return monitor.results()


def run_landing_batch(config: MonteCarloConfig, samples: list) -> list:
    """The result rows of the landing ``samples`` (drawn dicts), flown as
    one batch; the same rows as kinds.run_landing_sample per sample (to
    the tolerance of the batch test). ``wall_time`` is the batch's wall
    time shared out evenly."""
    wall = time.perf_counter()
    flown = fly_landing_batch([landing_loop_for(config, s) for s in samples])
    rows = [landing_row(config, s, f["touch"], f["result"],
                        final_altitude=f["final_altitude"],
                        min_altitude=f["min_altitude"])
            for s, f in zip(samples, flown)]
    share = (time.perf_counter() - wall) / max(len(rows), 1)
    for r in rows:
        r["wall_time"] = share
        r["batch_size"] = len(rows)
    return rows


__all__ = ["MakeLandingBatchDiagram", "fly_landing_batch",
           "run_landing_batch"]
