"""The Monte Carlo campaign file (``drake_quad/scenarios/mc_<name>.yaml``).

A campaign file is a base scenario in the sections ``drake-quad mission``
reads, plus what each sample draws::

    description: ...          # one line: what the campaign flies
    kind: mission             # landing, mission or faults
    n: 100                    # samples (the CLI's --n overrides)
    seed: 2029                # base seed: sample i has sample_seed(seed, i)
    workers: 2
    batch_size: 16            # samples flown together (null: the kind's)
    scenario:                 # a MissionScenario, as in drake_quad/scenarios/mission.yaml
      landing_controller: imu_aided
      faults: {turbulence: {wind_speed_20ft: 7.716666, altitude: 3.0}}
      ...
    draws:                    # each sample's draw ranges (DrawSection)
      capsule_x: [1.5, 2.5]
      ...
    landing: {...}            # the landing kind's loop (LandingSection)

:class:`MonteCarloConfig` is that format, loaded strictly by the one typed
loader (:func:`drake_quad.scenario.loading.load_typed`), then checked by
:func:`validate_montecarlo` (errors name the full path: ``montecarlo.
scenario.faults.turbulence.altitude = ...``). The ``scenario`` section is
checked as a mission file is (``mission.scenario.validate``), and it is
what the samples fly: the draws replace only the fields
:data:`DRAWN_FIELDS` names, so a base the draws leave alone is exactly what
``drake-quad mission --print-config`` resolves for the same sections. The
flat files of earlier releases are read with a warning per key
(:mod:`~drake_quad.campaigns.mc_legacy`).

(No ``from __future__ import annotations``: yaml_load_typed reads the hints.)
"""

import dataclasses as dc
import typing

from pydrake.systems.analysis import SimulatorConfig

from drake_quad.campaigns.fault_catalog import FAULTS
from drake_quad.campaigns.mc_legacy import migrate_flat_file
from drake_quad.checks.ranges import (check_choice, check_int, check_interval,
                                      check_range, outside)
from drake_quad.mission.scenario import (FaultSection, MissionScenario,
                                         validate)
from drake_quad.plants.parameters import (
    ArmParams, CapsuleParams, QuadrotorParams)
from drake_quad.scenario.catalog import find_scenario
from drake_quad.scenario.loading import read_scenario_file
from drake_quad.scenario.loading import dump_data, load_typed
from drake_quad.scenario.sections import DrydenSection

ZONE_OF_REACH = ArmParams().reach_radius  # [m] zeta, Eq 5.1 (0.12 m)
KINDS = ("landing", "mission", "faults")
ROOT = "montecarlo"
#: Samples flown together when ``batch_size`` is null, by kind (a mission
#: sample keeps its own camera scene, about 30 MB on the flat field and
#: on the realistic one 80 MB plus its ground textures (about 100 MB at
#: 256 px, 430 MB at 1024 px) once it has rendered: campaigns.memory
#: splits a batch that would not fit).
DEFAULT_BATCH_SIZES = {"landing": 256, "mission": 16, "faults": 16}
#: The scenario fields each sample's draw replaces (``faults.*`` inside the
#: faults section, ``turbulence.*`` inside its Dryden turbulence).
DRAWN_FIELDS = ("seed", "survey_points", "position_error", "imu.bias",
                "faults.mass_factor", "faults.inertia_factors",
                "faults.rotor_limit_factors", "faults.turbulence.heading",
                "faults.turbulence.state_seed")
#: The scenario fields the landing loop flies (campaigns.landing_loop).
LANDING_LOOP_FIELDS = ("description", "wind", "noise", "imu", "faults",
                       "landing_controller", "landing_beta", "landing_c",
                       "landing_final_height", "controller_rate")


