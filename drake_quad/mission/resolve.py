"""One resolved configuration: a mission scenario -> every parameter that flies.

:func:`resolve_mission` is the only place where the mission's parameters
are assembled; :func:`drake_quad.mission.diagram.MakeMissionDiagram` builds
from its result and nothing else, ``mission.json`` carries it as
``resolved``, and ``drake-quad mission --print-config`` prints it back as a
scenario (:func:`resolved_scenario`) that ``--scenario`` accepts.

The layers, in order (a later one wins):

1. the parameter dataclasses' defaults (``SupervisorParams``,
   ``PlantConfig``, the gains of ``control.gains``, ``HandCameraConfig``, ...);
2. what the mission derives from the scenario and the plant
   (:func:`derived_supervisor_fields`): the speeds and the landing
   profile of the scenario, the skid height (``QuadrotorParams``) and the
   zone of reach (``ArmParams``), the touchdown thrust from the vehicle's
   weight, and the spool-down of the ``imu_aided`` landing controller;
3. the scenario's ``supervisor`` section (every field optional; a field it
   sets wins).

Each physical constant is read from its owner and passed down: the skid
height from ``QuadrotorParams`` to the supervisor and the rendered vehicle,
the zone of reach zeta (Eq 5.1) from ``ArmParams`` to the supervisor and
the capsules.
"""

from __future__ import annotations

import copy
import dataclasses as dc
import math

import yaml

from pydrake.systems.analysis import SimulatorConfig

from drake_quad.control.gains import (ArmPdGains, BacksteppingGains,
                                      LandingAdrcGains, LandingController,
                                      landing_controller_gains)
from drake_quad.mission.capsules.physics import CapsuleLayout, CapsuleWorld
from drake_quad.mission.visiting_order import plan_order
from drake_quad.mission.scenario import (FaultSection, MissionScenario,
                                         SupervisorSection,
                                         supervisor_overrides, validate)
from drake_quad.mission.supervisor.params import MissionPlan, SupervisorParams
from drake_quad.mission.transit.section import (ResolvedTransit,
                                                resolve_transit)
from drake_quad.plants import NoiseParams, PlantConfig, WindParams
from drake_quad.plants.imu import ImuParams
from drake_quad.scenario.loading import config_values, dump_data
from drake_quad.vision.camera import HandCameraConfig
from drake_quad.vision.capsule_geometry import cap_lean
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.mission_field import mission_burials
from drake_quad.vision.vehicle_shape import VehicleShape

@dc.dataclass(frozen=True, kw_only=True)
class PlanInfo:
    """The plan as the report describes it."""
    # Visiting order (indices into the scenario's survey points).
    order: tuple
    # [m] tour length of the order; [m] total distance of the sorties.
    tour_length: float
    sortie_distance: float
    # [m] survey points and stored points (x, y), in visiting order.
    survey_points: tuple
    stored_points: tuple


@dc.dataclass(frozen=True, kw_only=True)
class Controllers:
    """The controllers that fly (Chapter 4) and their rate."""
    # [s] sample period of the flight, landing and arm controllers.
    period: float
    # Backstepping with the position loop (Table 6.2) for the flight.
    flight: BacksteppingGains
    # The landing ADRC's name (control.gains.LANDING_CONTROLLERS), its
    # parts and its Table 6.4 landing gains.
    landing_name: str
    landing: LandingController
    landing_adrc: LandingAdrcGains
    # Arm PD (Table 6.5).
    arm: ArmPdGains


@dc.dataclass(frozen=True, kw_only=True)
class RunSettings:
    """How the mission is simulated and recorded."""
    # Every noise source's seeded stream (drake_quad.plants.noise).
    seed: int
    # [s] longest simulated time; logger period; Meshcat period (0: none).
    duration: float
    log_period: float
    meshcat_period: float
    save_frames: bool
    # The integrator (a copy of the scenario's; SimulatorConfig defines no
    # ``==``, so the settings compare by ``simulator_values``).
    simulator: SimulatorConfig = dc.field(compare=False)
    simulator_values: tuple = dc.field(init=False, repr=False)

    def __post_init__(self):
        object.__setattr__(self, "simulator_values",
                           config_values(self.simulator))


@dc.dataclass(frozen=True, kw_only=True)
class ResolvedMission:
    """The complete parameter set a mission flies (see the module doc)."""
    description: str
    deploy: bool
    retrieve: bool
    # [J] impact energy the report checks each release against (5.2.1).
    required_impact_energy: float
    plant: PlantConfig
    plan: MissionPlan
    plan_info: PlanInfo
    supervisor: SupervisorParams
    controllers: Controllers
    camera: HandCameraConfig
    vehicle_shape: VehicleShape
    capsule_world: CapsuleWorld
    capsules: CapsuleLayout
    wind: WindParams | None
    noise: NoiseParams | None
    # The accelerometer; None when the landing controller reads none.
    imu: ImuParams | None
    # The scenario's fault injection, as written (a copy; the descent
    # offset is also in ``supervisor``, the ground capsules in ``capsules``).
    faults: FaultSection
    # The survey field the camera sees (vision.field), as written.
    field: FieldConfig
    run: RunSettings
    # Optimised transit legs and the keep-out cylinders (Section 7.3; off
    # by default).
    transit: ResolvedTransit


