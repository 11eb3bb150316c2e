"""The mission scenario: a dataclass that IS the YAML format of
diagrams/mission*.yaml (loaded strictly by drake_quad.scenario.loading).

The default (``MissionScenario()``) is the embedded default mission: deploy
one capsule at the survey point of Fig 5.22 (x = 15, y = 20), return, land,
then retrieve it with the camera in the loop and bring it back.

(No ``from __future__ import annotations``: yaml_load_typed reads the hints.)
"""

import dataclasses as dc
import math
import pathlib
import typing

from pydrake.systems.analysis import SimulatorConfig

from drake_quad.scenario.loading import load_typed
from drake_quad.vision.field import FieldConfig, validate_field


def _fixed_step_rk2_10ms():
    # Fixed-step RK2 at 10 ms, aligned with the 100 Hz controllers: the
    # periodic events (controllers 100 Hz, supervisor and capsules 50 Hz,
    # camera 10 Hz) bound the step anyway, fixed steps make logging nearly
    # free (DRAKE_NOTES), and the fastest continuous mode (skid contact,
    # 60 rad/s double root) gives h lambda = -0.6, well inside RK2's region.
    return SimulatorConfig(integration_scheme="runge_kutta2",
                           max_step_size=1e-2, use_error_control=False,
                           accuracy=1e-4)


@dc.dataclass(kw_only=True)
class WindSection:
    """Eq 3.26 on the six velocity rows (Section 6.4.2 values)."""
    # [m/s^2 or rad/s^2] constant part alpha, one per (phi, theta, psi, z, x, y).
    alpha: list[float] = dc.field(default_factory=lambda: [0.1] * 6)
    # [m/s^2 or rad/s^2] sinusoid amplitude beta.
    beta: list[float] = dc.field(default_factory=lambda: [0.25] * 6)
    # [rad/s] frequency n.
    frequency: float = 2.0


@dc.dataclass(kw_only=True)
class NoiseSection:
    """Gaussian measurement noise per state (Table 6.1: sigma_z = 0.14 m)."""
    # [state units] sigma per state x1..x12.
    sigma: list[float] = dc.field(
        default_factory=lambda: [0.0] * 6 + [0.14] + [0.0] * 5)
    # [s] sample-and-hold period of the noise.
    sampling_interval: float = 0.01


@dc.dataclass(kw_only=True)
class ImuSection:
    """The IMU accelerometer (drake_quad.plants.imu), read by the
    ``imu_aided`` landing controller; world frame x, y, z."""
    # [m/s^2] white-noise sigma per sample, per axis.
    sigma: list[float] = dc.field(default_factory=lambda: [0.1, 0.1, 0.1])
    # [m/s^2] constant bias per axis.
    bias: list[float] = dc.field(default_factory=lambda: [0.0, 0.0, 0.0])


@dc.dataclass(kw_only=True)
class FaultSection:
    """Fault injection for the failure paths (all off by default)."""
    # [m] (dx, dy) added to the descent set-point over the capsule: the
    # vehicle lands beside it (tests the zone-of-reach guard of Eq 5.1).
    descent_offset: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    # [m] (x, y) of capsules already on the ground at t = 0 (retrieval-only
    # missions, deploy: false); an empty list with deploy: false means the
    # capsule is missing.
    ground_capsules: list[list[float]] = dc.field(default_factory=list)