@dc.dataclass(kw_only=True)
class DrawSection:
    """What each sample draws from its seed (uniformly). The Dryden
    turbulence, when the scenario has one, also gets a heading in
    [0, 2 pi) and a state seed per sample."""
    # [m] x and y ranges of the capsule (landing kind) or of the survey
    # point the capsule is deployed at (mission kind): scenario.survey_points.
    capsule_x: list[float] = dc.field(default_factory=lambda: [-2.0, 2.0])
    capsule_y: list[float] = dc.field(default_factory=lambda: [-2.0, 2.0])
    # [m] radius of the stored-position error epsilon (5.2.2), uniform in
    # the disc: scenario.position_error.
    position_error_max: float = 1.5
    # [m] standard deviation per axis of the camera's capsule estimate
    # (landing kind; the mission kind has the camera in the loop).
    vision_sigma: float = 0.02
    # [-] relative half-range of the true mass and of each principal
    # inertia: scenario.faults.mass_factor, inertia_factors.
    mass_variation: float = 0.1
    inertia_variation: float = 0.1
    # [-] range of the rotor speed limit / nominal (700 rad/s), one draw for
    # all four rotors: scenario.faults.rotor_limit_factors.
    rotor_limit: list[float] = dc.field(default_factory=lambda: [1.0, 1.0])
    # [m/s^2] accelerometer bias per axis, in [-imu_bias_max,
    # imu_bias_max]: scenario.imu.bias.
    imu_bias_max: float = 0.1


def _fixed_step_rk2_5ms():
    return SimulatorConfig(integration_scheme="runge_kutta2",
                           max_step_size=0.005, use_error_control=False)


@dc.dataclass(kw_only=True)
class LandingSection:
    """The retrieval landing of the landing kind (Section 5.2.2 after the
    visual refinement, campaigns.landing_loop): hover over the stored
    point, a minimum-jerk transfer to the camera's estimate, then the
    Eq 4.85 descent of the scenario's landing_beta, landing_c and
    landing_final_height."""
    # [m] hover altitude before the descent.
    altitude: float = 5.0
    # [s] minimum-jerk transfer to the capsule estimate.
    transfer_time: float = 4.0
    # [s] start of the descent (after the transfer).
    descent_start: float = 6.0
    # [s] longest simulated time of one sample.
    duration: float = 20.0
    # The integrator (Drake's SimulatorConfig): fixed-step RK2 at 5 ms.
    simulator: SimulatorConfig = dc.field(default_factory=_fixed_step_rk2_5ms)


@dc.dataclass(kw_only=True)
class MonteCarloConfig:
    """A Monte Carlo campaign (``drake_quad/scenarios/mc_<name>.yaml``)."""
    # One line: what the campaign flies.
    description: str = ""
    # Closed loop: "landing" (campaigns.landing_loop), "mission" (the loop
    # of drake-quad mission) or "faults" (campaigns.fault_catalog).
    kind: str = "landing"
    # Number of samples (the CLI's --n overrides).
    n: int = 20
    # Base seed; sample i has the seed sample_seed(seed, i).
    seed: int = 0
    # Worker processes.
    workers: int = 2
    # Samples flown together as one diagram, the batches spread over the
    # workers; 1 flies every sample alone; null: the kind's default
    # (DEFAULT_BATCH_SIZES).
    batch_size: typing.Optional[int] = None
    # [m] zone of reach zeta (Eq 5.1) a landing sample must touch down in.
    zone_radius: float = ZONE_OF_REACH
    # [m/s] a touchdown faster than this counts as a crash.
    crash_speed: float = 1.5
    # Faults kind: the fault scenarios to fly (names of FAULTS; empty: all).
    faults: list[str] = dc.field(default_factory=list)
    # The base scenario (the sections of drake-quad mission).
    scenario: MissionScenario = dc.field(default_factory=MissionScenario)
    # What each sample draws (landing and mission kinds).
    draws: DrawSection = dc.field(default_factory=DrawSection)
    # The landing loop (landing kind).
    landing: LandingSection = dc.field(default_factory=LandingSection)


def with_scenario(config: MonteCarloConfig, **changes) -> MonteCarloConfig:
    """``config`` with fields of its base scenario replaced (not
    validated), e.g. ``field=FieldConfig(realistic=False)``."""
    return dc.replace(config, scenario=dc.replace(config.scenario, **changes))


