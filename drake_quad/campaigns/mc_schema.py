"""The Monte Carlo campaign file (``diagrams/mc_<name>.yaml``):
:class:`MonteCarloConfig`, loaded strictly by the project's one typed loader
(:func:`drake_quad.scenario.loading.load_typed`, pydrake's
``yaml_load_typed``), then range-checked by :func:`validate_montecarlo`
with errors that name the full field path (``montecarlo.wind.dryden.
wind_speed_20ft = ...``). The wind reuses the shared sections
(:mod:`drake_quad.scenario.sections`).

(No ``from __future__ import annotations``: yaml_load_typed reads the hints.)
"""

import dataclasses as dc
import pathlib

from drake_quad.campaigns.config import load_yaml
from drake_quad.campaigns.fault_catalog import FAULTS
from drake_quad.control.gains import LANDING_CONTROLLERS
from drake_quad.plants.parameters import (
    ArmParams, CapsuleParams, QuadrotorParams)
from drake_quad.scenario.checks import (
    check_bool, check_choice, check_int, check_interval, check_range)
from drake_quad.scenario.loading import load_typed
from drake_quad.scenario.sections import DrydenSection, WindSection

ZONE_OF_REACH = ArmParams().reach_radius  # [m] zeta, Eq 5.1 (0.12 m)
KINDS = ("landing", "mission", "faults")
ROOT = "montecarlo"


@dc.dataclass(kw_only=True)
class CampaignWindSection(WindSection):
    """The shared Eq 3.26 section (alpha, beta, frequency), switchable, plus
    Dryden turbulence."""
    # Eq 3.26 sinusoid on or off.
    sinusoid: bool = True
    dryden: DrydenSection = dc.field(default_factory=DrydenSection)

    def check(self, path: str = "wind") -> None:
        check_bool(f"{path}.sinusoid", self.sinusoid)
        super().check(path)
        self.dryden.check(f"{path}.dryden")