@dc.dataclass(kw_only=True)
class MissionScenario:
    """A deploy-and-retrieve mission (thesis 5.2.1, 5.2.2)."""
    # One line: what the mission is.
    description: str = ("Deploy one capsule at the survey point of Fig 5.22 "
                        "and retrieve it with the camera in the loop")
    # Random seed of the sensor noise; same seed -> same mission.json.
    seed: int = 0
    # [s] longest simulated time (the run stops at DONE or ABORTED).
    duration: float = 260.0
    simulator: SimulatorConfig = dc.field(default_factory=_fixed_step_rk2_10ms)
    # [s] logger period.
    log_period: float = 0.02
    # [m] base (x, y): take-off and landing point.
    base: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    # [m] survey points (x, y); several make a spread (visited in a planned
    # order).
    survey_points: list[list[float]] = dc.field(
        default_factory=lambda: [[15.0, 20.0]])
    # Visiting order: "auto" (exact TSP up to 8 points, else nearest
    # neighbour + 2-opt), "exact", "nearest", "given".
    order: str = "auto"
    # Phases to fly.
    deploy: bool = True
    retrieve: bool = True
    # [m] cruise / camera-search altitude (Section 6.2: 5 m).
    cruise_altitude: float = 5.0
    # [m] release height h (5.2.1): from 3 m the 0.2 kg capsule hits the
    # ground with ~5.8 J.
    release_height: float = 3.0
    # [J] kinetic energy the capsule needs to penetrate the soil (5.2.1:
    # from a penetrometer); the report checks the impact against it.
    required_impact_energy: float = 4.0
    # [m] position error epsilon = (x, y) - (x*, y*) of 5.2.2: the stored
    # point the vehicle flies to is the survey point minus epsilon.
    position_error: list[float] = dc.field(default_factory=lambda: [0.6, -0.4])
    # [m/s] peak horizontal / vertical speeds of the transfers.
    cruise_speed: float = 3.0
    climb_speed: float = 1.5
    # [Hz] flight/landing controller and arm PD rate (sampled, held).
    controller_rate: float = 100.0
    # [Hz] rate of the capsules' attachment logic (release/grasp edges,
    # impacts; an impact between two updates is interpolated back).
    capsule_rate: float = 50.0
    # [Hz] camera image rate while enabled.
    camera_rate: float = 10.0
    # Eq 4.85 for the descents: beta [1/s], c [-], final height [m].
    landing_beta: float = 1.0
    landing_c: float = 5.0
    # (0.05 m: why, at SupervisorParams.landing_final_height)
    landing_final_height: float = 0.05
    # Landing ADRC (control.gains.LANDING_CONTROLLERS): "gust_rejecting"
    # (roll/pitch PD at 10 rad/s + x/y ESOs) or "thesis" (Table 6.3, PD
    # position loop).
    landing_controller: str = "imu_aided"
    # Overrides of SupervisorParams fields (guards, dwell times, timeouts).
    supervisor: dict[str, float] = dc.field(default_factory=dict)
    # Wind of Eq 3.26; null: none.
    wind: typing.Optional[WindSection] = dc.field(default_factory=WindSection)
    # Sensor noise; null: none.
    noise: typing.Optional[NoiseSection] = dc.field(
        default_factory=NoiseSection)
    # Accelerometer (used by the imu_aided landing controller).
    imu: ImuSection = dc.field(default_factory=ImuSection)
    faults: FaultSection = dc.field(default_factory=FaultSection)
    # [s] Meshcat recording period (0: no replay).
    meshcat_period: float = 0.05
    # Camera frames saved at key moments (PNG).
    save_frames: bool = True
    # The survey field the camera sees (drake_quad.vision.field; realistic by
    # default, ``field: {realistic: false}`` for the flat scene of 5.4).
    field: FieldConfig = dc.field(default_factory=FieldConfig)


def _range(path, value, lo, hi, *, lo_open=False):
    if isinstance(value, bool) or not isinstance(value, (int, float)) or \
            not math.isfinite(value) or value > hi or \
            (value <= lo if lo_open else value < lo):
        left = "(" if lo_open else "["
        raise ValueError(f"{path} = {value!r}; allowed range {left}{lo}, {hi}]")


def _xy(path, v):
    if not isinstance(v, (list, tuple)) or len(v) != 2:
        raise ValueError(f"{path} = {v!r}; must be [x, y] in metres")
    for i, c in enumerate(v):
        _range(f"{path}[{i}]", c, -1000.0, 1000.0)