def batch_size(config: MonteCarloConfig) -> int | None:
    """The most samples one batch flies (None: the kind has no batch
    path)."""
    if config.kind not in DEFAULT_BATCH_SIZES:
        return None
    return (DEFAULT_BATCH_SIZES[config.kind] if config.batch_size is None
            else config.batch_size)


def _set(obj, schema) -> dict:
    """The fields of ``obj`` that differ from ``schema()`` (YAML data)."""
    return dump_data(obj, schema, defaults=schema())


def _get(obj, dotted: str):
    """``obj.a.b...`` of ``dotted = "a.b..."`` (None past a null)."""
    for name in dotted.split("."):
        obj = None if obj is None else getattr(obj, name)
    return obj


def _check_scenario(c: MonteCarloConfig) -> None:
    o, s = f"{ROOT}.scenario", c.scenario
    validate(s, o)
    changed = _set(s, MissionScenario)
    if c.kind == "landing":
        extra = [k for k in changed if k not in LANDING_LOOP_FIELDS]
        if extra:
            raise ValueError(
                f"{o}.{extra[0]} is not flown by the landing kind (the "
                f"landing loop reads {', '.join(LANDING_LOOP_FIELDS)})")
        faults = [k for k in changed.get("faults", {}) if k != "turbulence"]
        if faults:
            raise ValueError(
                f"{o}.faults.{faults[0]} is not flown by the landing kind "
                "(no supervisor; the draws set the vehicle's factors); "
                "allowed: faults.turbulence")
    if c.kind != "faults":
        defaults = MissionScenario(
            faults=FaultSection(turbulence=DrydenSection()))
        for dotted in DRAWN_FIELDS:
            value = _get(s, dotted)
            if value is not None and value != _get(defaults, dotted):
                raise ValueError(
                    f"{o}.{dotted} is drawn for each sample (from "
                    f"{ROOT}.seed and {ROOT}.draws); leave it out")
    if c.kind != "landing":
        for name, value in (("meshcat_period", 0.0), ("save_frames", False)):
            if getattr(s, name) != value:
                raise ValueError(
                    f"{o}.{name} = {getattr(s, name)!r}; a campaign's "
                    "samples record no replay: write meshcat_period: 0.0, "
                    "save_frames: false")


def _check_draws(c: MonteCarloConfig) -> None:
    o, d = f"{ROOT}.draws", c.draws
    if c.kind == "faults":
        if _set(d, DrawSection):
            raise ValueError(f"{o}: the faults kind draws nothing (each "
                             "fault is deterministic); leave it out")
        return
    check_interval(f"{o}.capsule_x", d.capsule_x, -100.0, 100.0, unit="m")
    check_interval(f"{o}.capsule_y", d.capsule_y, -100.0, 100.0, unit="m")
    check_range(f"{o}.position_error_max", d.position_error_max, 0.0, 5.0,
                unit="m")
    check_range(f"{o}.vision_sigma", d.vision_sigma, 0.0, 1.0, unit="m")
    if c.kind == "mission" and "vision_sigma" in _set(d, DrawSection):
        raise ValueError(f"{o}.vision_sigma is the landing kind's camera "
                         "error; the mission kind flies the camera")
    check_range(f"{o}.mass_variation", d.mass_variation, 0.0, 0.5)
    check_range(f"{o}.inertia_variation", d.inertia_variation, 0.0, 0.5)
    check_interval(f"{o}.rotor_limit", d.rotor_limit, 0.5, 1.5)
    check_range(f"{o}.imu_bias_max", d.imu_bias_max, 0.0, 5.0,
                unit="m/s^2")
    # The slowest rotor limit must still hover the heaviest vehicle.
    q = QuadrotorParams()
    m = (q.mass + CapsuleParams().mass) * (1 + d.mass_variation)
    w_min = q.hover_rotor_speed(m) / q.max_rotor_speed * 1.2
    if d.rotor_limit[0] < w_min:
        raise outside(f"{o}.rotor_limit[0]", d.rotor_limit[0],
                      round(w_min, 3), 1.5,
                      note="the slowest rotors must hover the heaviest "
                      "vehicle with a 20 % margin")


