"""MakeMissionDiagram: the whole hybrid system of Fig 5.1 as one Drake Diagram::

    supervisor.reference -> flight_controller (backstepping + position loop)
                         -> landing_controller (ADRC, ESO b0 = G)
    controller_selector (supervisor.controller_mode, thrust_limit held
                         by thrust_limit_hold at the control rate)
                         -> mixer -> plant (B)
    wind -> plant.wind;  plant.state -> sensor_noise -> controllers, supervisor
    capsules (true state, release, gripper, reload, unload)
                                            -> plant.payload_attached,
                                               plant.external_force,
                                               flight_controller.payload_attached
    supervisor.arm_command -> arm_controller (PD, Eq 4.100) -> arm
    scene_graph <- quadrotor_geometry, capsule_i_geometry, ground
    eye_in_hand_camera -> capsule_vision (enabled = supervisor.camera_enabled)
                       -> supervisor (capsule_position_W, valid, age)
    logger_*: VectorLogSinks

Every subsystem is named; :data:`LOGGERS` lists the loggers. A list of n
missions gives the same diagram at width n (drake_quad.plants.width): the
same systems, names and wires, each port n samples wide, one sample per
mission (what a batch of missions flies, drake_quad.mission.fly).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    LogVectorOutput, Multiplexer, SparseMatrixGain, ZeroOrderHold)

from drake_quad.control import (
    AdrcController, ArmPdController, BacksteppingController)
from drake_quad.mission import faults
from drake_quad.mission.capsules.sensor_capsules import SensorCapsules
from drake_quad.mission.supervisor.controller_selector import ControllerSelector
from drake_quad.mission.resolve import (
    ResolvedMission, resolve_mission)
from drake_quad.mission.scenario import MissionScenario
from drake_quad.mission.supervisor.system import Supervisor
from drake_quad.mission.wiring import ConnectMission, navigation_pick
from drake_quad.mission.transit.controller import (TransitController,
                                                   plan_transit_legs)
from drake_quad.mission.supervisor.mode_spec import TRANSIT_MODES
from drake_quad.planning.obstacle_monitor import ObstacleMonitor
from drake_quad.planning.obstacle_scene import AddObstacles
from drake_quad.planning.online_planner import OnlinePlanner
from drake_quad.plants import (
    PrismaticArm, QuadrotorPlant, RotorMixer, SensorNoise)
from drake_quad.plants.imu import Accelerometer
from drake_quad.plants.width import SAMPLE_MASK, AddSampleMask
from drake_quad.vision.camera_scene import AddCameraScene, CameraSceneSpec

LOGGERS = {
    "logger_state": "plant.state: true state (12)",
    "logger_measured_state": "state fed to controllers and supervisor (12)",
    "logger_reference": "supervisor.reference (18)",
    "logger_U": "mixer.U: achieved U1..U4 (4)",
    "logger_mode": "supervisor.mode (1)",
    "logger_controller_mode": "supervisor.controller_mode (1)",
    "logger_camera_enabled": "supervisor.camera_enabled (1)",
    "logger_capsule_status": "capsules.status (one per capsule)",
    "logger_payload": "capsules.payload_attached (1)",
    "logger_arm_state": "arm.arm_state (2)",
    "logger_vision": "capsule_vision: position_W (3), valid, age",
    "logger_transit_reference": "transit_controller.reference_state (12; "
                                "only with transit enabled)",
    "logger_planner_reference": "online_planner.reference (18; only with "
                                "the online planner)",
    "logger_planner_status": "online_planner.status (4; only with the "
                             "online planner)",
    "logger_clearance": "obstacle_monitor.clearance (1; only with "
                        "obstacles)",
}


def AddVehicle(builder: DiagramBuilder, config, *, fault_section,
               noise, seed=0, n: int = 1) -> tuple:
    """The vehicle every closed loop of the mission flies: Plant B
    (``plant``), the one attitude-priority ``RotorMixer`` with the fault
    section's per-rotor limits (``mixer``), and ``sensor_noise`` when
    ``noise`` (NoiseParams) is not None (``seed``: its seeded numpy stream,
    plants.noise). Width ``n``: ``fault_section`` and ``seed`` one per
    sample (sequences of n). Returns (plant, mixer, the state port the
    controllers read)."""
    plant = builder.AddNamedSystem("plant", QuadrotorPlant(config, n=n))
    mixer = builder.AddNamedSystem("mixer", RotorMixer(
        params=config.quad, n=n,
        limits=faults.rotor_limits(fault_section, config.quad)))
    builder.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    builder.Connect(mixer.GetOutputPort("Omega_r"),
                    plant.GetInputPort("Omega_r"))
    if noise is None:
        return plant, mixer, plant.GetOutputPort("state")
    sensor = builder.AddNamedSystem("sensor_noise", SensorNoise(
        params=noise, seed=seed, n=n))
    builder.Connect(plant.GetOutputPort("state"), sensor.GetInputPort("state"))
    return plant, mixer, sensor.GetOutputPort("measured_state")


# ResolvedMission fields a sample of a batch has of its own (its draws and
# its plan); every other field is the batch's (check_shared).
PER_SAMPLE = ("description", "plan", "plan_info", "imu", "faults", "run",
              "capsules", "transit", "supervisor")


def check_shared(missions: list) -> None:
    """Raises ValueError naming the first field of ``missions`` (resolved)
    that differs from ``missions[0]``'s where a diagram of width n shares
    it, or that only the single mission flies (obstacles, the online
    planner)."""
    first = missions[0]
    for k, r in enumerate(missions):
        where = f"mission batch: missions[{k}]"
        t = r.transit
        if t.online is not None or t.obstacles:
            raise ValueError(f"{where}.transit has obstacles or the online "
                             "planner; a batch flies neither (fly it alone)")
        for fld in dataclasses.fields(ResolvedMission):
            if fld.name not in PER_SAMPLE and \
                    getattr(r, fld.name) != getattr(first, fld.name):
                raise ValueError(f"{where}.{fld.name} differs from "
                                 "missions[0]'s; a batch shares it")
        shared = [(f"run.{a}", getattr(r.run, a), getattr(first.run, a))
                  for a in ("duration", "log_period", "simulator_values")]
        shared.append(("transit.enabled", t.enabled, first.transit.enabled))
        shared.append(("supervisor (but descent_offset)", dataclasses.replace(
            r.supervisor, descent_offset=(0.0, 0.0)), dataclasses.replace(
                first.supervisor, descent_offset=(0.0, 0.0))))
        shared.append(("imu (sigma, period)",
                       None if r.imu is None else (r.imu.sigma, r.imu.period),
                       None if first.imu is None else (first.imu.sigma,
                                                       first.imu.period)))
        shared.append(("capsules.count", r.capsules.count,
                       first.capsules.count))
        for name, mine, theirs in shared:
            if mine != theirs:
                raise ValueError(f"{where}.{name} differs from "
                                 "missions[0]'s; a batch shares it")
        faults.check_turbulence_shared(r.faults.turbulence,
                                       first.faults.turbulence, where)


def shared_groups(missions: list) -> list:
    """``missions`` (resolved) in groups that can each fly as one diagram
    (:func:`check_shared` passes): lists of indices, each mission in the
    first group whose first mission it shares with, in order."""
    groups = []
    for k, r in enumerate(missions):
        for group in groups:
            try:
                check_shared([missions[group[0]], r])
            except ValueError:
                continue
            group.append(k)
            break
        else:
            groups.append([k])
    return groups


def _kron_rows(pick: np.ndarray, n: int) -> np.ndarray:
    """A per-sample selection matrix ``pick`` (rows, cols) on component-
    major signals of n samples (``pick`` itself at n = 1)."""
    return pick if n == 1 else np.kron(pick, np.eye(n))


def MakeMissionDiagram(mission=None, *, meshcat=None) -> Diagram:
    """The mission diagram of a resolved configuration, or of width n of a
    list of n of them (a :class:`MissionScenario` is resolved first by
    :func:`drake_quad.mission.resolve.resolve_mission`; it is never
    mutated). Every parameter comes from the resolved configurations.

    Width n (drake_quad.plants.width): every block is the one system at
    width n, each sample with its own plan, seeds, faults, capsule layout,
    transit legs and camera scene (``scene_graph_j``, ``eye_in_hand_camera_j``);
    what the samples share is checked first (:func:`check_shared`), and a
    ``sample_frozen`` source feeds every block's ``frozen`` input. One
    mission (n = 1) has no ``sample_frozen`` and exports
    ``camera.color_image``; every width exports ``plant.state``.

    ``meshcat``: a Meshcat instance to add a MeshcatVisualizer to (its
    publish period is ``run.meshcat_period``; n = 1 only), or None.

    ``faults`` (drake_quad.mission.faults, data of ``mission.faults``) set
    the rotor limits, add turbulence and gusts to the wind and gate the
    camera.
    """
    missions = as_resolved_list(mission)
    n = len(missions)
    if n > 1:
        check_shared(missions)
        if meshcat is not None:
            raise ValueError("MakeMissionDiagram: meshcat needs one mission "
                             f"(n = 1), got n = {n}")

    def each(values):   # one value per sample, the value itself at n = 1
        return values[0] if n == 1 else list(values)

    r = missions[0]
    config = r.plant
    ctrl = r.controllers
    period = ctrl.period
    lc = ctrl.landing

    # Every noise source draws the seeded numpy stream of run.seed.
    seed = each([m.run.seed for m in missions])
    fault_section = each([m.faults for m in missions])
    b = DiagramBuilder()
    systems = {}
    if n > 1:  # the per-sample frozen flags (plants.width)
        systems[SAMPLE_MASK] = AddSampleMask(b, n)
    plant, mixer, measured = AddVehicle(b, config, fault_section=fault_section,
                                        noise=r.noise, seed=seed, n=n)
    systems.update(plant=plant, mixer=mixer)

    def add(name, system):
        systems[name] = b.AddNamedSystem(name, system)
        return system

    add("flight_controller", BacksteppingController(
        plant_config=config, gains=ctrl.flight, period=period,
        payload_attached=r.deploy, n=n))
    landing = add("landing_controller", AdrcController(
        plant_config=config, gains=lc.gains, landing=ctrl.landing_adrc,
        position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
        period=period, n=n))
    if r.imu is not None:
        add("accelerometer", Accelerometer(params=r.imu, seed=seed) if n == 1
            else Accelerometer(params=r.imu, seed=seed, n=n,
                               biases=[m.imu.bias for m in missions]))
    add("controller_selector", ControllerSelector(params=config.quad, n=n))
    plans = [m.plan for m in missions]
    if r.transit.enabled:
        # Section 7.3: the legs planned before the flight; the supervisor
        # times each transfer that flies one by its planned duration.
        legs = [plan_transit_legs(m.transit) for m in missions]
        plans = [dataclasses.replace(
            p, transit_match_radius=m.transit.match_radius,
            transit_legs=tuple((pl.leg.start, pl.leg.goal,
                                pl.result.final_time, pl.leg.phase)
                               for pl in one))
            for p, m, one in zip(plans, missions, legs)]
        add("transit_controller", TransitController(
            transit=each([m.transit for m in missions]), legs=each(legs),
            period=period, n=n))
    t = r.transit
    if t.online is not None:
        # Section 7.3 online: the planner feeds the flight controller in
        # the transit modes (mission.wiring).
        add("online_planner", OnlinePlanner(
            settings=t.online, obstacles=t.obstacles, known=t.known or None,
            active_modes=tuple(int(m) for m in TRANSIT_MODES)))
    if t.obstacles:
        add("obstacle_monitor", ObstacleMonitor(
            obstacles=t.obstacles, body_radius=t.body_radius,
            stop_on_collision=t.end_on_collision))
    supervisor = add("supervisor", Supervisor(
        plan=each(plans), params=each([m.supervisor for m in missions]),
        n=n))
    add("thrust_limit_hold", ZeroOrderHold(period, n))
    if lc.altitude_imu is not None:
        add("navigation_state_mux", Multiplexer([12 * n, 12 * n]))
        # A 0/1 selection: sparse, the same sums on finite values as a
        # dense product at a fraction of its cost, and a non-finite entry
        # stays in its own sample's row.
        pick = navigation_pick()
        add("navigation_state", SparseMatrixGain(scipy.sparse.csc_matrix(
            pick if n == 1 else np.hstack([_kron_rows(pick[:, :12], n),
                                           _kron_rows(pick[:, 12:], n)]))))
    wind = faults.AddWind(b, r.wind, fault_section,
                          mode_port=supervisor.GetOutputPort("mode"),
                          period=period, drag=config.quad.drag_translation,
                          seed=seed, n=n)
    # Capsules: one per sortie (capsule_physics.CapsuleLayout).
    capsules = add("capsules", SensorCapsules(
        layout=each([m.capsules for m in missions]),
        params=each([m.plant.capsule for m in missions]),
        world=each([m.capsule_world for m in missions]), n=n))
    add("arm", PrismaticArm(config.arm, config.quad.gravity, n=n))
    add("arm_controller", ArmPdController(
        arm=config.arm, gains=ctrl.arm, gravity=config.quad.gravity,
        target=0.0, period=period, n=n))
    # Fig 5.1's wires, declared once (mission.wiring).
    ConnectMission(b, systems, measured=measured, wind=wind)

    # Vision (vision.camera_scene): scene, survey field (ground, clutter, sun,
    # burial, optics), the transit section's keep-out cylinders, the capsules,
    # eye-in-hand camera, CapsuleVision; one scene per sample. The camera pose
    # comes from the landing ADRC's ESO estimate (the noise-modified altitude
    # ESO of Eq 4.76 filters sigma_z = 0.14 m, which would otherwise scale the
    # projected position near the ground).
    scene = AddCameraScene(
        b, each([camera_scene_spec(m) for m in missions]),
        state_port=plant.GetOutputPort("state"),
        estimated_state_port=landing.GetOutputPort("estimated_state"),
        capsule_pose_ports=[capsules.position_port(i)
                            for i in range(r.capsules.count)],
        enabled_port=faults.GateCamera(
            b, fault_section, period=period, n=n,
            enabled_port=supervisor.GetOutputPort("camera_enabled"),
            mode_port=supervisor.GetOutputPort("mode")),
        frozen_port=(systems[SAMPLE_MASK].get_output_port() if n > 1
                     else None))
    vision = scene.vision
    b.Connect(vision.GetOutputPort("capsule_position_W"),
              supervisor.GetInputPort("capsule_position_W"))
    b.Connect(vision.GetOutputPort("valid"),
              supervisor.GetInputPort("capsule_valid"))
    b.Connect(vision.GetOutputPort("age"),
              supervisor.GetInputPort("capsule_age"))

    if meshcat is not None and r.run.meshcat_period > 0:
        from pydrake.geometry import (MeshcatVisualizer,
                                      MeshcatVisualizerParams)
        MeshcatVisualizer.AddToBuilder(
            b, scene.scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=r.run.meshcat_period))
    _AddLoggers(b, systems, measured=measured, vision=vision,
                period=r.run.log_period, n=n)
    if n == 1:
        b.ExportOutput(scene.sensors[0].color_image_output_port(),
                       "camera.color_image")
    b.ExportOutput(plant.GetOutputPort("state"), "plant.state")
    diagram = b.Build()
    diagram.set_name("mission")
    return diagram


def _AddLoggers(b, systems, *, measured, vision, period, n) -> None:
    """The VectorLogSinks of :data:`LOGGERS` whose source exists."""
    def log(port, name):
        sink = LogVectorOutput(port, b, period)
        sink.set_name(name)

    def out(system, port):
        return systems[system].GetOutputPort(port)

    log(out("plant", "state"), "logger_state")
    log(measured, "logger_measured_state")
    log(out("supervisor", "reference"), "logger_reference")
    log(out("mixer", "U"), "logger_U")
    log(out("supervisor", "mode"), "logger_mode")
    log(out("supervisor", "controller_mode"), "logger_controller_mode")
    log(out("supervisor", "camera_enabled"), "logger_camera_enabled")
    log(out("capsules", "status"), "logger_capsule_status")
    log(out("capsules", "payload_attached"), "logger_payload")
    log(out("arm", "arm_state"), "logger_arm_state")
    mux = b.AddNamedSystem("vision_mux", Multiplexer([3 * n, n, n]))
    b.Connect(vision.GetOutputPort("capsule_position_W"), mux.get_input_port(0))
    b.Connect(vision.GetOutputPort("valid"), mux.get_input_port(1))
    b.Connect(vision.GetOutputPort("age"), mux.get_input_port(2))
    log(mux.get_output_port(0), "logger_vision")
    if "transit_controller" in systems:
        log(out("transit_controller", "reference_state"),
            "logger_transit_reference")
    if "online_planner" in systems:
        log(out("online_planner", "reference"), "logger_planner_reference")
        log(out("online_planner", "status"), "logger_planner_status")
    if "obstacle_monitor" in systems:
        log(out("obstacle_monitor", "clearance"), "logger_clearance")


__all__ = ["AddVehicle", "LOGGERS", "MakeMissionDiagram", "PER_SAMPLE",
           "SetMissionInitialState", "as_resolved", "as_resolved_list",
           "camera_scene_spec", "check_shared", "shared_groups"]


def camera_scene_spec(mission: ResolvedMission | MissionScenario
                      ) -> CameraSceneSpec:
    """The camera scene of a mission (vision.camera_scene) as plain data:
    its field and seed, the base, the cap sites (survey points, then the
    ground capsules' initial positions), the capsules, the release height,
    the vehicle's shape, the camera and the transit section's keep-out
    cylinders."""
    r = as_resolved(mission)
    cap = r.plant.capsule
    obstacles = r.transit.obstacles
    return CameraSceneSpec(
        field=r.field, seed=r.run.seed, base=tuple(r.plan.base_xy),
        cap_sites=tuple(tuple(p) for p in (*r.plan_info.survey_points,
                                           *(r.capsules.initial_positions
                                             or ()))),
        n_capsules=r.capsules.count, release_height=r.plan.release_height,
        capsule_mass=cap.mass, gravity=r.plant.quad.gravity,
        body_radius=cap.body_radius, body_length=cap.body_length,
        vehicle_shape=r.vehicle_shape, camera=r.camera,
        static_geometry=lambda sg: AddObstacles(sg, obstacles))


def as_resolved(mission: ResolvedMission | MissionScenario | None
                ) -> ResolvedMission:
    """``mission`` itself when resolved, else ``resolve_mission(mission)``."""
    if isinstance(mission, ResolvedMission):
        return mission
    return resolve_mission(mission)


def as_resolved_list(mission) -> list:
    """The resolved missions of ``mission``: one (ResolvedMission,
    MissionScenario or None) or a non-empty list of them."""
    if not isinstance(mission, (list, tuple)):
        return [as_resolved(mission)]
    if not mission:
        raise ValueError("mission batch: missions must hold at least one "
                         "mission")
    for k, m in enumerate(mission):
        if not isinstance(m, (ResolvedMission, MissionScenario)):
            raise ValueError(f"mission batch: missions[{k}] must be a "
                             "ResolvedMission or MissionScenario, got "
                             f"{type(m).__name__}")
    return [as_resolved(m) for m in mission]


def SetMissionInitialState(diagram: Diagram, context, mission) -> None:
    """Seeds the noise (``run.seed``) and puts each vehicle at rest on
    its skids at its base, with the landing ADRC's ESO estimating that
    state and the hover disturbance f_z = -g (z'' = f + b0 U): the ESO then
    starts consistent with the plant when the supervisor first switches it
    in. ``mission``: the one mission of the diagram, or its n missions
    (width n)."""
    from pydrake.common import RandomGenerator
    missions = as_resolved_list(mission)
    n, r = len(missions), missions[0]
    diagram.SetRandomContext(context, RandomGenerator(r.run.seed))
    plant = diagram.GetSubsystemByName("plant")
    x0 = np.zeros((12, n))
    x0[6] = r.plant.quad.skid_height
    x0[8] = [m.plan.base_xy[0] for m in missions]
    x0[10] = [m.plan.base_xy[1] for m in missions]
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(x0.ravel())
    landing = diagram.GetSubsystemByName("landing_controller")
    f0 = [0.0, 0.0, 0.0, -r.plant.quad.gravity]
    if n == 1:
        landing.SetInitialEstimate(context, x0[:, 0], f0)
    else:
        landing.SetInitialEstimate(context, x0.T, np.tile(f0, (n, 1)))
    faults.SetFaultInitialState(diagram, context,
                                [m.faults for m in missions] if n > 1
                                else r.faults)
    supervisor = diagram.GetSubsystemByName("supervisor")
    sup_ctx = supervisor.GetMyMutableContextFromRoot(context)
    p0 = x0[[8, 10, 6]].T
    supervisor.set_initial_position(sup_ctx, tuple(p0[0]) if n == 1 else p0)
    # The held flare ceiling starts at the supervisor's initial one (the
    # first tick at t = 0 samples it again).
    hold = diagram.GetSubsystemByName("thrust_limit_hold")
    hold.SetVectorState(hold.GetMyMutableContextFromRoot(context),
                        supervisor.GetOutputPort("thrust_limit").Eval(sup_ctx))