def validate(s: MissionScenario) -> None:
    """Raises ValueError naming the first bad field (path from ``mission``)."""
    from drake_quad.mission.supervisor import SupervisorParams
    _range("mission.seed", s.seed, 0, 2**31 - 1)
    _range("mission.duration", s.duration, 0.0, 1e5, lo_open=True)
    _range("mission.log_period", s.log_period, 1e-3, 1.0)
    _xy("mission.base", s.base)
    if not s.survey_points:
        raise ValueError("mission.survey_points is empty; need at least one "
                         "[x, y]")
    if len(s.survey_points) > 16:
        raise ValueError(f"mission.survey_points has {len(s.survey_points)} "
                         "points; allowed: at most 16")
    for i, p in enumerate(s.survey_points):
        _xy(f"mission.survey_points[{i}]", p)
    if s.order not in ("auto", "exact", "nearest", "given"):
        raise ValueError(f"mission.order = {s.order!r}; allowed: auto, exact,"
                         " nearest, given")
    if s.order == "exact" and len(s.survey_points) > 10:
        raise ValueError("mission.order = 'exact' allows at most 10 points")
    if not (s.deploy or s.retrieve):
        raise ValueError("mission.deploy and mission.retrieve are both false;"
                         " allowed: at least one true")
    _range("mission.cruise_altitude", s.cruise_altitude, 1.0, 9.0)
    _range("mission.release_height", s.release_height, 0.5, 9.0)
    _range("mission.required_impact_energy", s.required_impact_energy, 0.0,
           1e4)
    _xy("mission.position_error", s.position_error)
    _range("mission.cruise_speed", s.cruise_speed, 0.1, 10.0)
    _range("mission.climb_speed", s.climb_speed, 0.1, 5.0)
    _range("mission.controller_rate", s.controller_rate, 20.0, 5000.0)
    _range("mission.camera_rate", s.camera_rate, 0.5, 60.0)
    _range("mission.capsule_rate", s.capsule_rate, 10.0, 2000.0)
    _range("mission.landing_beta", s.landing_beta, 0.05, 20.0,
           lo_open=True)
    _range("mission.landing_c", s.landing_c, 0.0, 50.0)
    _range("mission.landing_final_height", s.landing_final_height, 0.0, 0.25,
           lo_open=True)
    from drake_quad.control.gains import LANDING_CONTROLLERS
    if s.landing_controller not in LANDING_CONTROLLERS:
        raise ValueError(f"mission.landing_controller = "
                         f"{s.landing_controller!r}; allowed: "
                         f"{', '.join(LANDING_CONTROLLERS)}")
    if s.wind is not None:
        for name in ("alpha", "beta"):
            v = getattr(s.wind, name)
            if len(v) != 6:
                raise ValueError(f"mission.wind.{name} has {len(v)} entries; "
                                 "need 6 (phi, theta, psi, z, x, y)")
            for i, a in enumerate(v):
                _range(f"mission.wind.{name}[{i}]", a, -10.0, 10.0)
        _range("mission.wind.frequency", s.wind.frequency, 0.0, 100.0)
    if s.noise is not None:
        if len(s.noise.sigma) != 12:
            raise ValueError(f"mission.noise.sigma has {len(s.noise.sigma)} "
                             "entries; need 12 (one per state)")
        for i, a in enumerate(s.noise.sigma):
            _range(f"mission.noise.sigma[{i}]", a, 0.0, 10.0)
        _range("mission.noise.sampling_interval", s.noise.sampling_interval,
               1e-4, 1.0)
    for name, lo in (("sigma", 0.0), ("bias", -5.0)):
        v = getattr(s.imu, name)
        if len(v) != 3:
            raise ValueError(f"mission.imu.{name} has {len(v)} entries; "
                             "need 3 (x, y, z)")
        for i, a in enumerate(v):
            _range(f"mission.imu.{name}[{i}]", a, lo, 5.0 if lo < 0 else 10.0)
    _xy("mission.faults.descent_offset", s.faults.descent_offset)
    for i, p in enumerate(s.faults.ground_capsules):
        _xy(f"mission.faults.ground_capsules[{i}]", p)
    if s.faults.ground_capsules and s.deploy:
        raise ValueError("mission.faults.ground_capsules needs deploy: false "
                         "(capsules either start carried or on the ground)")
    if not s.deploy and len(s.faults.ground_capsules) > len(s.survey_points):
        raise ValueError("mission.faults.ground_capsules has more entries "
                         "than mission.survey_points")
    _range("mission.meshcat_period", s.meshcat_period, 0.0, 10.0)
    validate_field(s.field, "mission.field")
    fields = {f.name for f in dc.fields(SupervisorParams)}
    for k, v in s.supervisor.items():
        if k not in fields:
            raise ValueError(f"mission.supervisor.{k}: unknown field; known "
                             f"fields: {', '.join(sorted(fields))}")
    try:
        supervisor_params(s)
    except ValueError as e:
        raise ValueError(f"mission.supervisor: {e}") from None


