"""Seeded Monte Carlo robustness campaigns.

A campaign file (``diagrams/mc_<name>.yaml``) is a :class:`MonteCarloConfig`.
Sample ``i`` has the seed ``sample_seed(config.seed, i)``; everything random
about it (capsule position, stored-position error, vision error, Dryden
heading and noise, sensor noise, mass/inertia factors, rotor limit) is drawn
from that seed alone by :func:`draw_sample`, so ``--replay SEED`` rebuilds and
re-runs exactly the same sample.

Kinds of closed loop (``kind``):

- ``landing``: the retrieval landing of Section 5.2.2 after the visual
  refinement: Plant B without the capsule (1.8 kg, mass/inertia perturbed in
  the plant's numeric parameters, the controller keeps the nominal model),
  rotor mixer with a perturbed speed limit, landing ADRC (Table 6.4 ESO on
  altitude, Table 6.3 elsewhere, 100 Hz, position loop Eq 4.44-4.45) fed by
  noisy measurements (sigma_z = 0.14 m, Table 6.1), wind = Eq 3.26 sinusoid
  + Dryden turbulence. The vehicle hovers at 5 m over the *stored* position
  (capsule - epsilon, |epsilon| <= 1.5 m), moves by a minimum-jerk transfer
  to the camera's capsule estimate (capsule + vision error), then descends
  along Eq 4.85. Camera and supervisor are not simulated in this kind.
- ``mission``: the whole deploy-and-retrieve mission of H5's
  ``drake_quad.mission`` (supervisor, camera in the loop, capsule physics):
  ``MakeMissionDiagram`` of the base mission (``mission: short|default``)
  with the sample's survey point, stored-position error, seed (noise), wind
  sinusoid and sigma_z; mass and inertia perturbed in the plant's numeric
  parameters; Dryden turbulence and the rotor limit enter through
  :mod:`~drake_quad.campaigns.mission_variants` (MakeMissionDiagram's
  factory hooks).
- ``faults``: the deterministic fault scenarios of :data:`FAULTS` on the
  mission, each with the safe mode it must end in.

Outcome of a landing sample: ``success`` (touched down within the zone of
reach, zeta = 0.12 m, Eq 5.1, without a crash), ``miss`` (touched down
outside it), ``crash`` (numerical/divergence guard fault, or touchdown
faster than ``crash_speed``), ``timeout`` (no touchdown within the
duration). A mission sample: ``success`` (mission report success: deployed,
retrieved, back at base), ``safe_abort`` (the supervisor aborted and landed
at base), ``crash``, ``incomplete`` (neither DONE nor ABORTED in time).
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import pathlib
import re
import time
from dataclasses import dataclass, field

import numpy as np

from drake_quad.campaigns.config import (
    check_choice, check_int, check_number, from_mapping, load_yaml)
from drake_quad.campaigns.statistics import distribution_summary, rate_summary

ZONE_OF_REACH = 0.12  # [m] zeta, Eq 5.1
KINDS = ("landing", "mission", "faults")


def _range_pair(owner, name, v, lo, hi):
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"{owner}.{name} must be [low, high], got {v!r}")
    for i, x in enumerate(v):
        check_number(owner, f"{name}[{i}]", x, lo, hi)
    if v[1] < v[0]:
        raise ValueError(f"{owner}.{name} = {list(v)!r}: high must be >= low")


@dataclass(frozen=True, kw_only=True)
class DrydenSection:
    """Dryden turbulence (MIL-F-8785C low altitude); see campaigns.turbulence."""
    enabled: bool = False
    # [m/s] wind speed at 20 ft (light: 15 kt = 7.72 m/s).
    wind_speed_20ft: float = 7.716666
    # [m] reference altitude of the scale lengths.
    altitude: float = 5.0
    # [m/s] minimum advection speed; null: mean wind at altitude.
    min_advection_speed: float | None = None

    def __post_init__(self):
        o = "wind.dryden"
        if not isinstance(self.enabled, bool):
            raise ValueError(f"{o}.enabled must be true or false")
        check_number(o, "wind_speed_20ft", self.wind_speed_20ft, 0.0, 30.0)
        check_number(o, "altitude", self.altitude, 0.0, 300.0, lo_open=True)
        if self.min_advection_speed is not None:
            check_number(o, "min_advection_speed", self.min_advection_speed,
                         0.0, 100.0, lo_open=True)


@dataclass(frozen=True, kw_only=True)
class WindSection:
    """Eq 3.26 sinusoid (Section 6.4.2 values) plus optional Dryden."""
    sinusoid: bool = True
    # [m/s^2 or rad/s^2] per row (phi, theta, psi, z, x, y).
    alpha: tuple = (0.1,) * 6
    beta: tuple = (0.25,) * 6
    # [rad/s]
    frequency: float = 2.0
    dryden: DrydenSection = field(default_factory=DrydenSection)

    def __post_init__(self):
        o = "wind"
        if not isinstance(self.sinusoid, bool):
            raise ValueError(f"{o}.sinusoid must be true or false")
        for name in ("alpha", "beta"):
            v = getattr(self, name)
            if len(v) != 6:
                raise ValueError(f"{o}.{name} must have 6 entries (phi, "
                                 f"theta, psi, z, x, y), got {len(v)}")
            for i, a in enumerate(v):
                check_number(o, f"{name}[{i}]", a, -5.0, 5.0)
        check_number(o, "frequency", self.frequency, 0.0, 100.0)


@dataclass(frozen=True, kw_only=True)
class MonteCarloConfig:
    """A Monte Carlo campaign (``diagrams/mc_<name>.yaml``)."""
    # One line: what the campaign checks.
    description: str = ""
    # Closed loop: "landing" (see module doc).
    kind: str = "landing"
    # Number of samples (the CLI's --n overrides).
    n: int = 20
    # Base seed; sample i has seed sample_seed(seed, i).
    seed: int = 0
    # Worker processes.
    workers: int = 2
    # [s] longest simulated time of one sample.
    duration: float = 20.0
    # [m] hover altitude before the descent.
    altitude: float = 5.0
    # [m] capsule position ranges [low, high].
    capsule_x: tuple = (-2.0, 2.0)
    capsule_y: tuple = (-2.0, 2.0)
    # [m] radius of the stored-position error epsilon (uniform in the disc).
    position_error_max: float = 1.5
    # [m] standard deviation per axis of the camera's capsule estimate.
    vision_sigma: float = 0.02
    # [m] sensor noise sigma on z (Table 6.1); other states noise-free.
    noise_sigma_z: float = 0.14
    # [-] relative half-range of the plant's mass and of each inertia.
    mass_variation: float = 0.1
    inertia_variation: float = 0.1
    # [-] range of the rotor speed limit as a fraction of the nominal 700 rad/s.
    rotor_limit: tuple = (1.0, 1.0)
    wind: WindSection = field(default_factory=WindSection)
    # [s] minimum-jerk transfer to the capsule estimate; [s] landing start.
    transfer_time: float = 4.0
    landing_start: float = 6.0
    # Eq 4.85: beta [1/s], c [-], final height [m].
    landing_beta: float = 1.0
    landing_c: float = 5.0
    # (0.05 m: why, at SupervisorParams.landing_final_height)
    landing_final_height: float = 0.05
    # [m] zone of reach zeta (Eq 5.1).
    zone_radius: float = ZONE_OF_REACH
    # Landing ADRC (control.gains.LANDING_CONTROLLERS): "gust_rejecting"
    # or "thesis" (Table 6.3 as printed, PD position loop). Mission kinds
    # pass it to the mission scenario.
    landing_controller: str = "imu_aided"
    # Accelerometer of the imu_aided controller: [m/s^2] noise sigma per
    # sample and axis; [m/s^2] each sample draws a constant bias per axis
    # uniformly in [-imu_bias_max, imu_bias_max].
    imu_sigma: float = 0.1
    imu_bias_max: float = 0.1
    # [m/s] touchdown faster than this counts as a crash.
    crash_speed: float = 1.5
    # [s] fixed integration step (landing kind; the mission kind uses the
    # mission scenario's simulator settings).
    time_step: float = 0.005
    # Mission kind: the base mission, "short" (drake_quad.mission.scenario.
    # short_scenario) or "default" (MissionScenario()); the survey point is
    # drawn from capsule_x/capsule_y.
    mission: str = "short"
    # Faults kind: the fault scenarios to run (names of FAULTS; empty: all).
    faults: tuple = ()
    # Mission/faults kinds: "scenario" keeps the mission scenario's
    # integrator (fixed-step RK2 at 10 ms); "rk3_error_controlled" uses RK3
    # with error control (accuracy 1e-3, steps <= 10 ms). The fixed 10 ms
    # step is unstable in hard skid contact (the contact's tilt/lateral
    # damping scales with the normal load, h * 2 w_tilt * load > 2 at
    # load > 3.3): rough touchdowns in turbulence then blow up, which the
    # guard reports as diverged_velocity; the error-controlled run of the
    # same sample does not.
    mission_integrator: str = "scenario"

    def __post_init__(self):
        o = "montecarlo"
        check_choice(o, "kind", self.kind, KINDS)
        if not isinstance(self.description, str):
            raise ValueError(f"{o}.description must be a string")
        check_int(o, "n", self.n, 1, 100000)
        check_int(o, "seed", self.seed, 0, 2**32 - 1)
        check_int(o, "workers", self.workers, 0, 256)
        check_number(o, "duration", self.duration, 1.0, 1000.0)
        check_number(o, "altitude", self.altitude, 1.0, 20.0)
        _range_pair(o, "capsule_x", self.capsule_x, -100.0, 100.0)
        _range_pair(o, "capsule_y", self.capsule_y, -100.0, 100.0)
        check_number(o, "position_error_max", self.position_error_max, 0.0,
                     5.0)
        check_number(o, "vision_sigma", self.vision_sigma, 0.0, 1.0)
        check_number(o, "noise_sigma_z", self.noise_sigma_z, 0.0, 1.0)
        check_number(o, "mass_variation", self.mass_variation, 0.0, 0.5)
        check_number(o, "inertia_variation", self.inertia_variation, 0.0, 0.5)
        _range_pair(o, "rotor_limit", self.rotor_limit, 0.5, 1.5)
        check_number(o, "transfer_time", self.transfer_time, 0.1, 100.0)
        check_number(o, "landing_start", self.landing_start, 0.0, 500.0)
        if self.landing_start < self.transfer_time:
            raise ValueError(f"{o}.landing_start = {self.landing_start!r} "
                             f"must be >= transfer_time = "
                             f"{self.transfer_time!r}")
        check_number(o, "landing_beta", self.landing_beta, 0.05, 20.0)
        check_number(o, "landing_c", self.landing_c, 0.0, 50.0)
        check_number(o, "landing_final_height", self.landing_final_height,
                     0.0, 0.25, lo_open=True)
        check_number(o, "zone_radius", self.zone_radius, 0.0, 1.0,
                     lo_open=True)
        check_number(o, "crash_speed", self.crash_speed, 0.1, 20.0)
        check_number(o, "imu_sigma", self.imu_sigma, 0.0, 10.0,
                     lo_open=False)
        check_number(o, "imu_bias_max", self.imu_bias_max, 0.0, 5.0,
                     lo_open=False)
        check_number(o, "time_step", self.time_step, 1e-4, 0.01)
        check_choice(o, "mission", self.mission, ("short", "default"))
        from drake_quad.control.gains import LANDING_CONTROLLERS
        check_choice(o, "landing_controller", self.landing_controller,
                     LANDING_CONTROLLERS)
        check_choice(o, "mission_integrator", self.mission_integrator,
                     ("scenario", "rk3_error_controlled"))
        for i, f in enumerate(self.faults):
            check_choice(o, f"faults[{i}]", f, sorted(FAULTS))
        if self.landing_start >= self.duration:
            raise ValueError(f"{o}.landing_start = {self.landing_start!r} "
                             f"must be < duration = {self.duration!r}")
        # The maximum rotor speed must still hover the heaviest vehicle.
        from drake_quad.plants.parameters import QuadrotorParams
        q = QuadrotorParams()
        m = (q.mass + 0.2) * (1 + self.mass_variation)
        w_min = q.hover_rotor_speed(m) / q.max_rotor_speed * 1.2
        if self.rotor_limit[0] < w_min:
            raise ValueError(
                f"{o}.rotor_limit[0] = {self.rotor_limit[0]!r} cannot hover "
                f"the heaviest vehicle with margin; allowed range: >= "
                f"{w_min:.3f}")


def load_montecarlo(filename) -> MonteCarloConfig:
    return montecarlo_from_dict(load_yaml(filename))


def montecarlo_from_dict(data) -> MonteCarloConfig:
    return from_mapping(MonteCarloConfig, data, "montecarlo")


# --------------------------------------------------------------------------
# Samples


def sample_seed(base_seed: int, index: int) -> int:
    """The seed of sample ``index``: independent streams from one base."""
    return int(np.random.SeedSequence([int(base_seed), int(index)])
               .generate_state(1)[0])


def draw_sample(config: MonteCarloConfig, seed: int) -> dict:
    """Everything random about one sample, from its seed alone."""
    rng = np.random.default_rng(seed)
    cx = rng.uniform(*config.capsule_x)
    cy = rng.uniform(*config.capsule_y)
    r = config.position_error_max * math.sqrt(rng.uniform())
    a = rng.uniform(0.0, 2.0 * math.pi)
    vx, vy = rng.normal(0.0, config.vision_sigma, 2) if \
        config.vision_sigma > 0 else (0.0, 0.0)
    mv, iv = config.mass_variation, config.inertia_variation
    return {
        "seed": int(seed),
        "capsule_x": float(cx), "capsule_y": float(cy),
        # epsilon = (x, y) - (x*, y*) (5.2.2): stored point = capsule - eps.
        "eps_x": float(r * math.cos(a)), "eps_y": float(r * math.sin(a)),
        "vision_dx": float(vx), "vision_dy": float(vy),
        "mass_factor": float(rng.uniform(1 - mv, 1 + mv)),
        "inertia_factor_x": float(rng.uniform(1 - iv, 1 + iv)),
        "inertia_factor_y": float(rng.uniform(1 - iv, 1 + iv)),
        "inertia_factor_z": float(rng.uniform(1 - iv, 1 + iv)),
        "rotor_limit_factor": float(rng.uniform(*config.rotor_limit)),
        "dryden_heading": float(rng.uniform(0.0, 2.0 * math.pi)),
        # Drake's RandomGenerator seed (noise sources) and the Dryden
        # filters' stationary initial state.
        "drake_seed": int(rng.integers(0, 2**31 - 1)),
        "dryden_state_seed": int(rng.integers(0, 2**31 - 1)),
        # Accelerometer bias per axis (drawn last: the draws above keep
        # their values for a given seed).
        "imu_bias_x": float(rng.uniform(-1.0, 1.0) * config.imu_bias_max),
        "imu_bias_y": float(rng.uniform(-1.0, 1.0) * config.imu_bias_max),
        "imu_bias_z": float(rng.uniform(-1.0, 1.0) * config.imu_bias_max),
    }


def imu_bias(sample: dict) -> tuple:
    """(bx, by, bz) [m/s^2] of a sample (zero for rows without them)."""
    return tuple(float(sample.get(f"imu_bias_{a}", 0.0)) for a in "xyz")


def _minimum_jerk_xy(p0, p1, T, t_end):
    """PiecewisePolynomial of (x, y) from p0 to p1 over [0, T], then held."""
    from pydrake.trajectories import PiecewisePolynomial

    from drake_quad.mission.supervisor import quintic
    ts = np.linspace(0.0, T, 41)
    vals, rates = [], []
    for t in ts:
        v, dv, _ = quintic(p0, p1, t, T)
        vals.append(v)
        rates.append(dv)
    ts = np.append(ts, max(t_end, T + 1.0))
    vals.append(np.asarray(p1, float))
    rates.append(np.zeros(2))
    return PiecewisePolynomial.CubicHermite(
        ts, np.array(vals).T, np.array(rates).T)


def build_landing_sample(config: MonteCarloConfig, sample: dict):
    """(diagram, handles) of one landing sample."""
    from pydrake.systems.framework import DiagramBuilder
    from pydrake.systems.primitives import (
        Adder, ConstantVectorSource, Demultiplexer, Multiplexer,
        TrajectorySource, VectorLogSink)

    from drake_quad.campaigns.turbulence import DrydenParams, DrydenTurbulence
    from drake_quad.control.adrc import AdrcController
    from drake_quad.control.gains import (
        LandingAdrcGains, landing_controller_gains)
    from drake_quad.control.landing_profile import (
        LandingProfileParams, MakeLandingTrajectory)
    from drake_quad.mission.supervisor import landing_gamma
    from drake_quad.plants.disturbances import (
        NoiseParams, SensorNoise, SinusoidalWind, WindParams)
    from drake_quad.plants.imu import Accelerometer, ImuParams
    from drake_quad.plants.mixer import RotorMixer
    from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant

    nominal = PlantConfig(model="B", payload_attached=False)
    quad = dataclasses.replace(
        nominal.quad, max_rotor_speed=nominal.quad.max_rotor_speed
        * sample["rotor_limit_factor"])
    b = DiagramBuilder()
    plant = b.AddNamedSystem("plant", QuadrotorPlant(nominal))
    mixer = b.AddNamedSystem("mixer", RotorMixer(params=quad))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    sigma = (0.0,) * 6 + (config.noise_sigma_z,) + (0.0,) * 5
    noise = b.AddNamedSystem("sensor_noise", SensorNoise(
        params=NoiseParams(sigma=sigma, sampling_interval=0.01)))
    b.Connect(plant.GetOutputPort("state"), noise.GetInputPort("state"))
    lc = landing_controller_gains(config.landing_controller)
    ctrl = b.AddNamedSystem("landing_controller", AdrcController(
        plant_config=nominal, gains=lc.gains, landing=LandingAdrcGains(),
        position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
        period=0.01))
    b.Connect(noise.GetOutputPort("measured_state"),
              ctrl.GetInputPort("state"))
    if lc.altitude_imu is not None:
        imu = b.AddNamedSystem("accelerometer", Accelerometer(
            params=ImuParams(sigma=(config.imu_sigma,) * 3,
                             bias=imu_bias(sample), period=0.01)))
        b.Connect(plant.GetOutputPort("state"), imu.GetInputPort("state"))
        b.Connect(imu.GetOutputPort("acceleration"),
                  ctrl.GetInputPort("acceleration"))
    b.Connect(ctrl.GetOutputPort("U_command"), mixer.GetInputPort("U_command"))

    # Wind: Eq 3.26 + Dryden, summed.
    w = config.wind
    sources = []
    if w.sinusoid:
        sources.append(b.AddNamedSystem("wind_sinusoid", SinusoidalWind(
            params=WindParams(alpha=tuple(w.alpha), beta=tuple(w.beta),
                              frequency=w.frequency))))
    dryden = None
    if w.dryden.enabled:
        dryden = b.AddNamedSystem("wind_dryden", DrydenTurbulence(
            params=DrydenParams(
                wind_speed_20ft=w.dryden.wind_speed_20ft,
                altitude=w.dryden.altitude,
                min_advection_speed=w.dryden.min_advection_speed,
                heading=sample["dryden_heading"])))
        sources.append(dryden)
    if sources:
        adder = b.AddNamedSystem("wind", Adder(len(sources), 6))
        for i, s in enumerate(sources):
            b.Connect(s.GetOutputPort("wind"), adder.get_input_port(i))
        b.Connect(adder.get_output_port(), plant.GetInputPort("wind"))

    # Reference: hover over the stored point, transfer to the estimate,
    # descend along Eq 4.85.
    stored = (sample["capsule_x"] - sample["eps_x"],
              sample["capsule_y"] - sample["eps_y"])
    estimate = (sample["capsule_x"] + sample["vision_dx"],
                sample["capsule_y"] + sample["vision_dy"])
    xy = b.AddNamedSystem("xy_reference", TrajectorySource(
        _minimum_jerk_xy(stored, estimate, config.transfer_time,
                         config.duration), output_derivative_order=2))
    xy_split = b.AddNamedSystem("xy_split", Demultiplexer([1] * 6))
    b.Connect(xy.get_output_port(), xy_split.get_input_port())
    profile = LandingProfileParams(
        alpha=config.altitude, beta=config.landing_beta, c=config.landing_c,
        gamma=landing_gamma(config.altitude, config.landing_final_height),
        start_time=config.landing_start)
    z = b.AddNamedSystem("z_reference", TrajectorySource(
        MakeLandingTrajectory(profile, duration=config.duration),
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
    diagram = b.Build()
    return diagram, {"plant": plant, "controller": ctrl, "dryden": dryden,
                     "log": log, "stored": stored}


def perturbed_parameters(plant, sample: dict) -> np.ndarray:
    """The plant's parameter vector with mass and inertia scaled."""
    from drake_quad.plants.quadrotor import P
    p = plant.config().parameter_vector().copy()
    for suffix in ("0", "1"):
        p[P["m" + suffix]] *= sample["mass_factor"]
        p[P["Ixx" + suffix]] *= sample["inertia_factor_x"]
        p[P["Iyy" + suffix]] *= sample["inertia_factor_y"]
        p[P["Izz" + suffix]] *= sample["inertia_factor_z"]
    return p


