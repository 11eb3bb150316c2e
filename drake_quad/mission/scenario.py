"""The mission scenario: a dataclass that IS the YAML format of
drake_quad/scenarios/mission*.yaml (loaded strictly by drake_quad.scenario.loading).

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

from drake_quad.control.gains import LANDING_CONTROLLERS
from drake_quad.mission.supervisor.params import SupervisorParams
from drake_quad.mission.transit.section import TransitSection, check_transit
from drake_quad.checks.ranges import (check_choice, check_int,
                                        check_range, check_vector, check_xy)
from drake_quad.scenario.deprecated import warn_deprecated
from drake_quad.scenario.loading import load_typed
from drake_quad.scenario.sections import (DrydenSection, ImuSection,
                                          NoiseSection, WindSection)
from drake_quad.vision.field import FieldConfig, validate_field


def _fixed_step_rk2_10ms():
    # Fixed-step RK2 at 10 ms, aligned with the 100 Hz controllers: the
    # periodic events (controllers 100 Hz, supervisor and capsules 50 Hz,
    # camera 10 Hz) bound the step anyway, fixed steps make logging nearly
    # free (with error control every event ends a step), and the fastest
    # continuous mode (skid contact,
    # 60 rad/s double root) gives h lambda = -0.6, well inside RK2's region.
    return SimulatorConfig(integration_scheme="runge_kutta2",
                           max_step_size=1e-2, use_error_control=False,
                           accuracy=1e-4)


def _optional_field(f: dc.Field, hint):
    if typing.get_origin(hint) is tuple or hint is tuple:
        hint = list[float]
    return (f.name, typing.Optional[hint], dc.field(default=None))


# Set in the scenario's ``faults`` section, not here.
_NOT_IN_SUPERVISOR_SECTION = ("descent_offset",)

#: The scenario's ``supervisor`` section: every field of
#: :class:`drake_quad.mission.supervisor.params.SupervisorParams` (guards, dwell
#: times, timeouts; units and meaning there), each optional. A field left
#: null takes the value :func:`drake_quad.mission.resolve.resolve_mission`
#: gives it (SupervisorParams' default, or the value the mission derives
#: from the plant, the scenario and the landing controller); a field set
#: here wins over both. Generated from SupervisorParams, so the two never
#: drift apart.
SupervisorSection = dc.make_dataclass(
    "SupervisorSection",
    [_optional_field(f, typing.get_type_hints(SupervisorParams)[f.name])
     for f in dc.fields(SupervisorParams)
     if f.name not in _NOT_IN_SUPERVISOR_SECTION],
    kw_only=True, namespace={"__module__": __name__})
SupervisorSection.__doc__ = (
    "Optional overrides of SupervisorParams fields (null: resolved).")


def supervisor_overrides(section) -> dict:
    """The fields the scenario's supervisor section sets (not null)."""
    return {f.name: getattr(section, f.name) for f in dc.fields(section)
            if getattr(section, f.name) is not None}


@dc.dataclass(kw_only=True)
class ModeTrigger:
    """When a timed fault starts: ``delay`` seconds after the supervisor
    enters ``start_mode`` for the ``occurrence``-th time (read from its
    ``mode`` port while flying, so no nominal pre-run is needed)."""
    # A supervisor mode name (drake_quad.mission.supervisor.modes.Mode), e.g. DESCEND.
    start_mode: str = "TAKEOFF"
    # [-] which entry of start_mode (1 = the first).
    occurrence: int = 1
    # [s] from the entry to the start of the fault.
    delay: float = 0.0

    def check(self, path: str) -> None:
        from drake_quad.mission.supervisor.modes import Mode
        check_choice(f"{path}.start_mode", self.start_mode, Mode.__members__)
        check_int(f"{path}.occurrence", self.occurrence, 1, 100)
        check_range(f"{path}.delay", self.delay, 0.0, 1e4)


@dc.dataclass(kw_only=True)
class CameraBlackoutSection(ModeTrigger):
    """The camera sees nothing (its ``enabled`` signal is held off)."""
    # [s] how long; null: to the end of the run.
    length: typing.Optional[float] = None

    def check(self, path: str) -> None:
        super().check(path)
        if self.length is not None:
            check_range(f"{path}.length", self.length, 0.0, 1e4, lo_open=True)