def supervisor_params(s: MissionScenario):
    from drake_quad.mission.supervisor import SupervisorParams
    kw = dict(cruise_speed=s.cruise_speed, climb_speed=s.climb_speed,
              landing_beta=s.landing_beta, landing_c=s.landing_c,
              landing_final_height=s.landing_final_height,
              descent_offset=tuple(s.faults.descent_offset))
    from drake_quad.control.gains import landing_controller_gains
    if landing_controller_gains(s.landing_controller).altitude_imu \
            is not None:
        # The flare (a thrust ceiling from 0.25 m) was there to stop the
        # position-only landing ADRC bouncing in ground effect; the
        # accelerometer-aided one lands softly without it, and a ceiling
        # from 0.25 m would only cut its lateral authority and drop it
        # (touchdown P50 0.33 m/s with it, light Dryden). It keeps the
        # ceiling as a spool-down once the skids are on the ground (see
        # SupervisorParams.flare_max_speed).
        kw["flare_altitude"] = 0.18
        kw["flare_max_speed"] = 0.15
        # Over 2 s, not 1: the trigger reads the IMU-aided z^ (error std
        # about 2.5 cm), and a start 6 cm up with a 1 s ramp hit the ground
        # at 0.32-0.33 m/s (the three fastest of 200 missions; 0.11-0.24
        # m/s with 2 s).
        kw["flare_time"] = 2.0
    for k, v in s.supervisor.items():
        kw[k] = int(v) if k in ("search_points", "max_retries") else v
    return SupervisorParams(**kw)


def load_mission(filename: str | pathlib.Path | None = None, *,
                 overrides: str | None = None,
                 seed: int | None = None) -> MissionScenario:
    """``MissionScenario()`` <- file <- overrides <- seed, validated."""
    s = load_typed(MissionScenario, filename=filename, overrides=overrides,
                   root="mission")
    if seed is not None:
        s = dc.replace(s, seed=seed)
    validate(s)
    return s


__all__ = ["FaultSection", "ImuSection", "MissionScenario", "NoiseSection", "WindSection",
           "short_scenario",
           "load_mission", "supervisor_params", "validate"]


def short_scenario(**changes) -> MissionScenario:
    """A shortened mission for tests, the notebook and quick benchmarks: a
    survey point 2.5 m from the base, 3 m cruise altitude, shorter dwells.
    ``changes`` replace fields (e.g. deploy=False)."""
    base = MissionScenario(
        description="shortened deploy-and-retrieve mission",
        duration=150.0, survey_points=[[2.0, 1.5]], cruise_altitude=3.0,
        release_height=2.0, required_impact_energy=2.0,
        position_error=[0.4, -0.3], landing_beta=1.5, meshcat_period=0.0,
        save_frames=False,
        supervisor=dict(arrive_dwell=0.5, hover_dwell=1.0, ground_dwell=0.5,
                        release_dwell=0.5, camera_timeout=1.5,
                        search_look_dwell=0.5),
        # flat scene: a realistic frame renders ~15x slower (shadow maps)
        field=FieldConfig(realistic=False))
    return dc.replace(base, **changes)