@dc.dataclass(kw_only=True)
class MonteCarloConfig:
    """A Monte Carlo campaign (``diagrams/mc_<name>.yaml``)."""
    # One line: what the campaign checks.
    description: str = ""
    # Closed loop: "landing", "mission" or "faults" (campaigns.montecarlo).
    kind: str = "landing"
    # Number of samples (the CLI's --n overrides).
    n: int = 20
    # Base seed; sample i has seed sample_seed(seed, i).
    seed: int = 0
    # Worker processes.
    workers: int = 2
    # [s] longest simulated time of one landing sample.
    duration: float = 20.0
    # [m] hover altitude before the descent (landing kind).
    altitude: float = 5.0
    # [m] capsule position (landing) / survey point (mission) ranges.
    capsule_x: list[float] = dc.field(default_factory=lambda: [-2.0, 2.0])
    capsule_y: list[float] = dc.field(default_factory=lambda: [-2.0, 2.0])
    # [m] radius of the stored-position error epsilon (uniform in the disc).
    position_error_max: float = 1.5
    # [m] standard deviation per axis of the camera's capsule estimate
    # (landing kind; the mission kind has the camera in the loop).
    vision_sigma: float = 0.02
    # [m] sensor noise sigma on z (Table 6.1); other states noise-free.
    noise_sigma_z: float = 0.14
    # [-] relative half-range of the true mass and of each inertia.
    mass_variation: float = 0.1
    inertia_variation: float = 0.1
    # [-] range of the rotor speed limit as a fraction of the nominal
    # 700 rad/s (one draw per sample, all four rotors).
    rotor_limit: list[float] = dc.field(default_factory=lambda: [1.0, 1.0])
    wind: CampaignWindSection = dc.field(default_factory=CampaignWindSection)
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
    # Landing ADRC (control.gains.LANDING_CONTROLLERS); mission kinds pass
    # it to the mission scenario.
    landing_controller: str = "imu_aided"
    # Accelerometer: [m/s^2] noise sigma per sample and axis; each sample
    # draws a constant bias per axis in [-imu_bias_max, imu_bias_max].
    imu_sigma: float = 0.1
    imu_bias_max: float = 0.1
    # [m/s] touchdown faster than this counts as a crash.
    crash_speed: float = 1.5
    # [s] fixed integration step (landing kind).
    time_step: float = 0.005
    # Mission kinds: the base mission, "short" (mission.scenario.
    # short_scenario), "default" (MissionScenario()) or a mission YAML file
    # (e.g. diagrams/mission_forest.yaml; a relative path is taken from the
    # working directory, then from the campaign file's folder's parent).
    mission: str = "short"
    # Mission kinds: the survey field the camera sees, "realistic" (the
    # mission's default, drake_quad.vision.field) or "flat" (the plain
    # scene of thesis 5.4, only on request).
    field: str = "realistic"
    # Faults kind: the fault scenarios to run (names of FAULTS; empty: all).
    faults: list[str] = dc.field(default_factory=list)
    # Mission/faults kinds: "scenario" keeps the mission scenario's
    # integrator (fixed-step RK2 at 10 ms); "rk3_error_controlled" uses RK3
    # with error control (accuracy 1e-3, steps <= 10 ms). The fixed 10 ms
    # step is unstable in hard skid contact (the contact's tilt/lateral
    # damping scales with the normal load, h * 2 w_tilt * load > 2 at
    # load > 3.3): rough touchdowns in turbulence then blow up
    # (diverged_velocity); the error-controlled run of the same sample
    # does not.
    mission_integrator: str = "scenario"
    # Landing kind: samples flown together as one batched diagram
    # (campaigns.landing_batch); 1 flies every sample alone (the single
    # loop, campaigns.landing_loop). Batches are spread over the workers.
    batch_size: int = 256
    # Mission kind: whole missions flown together as one batched diagram
    # (campaigns.mission_batch); 1 flies every mission alone (the loop of
    # drake-quad mission). Each sample keeps its own camera scene, about
    # 30 MB on the flat field and 125 MB on the realistic one once it has
    # rendered, so this bounds a worker's memory.
    mission_batch_size: int = 16