def mission_plant(scenario: MissionScenario) -> PlantConfig:
    """Plant B with the capsule in the hand when the mission deploys."""
    return PlantConfig(model="B", payload_attached=scenario.deploy)


def mission_plan(scenario: MissionScenario,
                 plant: PlantConfig | None = None
                 ) -> tuple[MissionPlan, PlanInfo]:
    """The supervisor's plan (points in visiting order, stored points off by
    epsilon) and a description of it for the report."""
    plant = mission_plant(scenario) if plant is None else plant
    pts = [tuple(p) for p in scenario.survey_points]
    base = tuple(scenario.base)
    order, length = plan_order(base, pts, method=scenario.order)
    ex, ey = scenario.position_error
    ordered = [pts[i] for i in order]
    stored = [(x - ex, y - ey) for (x, y) in ordered]  # eps = (x,y)-(x*,y*)
    plan = MissionPlan(
        base_xy=base,
        deploy_points=tuple(ordered) if scenario.deploy else (),
        retrieve_points=tuple(stored) if scenario.retrieve else (),
        cruise_altitude=scenario.cruise_altitude,
        # h is the capsule's height at release (its potential energy); the
        # body flies attach_depth above it.
        release_height=scenario.release_height
        + plant.capsule.attach_depth)
    # One capsule per sortie (the hand holds one): base -> point -> base
    # for every deployment and every retrieval; the planned order fixes the
    # sequence, the length is order-independent.
    sortie = sum(2.0 * math.dist(base, p) for p in
                 (ordered if scenario.deploy else [])
                 + (stored if scenario.retrieve else []))
    return plan, PlanInfo(
        order=tuple(order), tour_length=length, sortie_distance=sortie,
        survey_points=tuple(ordered), stored_points=tuple(stored))


def derived_supervisor_fields(scenario: MissionScenario,
                              plant: PlantConfig) -> dict:
    """Layer 2: the SupervisorParams fields the mission derives."""
    kw = dict(cruise_speed=scenario.cruise_speed,
              climb_speed=scenario.climb_speed,
              landing_beta=scenario.landing_beta,
              landing_c=scenario.landing_c,
              landing_final_height=scenario.landing_final_height,
              descent_offset=tuple(scenario.faults.descent_offset),
              skid_height=plant.quad.skid_height,
              reach_radius=plant.arm.reach_radius,
              # Touchdown evidence: U1 below 70 % of what hovers the
              # lighter vehicle in full ground effect (docs/decisions.md,
              # "Touchdown thrust").
              touchdown_thrust=0.7 * plant.hover_thrust(False)
              / plant.quad.ground_effect_max)
    if landing_controller_gains(scenario.landing_controller).altitude_imu \
            is not None:
        # The imu_aided spool-down, not a flare (docs/decisions.md,
        # "Spool-down of the imu_aided landing").
        kw.update(flare_altitude=0.18, flare_max_speed=0.15, flare_time=2.0)
    return kw


def resolve_supervisor(scenario: MissionScenario,
                       plant: PlantConfig | None = None) -> SupervisorParams:
    """Layers 1-3 for the supervisor (see the module doc)."""
    plant = mission_plant(scenario) if plant is None else plant
    kw = derived_supervisor_fields(scenario, plant)
    for name, value in supervisor_overrides(scenario.supervisor).items():
        kw[name] = tuple(value) if isinstance(value, list) else value
    try:
        return SupervisorParams(**kw)
    except ValueError as e:
        raise ValueError(f"mission.supervisor: {e}") from None


def _capsule_layout(scenario: MissionScenario, plant: PlantConfig,
                    release_height: float) -> CapsuleLayout:
    n, initial = len(scenario.survey_points), None
    if not scenario.deploy:
        gc = tuple(tuple(p) for p in scenario.faults.ground_capsules)
        n, initial = max(1, len(gc)), (gc or None)
    # How each capsule rests in a realistic field's soil: the burial the
    # camera scene draws them with (vision.mission_field), whose lean puts
    # the cap, where the hand closes, beside the base point.
    cap = plant.capsule
    burials = mission_burials(
        scenario.field, seed=scenario.seed, n_capsules=n,
        release_height=release_height, capsule_mass=cap.mass,
        gravity=plant.quad.gravity, body_radius=cap.body_radius,
        body_length=cap.body_length)
    # The first capsule in the hand, the rest in the rack beside the base
    # (1 m back, 1 m to the side, clear of the landing).
    return CapsuleLayout(count=n, initial_positions=initial,
                         in_hand=1 if scenario.deploy else 0,
                         rack_xy=(scenario.base[0] - 1.0,
                                  scenario.base[1] - 1.0),
                         lean_offsets=tuple(cap_lean(b) for b in burials)
                         if burials else None)


