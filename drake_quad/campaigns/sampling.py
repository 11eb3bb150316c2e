"""Monte Carlo samples: what is random about one sample, from its seed alone,
and the scenario it flies.

Sample ``i`` has the seed ``sample_seed(config.seed, i)``; :func:`draw_sample`
draws everything random about it (capsule position, stored-position error,
vision error, Dryden heading and state seed, noise seed, mass/inertia
factors, rotor limit, accelerometer bias) from that seed, so ``--replay
SEED`` rebuilds it exactly. The draw becomes data of the mission scenario:
:func:`mission_scenario_for` (mission kinds: a complete MissionScenario that
``drake-quad mission --scenario`` replays) or :func:`landing_loop_for` (the
landing kind: the same sections around the one landing loop).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.systems.analysis import SimulatorConfig

from drake_quad.campaigns.fault_catalog import FAULTS
from drake_quad.campaigns.landing_loop import LandingLoop
from drake_quad.campaigns.mc_schema import (MonteCarloConfig, config_to_dict,
                                            mission_file)
from drake_quad.mission.faults import true_parameters
from drake_quad.mission.scenario import (
    FaultSection, ImuSection, MissionScenario, NoiseSection,
    TurbulenceSection, WindSection, load_mission, short_scenario, validate)
from drake_quad.scenario.loading import load_typed
from drake_quad.vision.field import FieldConfig


def sample_seed(base_seed: int, index: int) -> int:
    """The seed of sample ``index``: independent streams from one base."""
    return int(np.random.SeedSequence([int(base_seed), int(index)])
               .generate_state(1)[0])


def draw_sample(config: MonteCarloConfig, seed: int) -> dict:
    """Everything random about one sample, from its seed alone (the draw
    order is fixed: a given seed keeps its values)."""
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
        "imu_bias_x": float(rng.uniform(-1.0, 1.0) * config.imu_bias_max),
        "imu_bias_y": float(rng.uniform(-1.0, 1.0) * config.imu_bias_max),
        "imu_bias_z": float(rng.uniform(-1.0, 1.0) * config.imu_bias_max),
    }


def imu_bias(sample: dict) -> tuple:
    """(bx, by, bz) [m/s^2] of a sample (zero for rows without them)."""
    return tuple(float(sample.get(f"imu_bias_{a}", 0.0)) for a in "xyz")


def fault_section_for(config: MonteCarloConfig, sample: dict) -> FaultSection:
    """The sample's true-vehicle perturbations and turbulence as data."""
    d = config.wind.dryden
    return FaultSection(
        mass_factor=sample["mass_factor"],
        inertia_factors=[sample[f"inertia_factor_{a}"] for a in "xyz"],
        rotor_limit_factors=[sample["rotor_limit_factor"]] * 4,
        turbulence=TurbulenceSection(
            wind_speed_20ft=d.wind_speed_20ft, altitude=d.altitude,
            min_advection_speed=d.min_advection_speed,
            heading=sample["dryden_heading"],
            state_seed=sample["dryden_state_seed"]) if d.enabled else None)


def perturbed_parameters(plant, sample: dict) -> np.ndarray:
    """The plant's parameter vector with the sample's mass and inertia
    factors (mission.faults.true_parameters)."""
    cfg = plant.config()
    faults = FaultSection(
        mass_factor=sample["mass_factor"],
        inertia_factors=[sample[f"inertia_factor_{a}"] for a in "xyz"])
    return true_parameters(cfg.parameter_vector(), faults, cfg.capsule.mass)


def _wind(config: MonteCarloConfig) -> WindSection | None:
    w = config.wind
    return (WindSection(alpha=list(w.alpha), beta=list(w.beta),
                        frequency=w.frequency) if w.sinusoid else None)