def validate_montecarlo(c: MonteCarloConfig) -> None:
    """Raises ValueError naming the first bad field (``montecarlo.<path>``)."""
    o = ROOT
    check_choice(f"{o}.kind", c.kind, KINDS)
    if not isinstance(c.description, str):
        raise ValueError(f"{o}.description must be a string")
    check_int(f"{o}.n", c.n, 1, 100000)
    check_int(f"{o}.seed", c.seed, 0, 2**32 - 1)
    check_int(f"{o}.workers", c.workers, 0, 256)
    check_int(f"{o}.batch_size", c.batch_size, 1, 1024)
    check_int(f"{o}.mission_batch_size", c.mission_batch_size, 1, 256)
    check_range(f"{o}.duration", c.duration, 1.0, 1000.0)
    check_range(f"{o}.altitude", c.altitude, 1.0, 20.0)
    check_interval(f"{o}.capsule_x", c.capsule_x, -100.0, 100.0)
    check_interval(f"{o}.capsule_y", c.capsule_y, -100.0, 100.0)
    check_range(f"{o}.position_error_max", c.position_error_max, 0.0, 5.0)
    check_range(f"{o}.vision_sigma", c.vision_sigma, 0.0, 1.0)
    check_range(f"{o}.noise_sigma_z", c.noise_sigma_z, 0.0, 1.0)
    check_range(f"{o}.mass_variation", c.mass_variation, 0.0, 0.5)
    check_range(f"{o}.inertia_variation", c.inertia_variation, 0.0, 0.5)
    check_interval(f"{o}.rotor_limit", c.rotor_limit, 0.5, 1.5)
    c.wind.check(f"{o}.wind")
    check_range(f"{o}.transfer_time", c.transfer_time, 0.1, 100.0)
    check_range(f"{o}.landing_start", c.landing_start, 0.0, 500.0)
    if c.landing_start < c.transfer_time:
        raise ValueError(f"{o}.landing_start = {c.landing_start!r} must be "
                         f">= transfer_time = {c.transfer_time!r}")
    check_range(f"{o}.landing_beta", c.landing_beta, 0.05, 20.0)
    check_range(f"{o}.landing_c", c.landing_c, 0.0, 50.0)
    check_range(f"{o}.landing_final_height", c.landing_final_height, 0.0,
                0.25, lo_open=True)
    check_range(f"{o}.zone_radius", c.zone_radius, 0.0, 1.0, lo_open=True)
    check_range(f"{o}.crash_speed", c.crash_speed, 0.1, 20.0)
    check_range(f"{o}.imu_sigma", c.imu_sigma, 0.0, 10.0)
    check_range(f"{o}.imu_bias_max", c.imu_bias_max, 0.0, 5.0)
    check_range(f"{o}.time_step", c.time_step, 1e-4, 0.01)
    if not str(c.mission).endswith((".yaml", ".yml")):
        check_choice(f"{o}.mission", c.mission,
                     ("short", "default", "<a mission .yaml file>"))
    elif mission_file(c.mission) is None:
        raise ValueError(f"{o}.mission = {c.mission!r}: no such mission "
                         "file")
    check_choice(f"{o}.field", c.field, ("realistic", "flat"))
    check_choice(f"{o}.landing_controller", c.landing_controller,
                 LANDING_CONTROLLERS)
    check_choice(f"{o}.mission_integrator", c.mission_integrator,
                 ("scenario", "rk3_error_controlled"))
    for i, f in enumerate(c.faults):
        check_choice(f"{o}.faults[{i}]", f, sorted(FAULTS))
    if c.landing_start >= c.duration:
        raise ValueError(f"{o}.landing_start = {c.landing_start!r} must be "
                         f"< duration = {c.duration!r}")
    # The maximum rotor speed must still hover the heaviest vehicle.
    q = QuadrotorParams()
    m = (q.mass + CapsuleParams().mass) * (1 + c.mass_variation)
    w_min = q.hover_rotor_speed(m) / q.max_rotor_speed * 1.2
    if c.rotor_limit[0] < w_min:
        raise ValueError(
            f"{o}.rotor_limit[0] = {c.rotor_limit[0]!r} cannot hover the "
            f"heaviest vehicle with margin; allowed range: >= {w_min:.3f}")


def mission_file(name: str) -> pathlib.Path | None:
    """The mission YAML ``name`` names (from the working directory, else
    from the package's diagrams folder's parent), or None."""
    p = pathlib.Path(name)
    for candidate in (p, pathlib.Path(__file__).resolve().parents[2] / p):
        if candidate.is_file():
            return candidate
    return None


def load_montecarlo(filename) -> MonteCarloConfig:
    """``MonteCarloConfig()`` <- ``filename``, validated."""
    load_yaml(filename)  # a readable YAML mapping, else a named error
    config = load_typed(MonteCarloConfig, filename=pathlib.Path(filename),
                        root=ROOT)
    validate_montecarlo(config)
    return config


def montecarlo_from_dict(data) -> MonteCarloConfig:
    """The same from a mapping (the workers' payload, tests)."""
    if not isinstance(data, dict):
        raise ValueError(f"{ROOT} must be a mapping; got {data!r}")
    config = load_typed(MonteCarloConfig, data=data, root=ROOT)
    validate_montecarlo(config)
    return config


def config_to_dict(config: MonteCarloConfig) -> dict:
    return dc.asdict(config)


__all__ = ["CampaignWindSection", "KINDS", "MonteCarloConfig",
           "ZONE_OF_REACH", "config_to_dict", "load_montecarlo",
           "mission_file",
           "montecarlo_from_dict", "validate_montecarlo"]