def run_landing_sample(config: MonteCarloConfig, sample: dict, *,
                       keep_log: bool = False) -> dict:
    """Simulates one sample; returns its result row (with ``keep_log`` also
    the logged true state: ``log_times`` (n,), ``log_states`` (12, n))."""
    from pydrake.common import RandomGenerator
    from pydrake.systems.analysis import (
        ApplySimulatorConfig, Simulator, SimulatorConfig)
    from pydrake.systems.framework import EventStatus

    from drake_quad.campaigns.runner import SimulationGuard
    from drake_quad.plants.quadrotor import hover_state
    wall = time.perf_counter()
    diagram, h = build_landing_sample(config, sample)
    plant, ctrl = h["plant"], h["controller"]
    sim = Simulator(diagram)
    ctx = sim.get_mutable_context()
    diagram.SetRandomContext(ctx, RandomGenerator(sample["drake_seed"]))
    pctx = plant.GetMyMutableContextFromRoot(ctx)
    pctx.get_mutable_numeric_parameter(0).SetFromVector(
        perturbed_parameters(plant, sample))
    x0 = hover_state(altitude=config.altitude, x=h["stored"][0],
                     y=h["stored"][1])
    pctx.SetContinuousState(x0)
    g = plant.config().quad.gravity
    ctrl.SetInitialEstimate(ctx, x0, [0.0, 0.0, 0.0, -g])
    if h["dryden"] is not None:
        h["dryden"].SetStationaryState(
            h["dryden"].GetMyMutableContextFromRoot(ctx),
            np.random.default_rng(sample["dryden_state_seed"]))
    ApplySimulatorConfig(SimulatorConfig(
        integration_scheme="runge_kutta2", max_step_size=config.time_step,
        use_error_control=False), sim)
    guard = SimulationGuard(state_of=lambda c: plant.GetMyContextFromRoot(c)
                            .get_continuous_state_vector().CopyToVector())
    skid = plant.config().quad.skid_height
    touch = {}

    def monitor(root):
        x = plant.GetMyContextFromRoot(root).get_continuous_state_vector() \
            .CopyToVector()
        cause = guard.check(x.tolist())
        t = root.get_time()
        if cause is not None:
            guard.cause, guard.fault_time = cause, t
            return EventStatus.ReachedTermination(diagram, cause)
        if not touch and x[6] <= skid + 0.005 and t > config.landing_start:
            touch.update(t=t, x=x[8], y=x[10], speed=abs(x[7]),
                         tilt=max(abs(x[0]), abs(x[2])))
        if touch and t > touch["t"] + 0.5:
            return EventStatus.ReachedTermination(diagram, "landed")
        return EventStatus.Succeeded()

    sim.set_monitor(monitor)
    try:
        sim.Initialize()
        sim.AdvanceTo(config.duration)
    except RuntimeError as e:
        guard.cause = f"simulator_error: {str(e).splitlines()[0][:160]}"
        guard.fault_time = ctx.get_time()
    log = h["log"].FindLog(ctx)
    z_log = log.data()[6]
    row = dict(sample)
    row.update(final_altitude=float(z_log[-1]) if z_log.size else math.nan,
               min_altitude=float(z_log.min()) if z_log.size else math.nan)
    row.update(outcome=None, failure_reason="", landing_error=math.nan,
               landing_dx=math.nan, landing_dy=math.nan,
               touchdown_speed=math.nan, touchdown_time=math.nan,
               release_error=math.nan, sim_time=ctx.get_time())
    if guard.cause is not None:
        row.update(outcome="crash", failure_reason=guard.cause,
                   fault_time=guard.fault_time)
    elif not touch:
        row.update(outcome="timeout", failure_reason="no_touchdown")
    else:
        dx = touch["x"] - sample["capsule_x"]
        dy = touch["y"] - sample["capsule_y"]
        err = math.hypot(dx, dy)
        row.update(landing_error=err, landing_dx=dx, landing_dy=dy,
                   touchdown_speed=touch["speed"], touchdown_time=touch["t"])
        if touch["speed"] > config.crash_speed:
            row.update(outcome="crash", failure_reason="hard_touchdown")
        elif err > config.zone_radius:
            row.update(outcome="miss", failure_reason="outside_zone_of_reach")
        else:
            row.update(outcome="success")
    row["wall_time"] = time.perf_counter() - wall
    if keep_log:
        row.update(log_times=log.sample_times().copy(),
                   log_states=log.data().copy())
    return row