def resolve_mission(scenario: MissionScenario | None = None,
                    plant_config: PlantConfig | None = None
                    ) -> ResolvedMission:
    """Every parameter the mission of ``scenario`` flies (validated first;
    ``scenario`` is not mutated). ``plant_config``: default Plant B with the
    capsule in the hand when the mission deploys."""
    s = MissionScenario() if scenario is None else scenario
    validate(s)
    plant = mission_plant(s) if plant_config is None else plant_config
    plan, info = mission_plan(s, plant)
    period = 1.0 / s.controller_rate
    landing = landing_controller_gains(s.landing_controller)
    return ResolvedMission(
        description=s.description, deploy=s.deploy, retrieve=s.retrieve,
        required_impact_energy=s.required_impact_energy,
        plant=plant, plan=plan, plan_info=info,
        supervisor=resolve_supervisor(s, plant),
        controllers=Controllers(
            period=period, flight=BacksteppingGains(),
            landing_name=s.landing_controller, landing=landing,
            landing_adrc=LandingAdrcGains(), arm=ArmPdGains()),
        camera=HandCameraConfig(rate_hz=s.camera_rate),
        vehicle_shape=VehicleShape.from_params(plant.quad),
        capsule_world=CapsuleWorld(gravity=plant.quad.gravity,
                                   reach_radius=plant.arm.reach_radius,
                                   rate_hz=s.capsule_rate),
        capsules=_capsule_layout(s, plant, plan.release_height),
        wind=None if s.wind is None else s.wind.params("mission.wind"),
        noise=None if s.noise is None else s.noise.params("mission.noise"),
        imu=(None if landing.altitude_imu is None
             else s.imu.params(period, "mission.imu")),
        faults=copy.deepcopy(s.faults),
        field=copy.deepcopy(s.field),
        run=RunSettings(seed=s.seed, duration=s.duration,
                        log_period=s.log_period,
                        meshcat_period=s.meshcat_period,
                        save_frames=s.save_frames,
                        simulator=copy.deepcopy(s.simulator)),
        transit=resolve_transit(
            s.transit, plan=plan, seed=s.seed, plant=plant,
            flight=BacksteppingGains(),
            speeds=(s.cruise_speed, s.climb_speed)))


def resolved_scenario(scenario: MissionScenario) -> MissionScenario:
    """``scenario`` with its supervisor section filled with every resolved
    value: the scenario form of the resolved configuration (what
    ``--print-config`` prints; loading it resolves to the same mission)."""
    sup = resolve_supervisor(scenario)
    fields = {f.name for f in dc.fields(SupervisorSection)}
    values = {k: (list(v) if isinstance(v, tuple) else v)
              for k, v in dc.asdict(sup).items() if k in fields}
    return dc.replace(scenario, supervisor=SupervisorSection(**values))


def print_config_yaml(scenario: MissionScenario) -> str:
    """The YAML ``--print-config`` prints: :func:`resolved_scenario`, which
    ``--scenario`` loads back to the same resolved mission."""
    head = ("# The resolved configuration of this mission (drake-quad "
            "mission --print-config);\n# every supervisor field is the value "
            "that flies. Load it back with --scenario.\n")
    data = dump_data(resolved_scenario(scenario), MissionScenario)
    return head + yaml.safe_dump(data, sort_keys=False,
                                 default_flow_style=None, width=78)


def resolved_as_dict(resolved: ResolvedMission) -> dict:
    """A JSON-able dict of ``resolved`` (mission.json's ``resolved``)."""
    def plain(v):
        if dc.is_dataclass(v) and not isinstance(v, type):
            return {f.name: plain(getattr(v, f.name)) for f in dc.fields(v)
                    if f.repr}
        if hasattr(type(v), "__fields__"):   # a Drake config struct
            return dict(config_values(v))
        if isinstance(v, (list, tuple)):
            return [plain(x) for x in v]
        if hasattr(v, "item"):   # numpy scalars
            return v.item()
        return v
    return plain(resolved)


__all__ = ["Controllers", "PlanInfo", "ResolvedMission",
           "RunSettings", "derived_supervisor_fields",
           "mission_plan", "mission_plant", "print_config_yaml",
           "resolve_mission",
           "resolve_supervisor", "resolved_as_dict", "resolved_scenario"]