def base_mission(config: MonteCarloConfig) -> MissionScenario:
    """The campaign's base mission (no sample): short, default or a mission
    file's, no replay recording, the campaign's controller, integrator,
    wind and noise."""
    if config.mission == "short":
        base = short_scenario()
    elif config.mission == "default":
        base = MissionScenario()
    else:
        base = load_mission(mission_file(config.mission))
    # The seeded noise streams: a sample draws the same noise flown alone
    # or in a batch of missions (campaigns.mission_batch).
    kw = dict(meshcat_period=0.0, save_frames=False, noise_streams="seeded",
              landing_controller=config.landing_controller,
              wind=_wind(config),
              noise=NoiseSection(sigma={"z": config.noise_sigma_z})
              if config.noise_sigma_z > 0 else None)
    if config.field == "flat":
        kw["field"] = FieldConfig(realistic=False)
    if config.mission_integrator == "rk3_error_controlled":
        kw["simulator"] = SimulatorConfig(
            integration_scheme="runge_kutta3", max_step_size=0.01,
            use_error_control=True, accuracy=1e-3)
    return dataclasses.replace(base, **kw)


def mission_scenario_for(config: MonteCarloConfig,
                         sample: dict) -> MissionScenario:
    """The complete MissionScenario of one sample (validated)."""
    s = dataclasses.replace(
        base_mission(config),
        description=f"{config.description}: sample seed {sample['seed']}",
        seed=int(sample["drake_seed"]),
        survey_points=[[sample["capsule_x"], sample["capsule_y"]]],
        position_error=[sample["eps_x"], sample["eps_y"]],
        imu=ImuSection(sigma=[config.imu_sigma] * 3,
                       bias=list(imu_bias(sample))),
        faults=fault_section_for(config, sample))
    validate(s)
    return s


def fault_scenario(config: MonteCarloConfig, name: str) -> MissionScenario:
    """The base mission with fault ``name``'s overlay (typed merge)."""
    if name not in FAULTS:
        raise ValueError(f"fault = {name!r}; allowed: {sorted(FAULTS)}")
    s = load_typed(MissionScenario, data=FAULTS[name].changes,
                   defaults=base_mission(config), root="mission")
    s = dataclasses.replace(s, description=f"fault {name}: "
                            f"{FAULTS[name].description}")
    validate(s)
    return s


def landing_loop_for(config: MonteCarloConfig, sample: dict) -> LandingLoop:
    """The retrieval landing of one sample (landing kind)."""
    sections = MissionScenario(
        seed=int(sample["drake_seed"]), wind=_wind(config),
        noise=NoiseSection(sigma={"z": config.noise_sigma_z},
                           sampling_interval=0.01),
        imu=ImuSection(sigma=[config.imu_sigma] * 3,
                       bias=list(imu_bias(sample))),
        faults=fault_section_for(config, sample),
        landing_controller=config.landing_controller,
        landing_beta=config.landing_beta, landing_c=config.landing_c,
        landing_final_height=config.landing_final_height,
        controller_rate=100.0)
    return LandingLoop(
        sections=sections, altitude=config.altitude,
        stored_xy=(sample["capsule_x"] - sample["eps_x"],
                   sample["capsule_y"] - sample["eps_y"]),
        estimate_xy=(sample["capsule_x"] + sample["vision_dx"],
                     sample["capsule_y"] + sample["vision_dy"]),
        transfer_time=config.transfer_time,
        landing_start=config.landing_start, duration=config.duration,
        time_step=config.time_step)


def fault_names(config: MonteCarloConfig) -> list:
    return list(config.faults) or sorted(FAULTS)


def campaign_payloads(config: MonteCarloConfig, n: int | None = None,
                      start: int = 0):
    """One JSON-ready payload per sample (or per fault): samples ``start``
    .. ``start + n - 1`` (n: the config's)."""
    cfg = config_to_dict(config)
    if config.kind == "faults":
        return [{"config": cfg, "index": i, "seed": 0, "fault": f}
                for i, f in enumerate(fault_names(config))]
    n = config.n if n is None else n
    return [{"config": cfg, "index": i, "seed": sample_seed(config.seed, i)}
            for i in range(start, start + n)]


__all__ = ["base_mission", "campaign_payloads", "draw_sample",
           "fault_names", "fault_scenario", "fault_section_for", "imu_bias",
           "landing_loop_for", "mission_scenario_for", "perturbed_parameters",
           "sample_seed"]