def run_sample(config: MonteCarloConfig, sample: dict) -> dict:
    if config.kind == "landing":
        return run_landing_sample(config, sample)
    if config.kind == "mission":
        return run_mission_sample(config, sample)
    return run_fault(config, sample["fault"])


def sample_task(payload: dict) -> dict:
    """Worker entry point: ``{"config": dict, "seed": int, "index": int}``
    (faults kind: also ``"fault"``)."""
    config = montecarlo_from_dict(payload["config"])
    if config.kind == "faults":
        row = run_fault(config, payload["fault"])
    else:
        row = run_sample(config, draw_sample(config, payload["seed"]))
    row["index"] = payload["index"]
    return row


# --------------------------------------------------------------------------
# Mission kind (drake_quad.mission)


def mission_scenario_for(config: MonteCarloConfig, sample: dict | None,
                         **changes):
    """The MissionScenario of one sample (never mutates a shared one)."""
    from drake_quad.mission.scenario import (
        ImuSection, MissionScenario, NoiseSection, WindSection,
        short_scenario)
    base = short_scenario() if config.mission == "short" else MissionScenario()
    kw = dict(meshcat_period=0.0, save_frames=False,
              landing_controller=config.landing_controller)
    if config.mission_integrator == "rk3_error_controlled":
        from pydrake.systems.analysis import SimulatorConfig
        kw["simulator"] = SimulatorConfig(
            integration_scheme="runge_kutta3", max_step_size=0.01,
            use_error_control=True, accuracy=1e-3)
    w = config.wind
    if w.sinusoid:
        kw["wind"] = WindSection(alpha=list(w.alpha), beta=list(w.beta),
                                 frequency=w.frequency)
    elif w.dryden.enabled:
        # The Dryden part rides on the mission's wind system: keep it, zeroed.
        kw["wind"] = WindSection(alpha=[0.0] * 6, beta=[0.0] * 6)
    else:
        kw["wind"] = None
    if sample is not None:
        kw["imu"] = ImuSection(sigma=[config.imu_sigma] * 3,
                               bias=list(imu_bias(sample)))
    kw["noise"] = NoiseSection(
        sigma=[0.0] * 6 + [config.noise_sigma_z] + [0.0] * 5) \
        if config.noise_sigma_z > 0 else None
    if sample is not None:
        kw.update(
            seed=int(sample["drake_seed"]),
            survey_points=[[sample["capsule_x"], sample["capsule_y"]]],
            position_error=[sample["eps_x"], sample["eps_y"]])
    kw.update(changes)
    return dataclasses.replace(base, **kw)