def _check_landing(c: MonteCarloConfig) -> None:
    o, L = f"{ROOT}.landing", c.landing
    if c.kind != "landing":
        if _set(L, LandingSection):
            raise ValueError(f"{o}: only the landing kind flies the "
                             "landing loop; leave it out")
        return
    check_range(f"{o}.altitude", L.altitude, 1.0, 20.0, unit="m")
    check_range(f"{o}.transfer_time", L.transfer_time, 0.1, 100.0, unit="s")
    check_range(f"{o}.duration", L.duration, 1.0, 1000.0, unit="s")
    check_range(f"{o}.descent_start", L.descent_start, L.transfer_time,
                L.duration, hi_open=True, unit="s",
                note="after the transfer, before the end")
    check_range(f"{o}.simulator.max_step_size", L.simulator.max_step_size,
                1e-4, 0.01, unit="s")


def validate_montecarlo(c: MonteCarloConfig) -> None:
    """Raises ValueError naming the first bad field (``montecarlo.<path>``)."""
    o = ROOT
    check_choice(f"{o}.kind", c.kind, KINDS)
    if not isinstance(c.description, str):
        raise ValueError(f"{o}.description must be a string")
    check_int(f"{o}.n", c.n, 1, 100000)
    check_int(f"{o}.seed", c.seed, 0, 2**32 - 1)
    check_int(f"{o}.workers", c.workers, 0, 256)
    if c.batch_size is not None:
        check_int(f"{o}.batch_size", c.batch_size, 1,
                  256 if c.kind == "mission" else 1024)
    check_range(f"{o}.zone_radius", c.zone_radius, 0.0, 1.0, lo_open=True,
                unit="m")
    check_range(f"{o}.crash_speed", c.crash_speed, 0.1, 20.0, unit="m/s")
    for i, f in enumerate(c.faults):
        check_choice(f"{o}.faults[{i}]", f, sorted(FAULTS))
    if c.faults and c.kind != "faults":
        raise ValueError(f"{o}.faults names fault scenarios; only kind: "
                         "faults flies them")
    _check_scenario(c)
    _check_draws(c)
    _check_landing(c)


def montecarlo_from_dict(data, *, where: str = ROOT) -> MonteCarloConfig:
    """A validated campaign from a parsed YAML mapping (a file, the
    workers' payload, tests); the flat keys of earlier releases are moved
    to their sections with a warning each."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: the file must hold a mapping of fields, "
                         f"got {type(data).__name__}")
    config = load_typed(MonteCarloConfig, data=data, root=ROOT,
                        migrate=migrate_flat_file)
    validate_montecarlo(config)
    return config


def load_montecarlo(filename) -> MonteCarloConfig:
    """``MonteCarloConfig()`` <- ``filename`` (a path or the name of a
    shipped campaign file), validated; errors name the file."""
    p = find_scenario(filename)
    data = read_scenario_file(p)
    try:
        return montecarlo_from_dict(data, where=str(p))
    except ValueError as e:
        msg = str(e)
        raise ValueError(msg if msg.startswith(str(p)) else f"{p}: {msg}") \
            from None


def config_to_dict(config: MonteCarloConfig) -> dict:
    """The campaign as plain YAML data (JSON-ready: the workers' payload
    and config.json); :func:`montecarlo_from_dict` reads it back."""
    return dump_data(config, MonteCarloConfig)


__all__ = ["DEFAULT_BATCH_SIZES", "DRAWN_FIELDS", "DrawSection", "KINDS",
           "LANDING_LOOP_FIELDS", "LandingSection", "MonteCarloConfig",
           "ZONE_OF_REACH", "batch_size", "config_to_dict",
           "load_montecarlo", "montecarlo_from_dict", "validate_montecarlo",
           "with_scenario"]