@dc.dataclass(kw_only=True)
class GustSection(ModeTrigger):
    """MIL-F-8785C discrete gust, 1-cosine: v = (V_m / 2)(1 - cos(2 pi
    tau / T)) for 0 <= tau <= T, applied as drag k v (Eq 3.18) along
    ``direction``."""
    # [s] gust length T.
    length: float = 2.0
    # [m/s] peak gust speed V_m.
    peak_speed: float = 3.0
    # [-] direction in the world frame (x, y, z); normalised.
    direction: list[float] = dc.field(default_factory=lambda: [0.0, 1.0, 0.0])

    def check(self, path: str) -> None:
        super().check(path)
        check_range(f"{path}.length", self.length, 1e-3, 1e3)
        check_range(f"{path}.peak_speed", self.peak_speed, 0.0, 30.0)
        check_vector(f"{path}.direction", self.direction, 3, -1.0, 1.0,
                     names=("x", "y", "z"))
        if math.hypot(*self.direction) < 1e-6:
            raise ValueError(f"{path}.direction = {self.direction!r} must "
                             "not be zero")


@dc.dataclass(kw_only=True)
class FaultSection:
    """Faults and perturbations of the true vehicle and its world (all off
    by default); wired by drake_quad.mission.faults. The controllers keep
    the nominal model."""
    # [m] (dx, dy) added to the descent set-point over the capsule: the
    # vehicle lands beside it (tests the zone-of-reach guard of Eq 5.1).
    descent_offset: list[float] = dc.field(default_factory=lambda: [0.0, 0.0])
    # [m] (x, y) of capsules already on the ground at t = 0 (retrieval-only
    # missions, deploy: false); an empty list with deploy: false means the
    # capsule is missing.
    ground_capsules: list[list[float]] = dc.field(default_factory=list)
    # [-] true capsule mass / declared (Table 6.1: 0.2 kg).
    capsule_mass_factor: float = 1.0
    # [-] true vehicle mass and inertia (Ixx, Iyy, Izz) / nominal.
    mass_factor: float = 1.0
    inertia_factors: list[float] = dc.field(
        default_factory=lambda: [1.0, 1.0, 1.0])
    # [-] maximum speed of each rotor / nominal (700 rad/s): the one
    # RotorMixer desaturates with these limits (attitude priority).
    rotor_limit_factors: list[float] = dc.field(
        default_factory=lambda: [1.0, 1.0, 1.0, 1.0])
    # Camera blind from a supervisor mode on; null: never.
    camera_blackout: typing.Optional[CameraBlackoutSection] = None
    # One discrete gust from a supervisor mode on; null: none.
    gust: typing.Optional[GustSection] = None
    # Dryden turbulence added to the wind; null: none.
    turbulence: typing.Optional[DrydenSection] = None

    def check(self, path: str = "mission.faults") -> None:
        """Raises ValueError naming the first bad field under ``path``."""
        check_xy(f"{path}.descent_offset", self.descent_offset)
        for i, p in enumerate(self.ground_capsules):
            check_xy(f"{path}.ground_capsules[{i}]", p)
        check_range(f"{path}.capsule_mass_factor", self.capsule_mass_factor,
                    0.0, 10.0)
        check_range(f"{path}.mass_factor", self.mass_factor, 0.5, 1.5)
        check_vector(f"{path}.inertia_factors", self.inertia_factors, 3, 0.5,
                     1.5, names=("Ixx", "Iyy", "Izz"))
        check_vector(f"{path}.rotor_limit_factors", self.rotor_limit_factors,
                     4, 0.5, 1.5, names=("W1", "W2", "W3", "W4"))
        for name in ("camera_blackout", "gust", "turbulence"):
            section = getattr(self, name)
            if section is not None:
                section.check(f"{path}.{name}")