def simulate_mission_guarded(scenario, *, parameters=None, variant=None,
                             dryden_state_seed: int = 0):
    """simulate_mission's loop (H5's drake_quad.mission.run) with the plant's
    numeric parameters replaced by ``parameters`` (None: nominal), the
    disturbances/faults of ``variant`` (keyword arguments of
    :func:`~drake_quad.campaigns.mission_variants.mission_variant`) and the
    numerical guard in the monitor. Returns (MissionRun, guard)."""
    from drake_quad.campaigns.mission_variants import mission_variant
    from pydrake.systems.analysis import ApplySimulatorConfig, Simulator
    from pydrake.systems.framework import EventStatus

    from drake_quad.campaigns.runner import SimulationGuard
    from drake_quad.mission.diagram import (
        MakeMissionDiagram, SetMissionInitialState)
    from drake_quad.mission.mode_spec import TERMINAL_MODES
    from drake_quad.mission.modes import Mode
    from drake_quad.mission.run import MissionRun
    from drake_quad.mission.scenario import validate
    validate(scenario)
    wall = time.perf_counter()
    diagram = MakeMissionDiagram(scenario,
                                 **mission_variant(**(variant or {})))
    simulator = Simulator(diagram)
    ApplySimulatorConfig(scenario.simulator, simulator)
    context = simulator.get_mutable_context()
    SetMissionInitialState(diagram, context, scenario)
    wind = diagram.GetSubsystemByName("wind") \
        if diagram.HasSubsystemNamed("wind") else None
    if getattr(wind, "dryden", None) is not None:
        wind.dryden.SetStationaryState(
            wind.dryden.GetMyMutableContextFromRoot(context),
            np.random.default_rng(dryden_state_seed))
    plant = diagram.GetSubsystemByName("plant")
    if parameters is not None:
        plant.GetMyMutableContextFromRoot(context) \
            .get_mutable_numeric_parameter(0).SetFromVector(parameters)
    supervisor = diagram.GetSubsystemByName("supervisor")
    sup_ctx = supervisor.GetMyContextFromRoot(context)
    guard = SimulationGuard(state_of=lambda c: plant.GetMyContextFromRoot(c)
                            .get_continuous_state_vector().CopyToVector())

    def monitor(root):
        x = plant.GetMyContextFromRoot(root).get_continuous_state_vector() \
            .CopyToVector()
        cause = guard.check(x.tolist())
        if cause is not None:
            guard.cause, guard.fault_time = cause, root.get_time()
            return EventStatus.ReachedTermination(diagram, cause)
        mode = Mode(supervisor.supervisor_state(sup_ctx).mode)
        if mode in TERMINAL_MODES:
            return EventStatus.ReachedTermination(diagram, mode.name)
        return EventStatus.Succeeded()

    simulator.set_monitor(monitor)
    try:
        simulator.Initialize()
        simulator.AdvanceTo(scenario.duration)
    except RuntimeError as e:
        guard.cause = f"simulator_error: {str(e).splitlines()[0][:160]}"
        guard.fault_time = context.get_time()
    logs = {}
    for sys_ in diagram.GetSystems():
        name = sys_.get_name()
        if name.startswith("logger_"):
            log = sys_.FindLog(context)
            logs[name] = (log.sample_times().copy(), log.data().T.copy())
    run = MissionRun(scenario=scenario, diagram=diagram, context=context,
                     logs=logs, final_time=context.get_time(),
                     wall_time=time.perf_counter() - wall, frames=[],
                     meshcat_html=None)
    return run, guard


def _touchdown_speeds(run) -> list[float]:
    """|z'| at the first skid contact of every descent onto a capsule."""
    from drake_quad.mission.mode_spec import DESCENT_MODES
    ts, xs = run.logs["logger_state"]
    tm, modes = run.logs["logger_mode"]
    skid = run.diagram.GetSubsystemByName("plant").config().quad.skid_height
    descending = np.isin(np.interp(ts, tm, modes[:, 0]), list(DESCENT_MODES))
    speeds, k = [], 0
    while k < len(ts):
        if descending[k]:
            j = k
            while j < len(ts) and (descending[j] or j == k):
                j += 1
            seg = np.arange(k, min(j + 60, len(ts)))  # up to 1.2 s after
            hit = seg[xs[seg, 6] <= skid + 0.005]
            if hit.size:
                speeds.append(float(abs(xs[hit[0], 7])))
            k = j
        else:
            k += 1
    return speeds


def mission_row(config: MonteCarloConfig, run, guard, sample: dict) -> dict:
    from drake_quad.mission.run import mission_report
    rep = mission_report(run)
    cap = rep["capsules"][0] if rep["capsules"] else {}
    speeds = _touchdown_speeds(run)
    row = dict(sample)
    row.update(
        final_mode=rep["final_mode"], mission_reason=rep["reason"] or "",
        landing_error=cap.get("landing_error", math.nan),
        release_error=cap.get("impact_error", math.nan),
        touchdown_speed=max(speeds) if speeds else math.nan,
        touchdown_time=math.nan, sim_time=run.final_time,
        landing_dx=math.nan, landing_dy=math.nan,
        retries=len(rep.get("retries", [])))
    for k in ("landing_error", "release_error"):
        if row[k] is None:
            row[k] = math.nan
    touches = [e for e in rep.get("events", []) if e.get("kind") == "touchdown"]
    impact = cap.get("impact_point")
    if impact is None and not run.scenario.deploy and \
            run.scenario.faults.ground_capsules:
        impact = run.scenario.faults.ground_capsules[0]
    if touches and impact is not None:
        ts, xs = run.logs["logger_state"]
        t = touches[-1]["t"]
        row["landing_dx"] = float(np.interp(t, ts, xs[:, 8]) - impact[0])
        row["landing_dy"] = float(np.interp(t, ts, xs[:, 10]) - impact[1])
        row["touchdown_time"] = float(t)
    if guard.cause is not None:
        row.update(outcome="crash", failure_reason=guard.cause,
                   fault_time=guard.fault_time)
    elif rep["success"]:
        row.update(outcome="success", failure_reason="")
    elif rep["final_mode"] == "ABORTED":
        # Safe mode: the supervisor gave up and landed at base.
        row.update(outcome="safe_abort", failure_reason=rep["reason"])
    else:
        row.update(outcome="incomplete", failure_reason=rep["reason"])
    if speeds and max(speeds) > config.crash_speed and guard.cause is None:
        row.update(outcome="crash", failure_reason="hard_touchdown")
    return row