@dc.dataclass(kw_only=True)
class MissionScenario:
    """A deploy-and-retrieve mission (thesis 5.2.1, 5.2.2)."""
    # One line: what the mission is.
    description: str = ("Deploy one capsule at the survey point of Fig 5.22 "
                        "and retrieve it with the camera in the loop")
    # Random seed of the noise (sensor, accelerometer, Dryden: each
    # source's seeded stream, drake_quad.plants.noise); same seed -> same
    # mission.json.
    seed: int = 0
    # [s] longest simulated time (the run stops at DONE or ABORTED).
    duration: float = 260.0
    # The integrator (Drake's SimulatorConfig; default fixed-step RK2 at
    # 10 ms).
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
    # Guards, dwell times, timeouts (SupervisorParams fields); null fields
    # are resolved (drake_quad.mission.resolve).
    supervisor: SupervisorSection = dc.field(
        default_factory=SupervisorSection)
    # Wind of Eq 3.26; null: none.
    wind: typing.Optional[WindSection] = dc.field(default_factory=WindSection)
    # Sensor noise; null: none.
    noise: typing.Optional[NoiseSection] = dc.field(
        default_factory=NoiseSection)
    # Accelerometer (used by the imu_aided landing controller).
    imu: ImuSection = dc.field(default_factory=ImuSection)
    faults: FaultSection = dc.field(default_factory=FaultSection)
    # [s] Meshcat recording period (0: no replay). One period, not Drake's
    # VisualizationConfig: ApplyVisualizationConfig visualizes a
    # MultibodyPlant, and this vehicle is a LeafSystem with its own geometry.
    meshcat_period: float = 0.05
    # Camera frames saved at key moments (PNG).
    save_frames: bool = True
    # The survey field the camera sees (drake_quad.vision.field; realistic by
    # default, ``field: {realistic: false}`` for the flat scene of 5.4).
    field: FieldConfig = dc.field(default_factory=FieldConfig)
    # Optimised transit legs around keep-out cylinders (Section 7.3;
    # drake_quad.mission.transit.section); off by default.
    transit: TransitSection = dc.field(default_factory=TransitSection)