def run_mission_sample(config: MonteCarloConfig, sample: dict) -> dict:
    from drake_quad.plants.quadrotor import PlantConfig, QuadrotorPlant
    wall = time.perf_counter()
    from drake_quad.campaigns.turbulence import DrydenParams
    scenario = mission_scenario_for(config, sample)
    nominal = QuadrotorPlant(PlantConfig(model="B"))
    variant = {}
    d = config.wind.dryden
    if d.enabled:
        variant["dryden"] = DrydenParams(
            wind_speed_20ft=d.wind_speed_20ft, altitude=d.altitude,
            min_advection_speed=d.min_advection_speed,
            heading=sample["dryden_heading"])
    if sample["rotor_limit_factor"] != 1.0:
        w = nominal.config().quad.max_rotor_speed * sample["rotor_limit_factor"]
        variant["rotor_limits"] = (w,) * 4
    run, guard = simulate_mission_guarded(
        scenario, parameters=perturbed_parameters(nominal, sample),
        variant=variant, dryden_state_seed=sample["dryden_state_seed"])
    row = mission_row(config, run, guard, sample)
    row["wall_time"] = time.perf_counter() - wall
    return row


# --------------------------------------------------------------------------
# Fault scenarios (deterministic; each names the safe mode it must end in)


@dataclass(frozen=True)
class Fault:
    description: str
    expected_final_mode: str          # DONE or ABORTED (safe modes)
    scenario_changes: dict            # MissionScenario fields
    capsule_mass_factor: float = 1.0  # true capsule mass / declared
    # Timed faults, relative to the first entry of a mode in the nominal
    # (fault-free) run of the same scenario: (mode name, offset [s], length
    # [s]; length None: to the end).
    camera_blackout: tuple | None = None
    gust: tuple | None = None         # (mode, offset, length, peak speed)
    rotor_limits: tuple | None = None  # fraction of max speed per rotor


FAULTS = {
    "capsule_absent": Fault(
        "retrieval with no capsule on the ground: search, then abort to base",
        "ABORTED", {"deploy": False, "faults": "ground_capsules=[]"}),
    "landed_beside_capsule": Fault(
        "descent set-point 0.3 m beside the capsule (outside the 0.12 m zone"
        " of reach): the grasp is refused, retries, then abort to base",
        "ABORTED", {"faults": "descent_offset=[0.3, 0.0]"}),
    "payload_heavier": Fault(
        "capsule 2.5x heavier than declared (0.5 kg instead of 0.2 kg): the "
        "controllers keep the declared model; mission completes",
        "DONE", {}, capsule_mass_factor=2.5),
    "camera_blind_temporarily": Fault(
        "camera blind for 4 s from the moment it is switched on over the "
        "stored point: the supervisor searches, finds the cap, completes",
        "DONE", {}, camera_blackout=("HOVER_CAMERA", 0.0, 4.0)),
    "camera_blind_permanently": Fault(
        "camera blind from the moment it is switched on: search rounds, then "
        "abort to base",
        "ABORTED", {}, camera_blackout=("HOVER_CAMERA", 0.0, None)),
    "gust_during_descent": Fault(
        "MIL-F-8785C 1-cosine lateral gust (peak 3 m/s, 2 s) 1 s into the "
        "descent onto the capsule: lands in the zone of reach or retries; "
        "completes",
        "DONE", {}, gust=("DESCEND", 1.0, 2.0, 3.0)),
    "one_rotor_limited": Fault(
        "rotor 1 limited to 75 % of its maximum speed (525 rad/s, above the "
        "404 rad/s hover speed with the capsule): degraded but completes",
        "DONE", {}, rotor_limits=(0.75, 1.0, 1.0, 1.0)),
}


_NOMINAL_CACHE: dict = {}


def nominal_mode_entries(config: MonteCarloConfig, scenario) -> dict:
    """First entry time [s] of each mode in the fault-free run of
    ``scenario`` (cached per process)."""
    from drake_quad.mission.modes import Mode
    key = repr(scenario)
    if key not in _NOMINAL_CACHE:
        run, _ = simulate_mission_guarded(scenario)
        tm, modes = run.logs["logger_mode"]
        entries = {}
        for t, m in zip(tm, modes[:, 0]):
            entries.setdefault(Mode(int(round(m))).name, float(t))
        _NOMINAL_CACHE[key] = entries
    return _NOMINAL_CACHE[key]


def _fault_scenario(config, fault: Fault):
    from drake_quad.mission.scenario import FaultSection
    changes = {}
    for k, v in fault.scenario_changes.items():
        if k == "faults":
            name, value = v.split("=", 1)
            changes["faults"] = dataclasses.replace(
                FaultSection(), **{name: json.loads(value)})
        else:
            changes[k] = v
    return dataclasses.replace(mission_scenario_for(config, None), **changes)


def run_fault(config: MonteCarloConfig, name: str) -> dict:
    from drake_quad.plants.quadrotor import P, PlantConfig, QuadrotorPlant
    if name not in FAULTS:
        raise ValueError(f"fault = {name!r}; allowed: {sorted(FAULTS)}")
    fault = FAULTS[name]
    wall = time.perf_counter()
    scenario = _fault_scenario(config, fault)
    config_b = PlantConfig(model="B")
    p = config_b.parameter_vector().copy()
    if fault.capsule_mass_factor != 1.0:
        extra = (fault.capsule_mass_factor - 1.0) * config_b.capsule.mass
        p[P["m1"]] += extra
    variant = {}
    if fault.camera_blackout or fault.gust:
        entries = nominal_mode_entries(config, scenario)
    if fault.camera_blackout:
        mode, offset, length = fault.camera_blackout
        t0 = entries[mode] + offset
        variant["camera_blackout"] = (t0, scenario.duration + 1.0
                                      if length is None else t0 + length)
    if fault.gust:
        from drake_quad.campaigns.mission_variants import DiscreteGust
        mode, offset, length, peak = fault.gust
        variant["gust"] = DiscreteGust(start=entries[mode] + offset,
                                       length=length, peak_speed=peak)
    if fault.rotor_limits:
        w = config_b.quad.max_rotor_speed
        variant["rotor_limits"] = tuple(w * f for f in fault.rotor_limits)
    run, guard = simulate_mission_guarded(scenario, parameters=p,
                                          variant=variant)
    sample = {"seed": int(scenario.seed), "fault": name,
              "capsule_x": scenario.survey_points[0][0],
              "capsule_y": scenario.survey_points[0][1],
              "eps_x": scenario.position_error[0],
              "eps_y": scenario.position_error[1]}
    row = mission_row(config, run, guard, sample)
    row["expected_final_mode"] = fault.expected_final_mode
    row["fault_ok"] = (row["final_mode"] == fault.expected_final_mode
                       and guard.cause is None)
    row["wall_time"] = time.perf_counter() - wall
    return row


def config_to_dict(config: MonteCarloConfig) -> dict:
    def conv(v):
        if dataclasses.is_dataclass(v):
            return {f.name: conv(getattr(v, f.name))
                    for f in dataclasses.fields(v)}
        if isinstance(v, tuple):
            return [conv(x) for x in v]
        return v
    return conv(config)


def campaign_payloads(config: MonteCarloConfig, n: int | None = None):
    cfg = config_to_dict(config)
    if config.kind == "faults":
        names = list(config.faults) or sorted(FAULTS)
        return [{"config": cfg, "index": i, "seed": 0, "fault": f}
                for i, f in enumerate(names)]
    n = config.n if n is None else n
    return [{"config": cfg, "index": i, "seed": sample_seed(config.seed, i)}
            for i in range(n)]


# --------------------------------------------------------------------------
# Summary and outputs

CSV_COLUMNS = (
    "index", "seed", "outcome", "failure_reason", "landing_error",
    "landing_dx", "landing_dy", "touchdown_speed", "touchdown_time",
    "release_error", "capsule_x", "capsule_y", "eps_x", "eps_y",
    "vision_dx", "vision_dy", "mass_factor", "inertia_factor_x",
    "inertia_factor_y", "inertia_factor_z", "rotor_limit_factor",
    "dryden_heading", "drake_seed", "dryden_state_seed", "imu_bias_x",
    "imu_bias_y", "imu_bias_z", "sim_time",
    "wall_time", "final_mode", "mission_reason", "retries", "fault",
    "expected_final_mode", "fault_ok")