def validate(s: MissionScenario, path: str = "mission") -> None:
    """Raises ValueError naming the first bad field (paths from ``path``:
    ``mission`` for a mission file, ``montecarlo.scenario`` for the base of
    a campaign)."""
    m = path
    check_int(f"{m}.seed", s.seed, 0, 2**31 - 1)
    check_range(f"{m}.duration", s.duration, 0.0, 1e5, lo_open=True,
                unit="s")
    check_range(f"{m}.log_period", s.log_period, 1e-3, 1.0, unit="s")
    check_xy(f"{m}.base", s.base)
    if not s.survey_points:
        raise ValueError(f"{m}.survey_points is empty; need at least one "
                         "[x, y]")
    if len(s.survey_points) > 16:
        raise ValueError(f"{m}.survey_points has {len(s.survey_points)} "
                         "points; allowed: at most 16")
    for i, p in enumerate(s.survey_points):
        check_xy(f"{m}.survey_points[{i}]", p)
    check_choice(f"{m}.order", s.order,
                 ("auto", "exact", "nearest", "given"))
    if s.order == "exact" and len(s.survey_points) > 10:
        raise ValueError(f"{m}.order = 'exact' allows at most 10 points")
    if not (s.deploy or s.retrieve):
        raise ValueError(f"{m}.deploy and {m}.retrieve are both false;"
                         " allowed: at least one true")
    check_range(f"{m}.cruise_altitude", s.cruise_altitude, 1.0, 9.0,
                unit="m")
    check_range(f"{m}.release_height", s.release_height, 0.5, 9.0, unit="m")
    check_range(f"{m}.required_impact_energy", s.required_impact_energy,
                0.0, 1e4, unit="J")
    check_xy(f"{m}.position_error", s.position_error)
    check_range(f"{m}.cruise_speed", s.cruise_speed, 0.1, 10.0, unit="m/s")
    check_range(f"{m}.climb_speed", s.climb_speed, 0.1, 5.0, unit="m/s")
    check_range(f"{m}.controller_rate", s.controller_rate, 20.0, 5000.0,
                unit="Hz")
    check_range(f"{m}.camera_rate", s.camera_rate, 0.5, 60.0, unit="Hz")
    check_range(f"{m}.capsule_rate", s.capsule_rate, 10.0, 2000.0,
                unit="Hz")
    check_range(f"{m}.landing_beta", s.landing_beta, 0.05, 20.0,
                lo_open=True, unit="1/s")
    check_range(f"{m}.landing_c", s.landing_c, 0.0, 50.0)
    check_range(f"{m}.landing_final_height", s.landing_final_height, 0.0,
                0.25, lo_open=True, unit="m")
    check_choice(f"{m}.landing_controller", s.landing_controller,
                 LANDING_CONTROLLERS)
    if s.wind is not None:
        s.wind.check(f"{m}.wind")
    if s.noise is not None:
        s.noise.check(f"{m}.noise")
    s.imu.check(f"{m}.imu")
    s.faults.check(f"{m}.faults")
    if s.faults.ground_capsules and s.deploy:
        raise ValueError(f"{m}.faults.ground_capsules needs deploy: false "
                         "(capsules either start carried or on the ground)")
    if not s.deploy and len(s.faults.ground_capsules) > len(s.survey_points):
        raise ValueError(f"{m}.faults.ground_capsules has more entries "
                         f"than {m}.survey_points")
    check_range(f"{m}.meshcat_period", s.meshcat_period, 0.0, 10.0,
                unit="s")
    for name, value in supervisor_overrides(s.supervisor).items():
        where = f"{m}.supervisor.{name}"
        if name in ("search_points", "max_retries"):
            check_int(where, value, 0, 32)
        elif isinstance(value, list):
            for i, v in enumerate(value):
                check_range(f"{where}[{i}]", v, -1e4, 1e4)
        else:
            check_range(where, value, 0.0, 1e4)
    validate_field(s.field, f"{m}.field")
    ex, ey = s.position_error
    check_transit(s.transit, f"{m}.transit", sites=[
        (f"{m}.base", tuple(s.base)),
        *((f"{m}.survey_points[{i}]", tuple(p))
          for i, p in enumerate(s.survey_points)),
        *((f"the stored point of {m}.survey_points[{i}]",
           (p[0] - ex, p[1] - ey)) for i, p in enumerate(s.survey_points))])


# The values the deprecated ``noise_streams`` key had.
_NOISE_STREAMS = ("random_source", "seeded")


def migrate_mission(data, path: str = "mission"):
    """``data`` (a mission's YAML mapping) without the deprecated
    ``noise_streams`` key (a copy, warning once): every noise source now
    draws the seeded stream of ``seed``, whatever the key said."""
    if not isinstance(data, dict) or "noise_streams" not in data:
        return data
    data = dict(data)
    check_choice(f"{path}.noise_streams", data.pop("noise_streams"),
                 _NOISE_STREAMS)
    warn_deprecated(f"{path}.noise_streams", f"{path}.seed",
                    how="every noise source draws the seeded stream of the "
                    "seed; the old value is ignored")
    return data


def load_mission(filename: str | pathlib.Path | None = None, *,
                 overrides: str | None = None,
                 seed: int | None = None) -> MissionScenario:
    """``MissionScenario()`` <- file <- overrides <- seed, validated."""
    s = load_typed(MissionScenario, filename=filename, overrides=overrides,
                   root="mission", migrate=migrate_mission)
    if seed is not None:
        s = dc.replace(s, seed=seed)
    validate(s)
    return s


__all__ = ["CameraBlackoutSection", "FaultSection", "GustSection",
           "ImuSection", "MissionScenario", "ModeTrigger", "NoiseSection",
           "SupervisorSection", "TransitSection", "WindSection",
           "load_mission", "migrate_mission", "short_scenario",
           "supervisor_overrides", "validate"]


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
        supervisor=SupervisorSection(
            arrive_dwell=0.5, hover_dwell=1.0, ground_dwell=0.5,
            release_dwell=0.5, camera_timeout=1.5, search_look_dwell=0.5))
    # the realistic field (FieldConfig's default), as every mission: the flat scene only
    # on request (``field=FieldConfig(realistic=False)``)
    return dc.replace(base, **changes)