def summarize(config: MonteCarloConfig, rows: list[dict]) -> dict:
    n = len(rows)
    outcomes = [r.get("outcome") or "error" for r in rows]
    reasons: dict = {}
    for r in rows:
        reason = r.get("failure_reason") or r.get("failure")
        if reason:
            # Group by kind: sample-specific numbers become '#'.
            reason = re.sub(r"-?\d+\.\d+", "#", str(reason))
            reasons[reason] = reasons.get(reason, 0) + 1
    success = sum(o == "success" for o in outcomes)
    crashes = sum(o == "crash" for o in outcomes)
    landed_err = [r.get("landing_error", math.nan) for r in rows]
    inside = sum(1 for e in landed_err
                 if e is not None and math.isfinite(e)
                 and e <= config.zone_radius)
    extra = {}
    if config.kind == "faults":
        extra["faults"] = [
            {"fault": r.get("fault"), "expected": r.get("expected_final_mode"),
             "final_mode": r.get("final_mode"), "ok": bool(r.get("fault_ok")),
             "reason": r.get("failure_reason") or ""} for r in rows]
    return {
        **extra,
        "inside_zone": rate_summary(inside, n),
        "description": config.description,
        "kind": config.kind,
        "samples": n,
        "base_seed": config.seed,
        "success": rate_summary(success, n),
        "crashes": rate_summary(crashes, n),
        "outcomes": {k: outcomes.count(k) for k in sorted(set(outcomes))},
        "failure_reasons": reasons,
        "zone_radius": config.zone_radius,
        "landing_error": distribution_summary(landed_err),
        "touchdown_speed": distribution_summary(
            [r.get("touchdown_speed", math.nan) for r in rows]),
        "release_error": distribution_summary(
            [r.get("release_error", math.nan) for r in rows]),
        "failed_seeds": [r["seed"] for r in rows
                         if r.get("outcome") != "success" and "seed" in r],
    }


def write_rows_csv(rows: list[dict], path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(CSV_COLUMNS) + ["failure"],
                           extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in list(CSV_COLUMNS)
                        + ["failure"]})


def plot_campaign(config: MonteCarloConfig, rows: list[dict], out_dir) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out_dir = pathlib.Path(out_dir)
    files = []
    err = np.array([r.get("landing_error", math.nan) for r in rows], float)
    spd = np.array([r.get("touchdown_speed", math.nan) for r in rows], float)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    e = err[np.isfinite(err)]
    ax[0].hist(e, bins=max(5, min(40, len(e) // 3 + 1)), color="tab:blue")
    ax[0].axvline(config.zone_radius, color="tab:red",
                  label=f"zone of reach {config.zone_radius} m")
    ax[0].set_xlabel("landing error [m]")
    ax[0].set_ylabel("samples")
    ax[0].legend(fontsize=8)
    s = spd[np.isfinite(spd)]
    ax[1].hist(s, bins=max(5, min(40, len(s) // 3 + 1)), color="tab:green")
    ax[1].axvline(0.3, color="tab:red", label="target 0.3 m/s")
    ax[1].set_xlabel("touchdown speed [m/s]")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "histograms.png", dpi=110)
    plt.close(fig)
    files.append("histograms.png")
    fig, ax = plt.subplots(figsize=(5, 5))
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(config.zone_radius * np.cos(th), config.zone_radius * np.sin(th),
            "r-", label="zone of reach")
    colors = {"success": "tab:blue", "miss": "tab:orange",
              "crash": "tab:red", "timeout": "tab:gray"}
    for outcome, c in colors.items():
        pts = [(r["landing_dx"], r["landing_dy"]) for r in rows
               if r.get("outcome") == outcome
               and np.isfinite(r.get("landing_dx", math.nan))]
        if pts:
            p = np.array(pts)
            ax.scatter(p[:, 0], p[:, 1], s=10, c=c, label=outcome)
    ax.set_aspect("equal")
    lim = max(0.2, float(np.nanmax(np.abs(err))) if np.isfinite(err).any()
              else 0.2) * 1.1
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("landing dx [m]")
    ax.set_ylabel("landing dy [m]")
    ax.legend(fontsize=8)
    ax.set_title("touchdown relative to the capsule")
    fig.tight_layout()
    fig.savefig(out_dir / "landing_scatter.png", dpi=110)
    plt.close(fig)
    files.append("landing_scatter.png")
    return files


def summary_markdown(summary: dict) -> str:
    s, le, ts = summary["success"], summary["landing_error"], \
        summary["touchdown_speed"]
    lines = [
        f"# Monte Carlo: {summary['description']}", "",
        f"- samples: {summary['samples']} (base seed {summary['base_seed']},"
        f" kind {summary['kind']})",
        f"- success: {s['successes']}/{s['trials']} = {100 * s['rate']:.1f} %"
        f" (Clopper-Pearson 95 %: {100 * s['ci_low']:.1f}-"
        f"{100 * s['ci_high']:.1f} %)",
        f"- touched down inside the zone of reach: "
        f"{summary['inside_zone']['successes']}/{s['trials']} "
        f"(95 %: {100 * summary['inside_zone']['ci_low']:.1f}-"
        f"{100 * summary['inside_zone']['ci_high']:.1f} %)",
        f"- crashes: {summary['crashes']['successes']}",
        f"- outcomes: {summary['outcomes']}",
        f"- failure reasons: {summary['failure_reasons'] or 'none'}",
        f"- landing error [m]: P50 {le['p50']:.4f}, P95 {le['p95']:.4f}, "
        f"max {le['max']:.4f} (zone of reach {summary['zone_radius']} m)",
        f"- touchdown speed [m/s]: P50 {ts['p50']:.3f}, P95 {ts['p95']:.3f},"
        f" max {ts['max']:.3f}",
        ("- release error [m]: n/a (no deployment in this kind)"
         if summary["release_error"]["count"] == 0 else
         f"- release error [m] (capsule impact point vs survey point): "
         f"P50 {summary['release_error']['p50']:.4f}, P95 "
         f"{summary['release_error']['p95']:.4f}, max "
         f"{summary['release_error']['max']:.4f}"),
        f"- failed seeds (replay with --replay SEED): "
        f"{summary['failed_seeds'][:20]}", ""]
    for f in summary.get("faults", []):
        lines.append(f"- fault {f['fault']}: expected {f['expected']}, got "
                     f"{f['final_mode']} -> {'OK' if f['ok'] else 'FAIL'}"
                     f" ({f['reason']})")
    return "\n".join(lines)
