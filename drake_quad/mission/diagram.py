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

Every subsystem is named; :data:`LOGGERS` lists the loggers.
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
from drake_quad.plants.state import QuadrotorState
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
               noise, seed: int = 0) -> tuple:
    """The vehicle every closed loop of the mission flies: Plant B
    (``plant``), the one attitude-priority ``RotorMixer`` with the fault
    section's per-rotor limits (``mixer``), and ``sensor_noise`` when
    ``noise`` (NoiseParams) is not None (``seed``: its seeded numpy stream,
    plants.noise). Returns (plant, mixer, the
    state port the controllers read)."""
    plant = builder.AddNamedSystem("plant", QuadrotorPlant(config))
    mixer = builder.AddNamedSystem("mixer", RotorMixer(
        params=config.quad, limits=faults.rotor_limits(fault_section,
                                                       config.quad)))
    builder.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    builder.Connect(mixer.GetOutputPort("Omega_r"),
                    plant.GetInputPort("Omega_r"))
    if noise is None:
        return plant, mixer, plant.GetOutputPort("state")
    sensor = builder.AddNamedSystem("sensor_noise", SensorNoise(params=noise,
                                                            seed=seed))
    builder.Connect(plant.GetOutputPort("state"), sensor.GetInputPort("state"))
    return plant, mixer, sensor.GetOutputPort("measured_state")


def MakeMissionDiagram(mission: ResolvedMission | MissionScenario | None = None,
                       *, meshcat=None) -> Diagram:
    """The mission diagram of a resolved configuration (a
    :class:`MissionScenario` is resolved first by
    :func:`drake_quad.mission.resolve.resolve_mission`; it is never
    mutated). Every parameter comes from the resolved configuration.

    ``meshcat``: a Meshcat instance to add a MeshcatVisualizer to (its
    publish period is ``run.meshcat_period``), or None.

    ``faults`` (drake_quad.mission.faults, data of ``mission.faults``) set
    the rotor limits, add turbulence and gusts to the wind and gate the
    camera.
    """
    r = as_resolved(mission)
    config = r.plant
    ctrl = r.controllers
    period = ctrl.period
    lc = ctrl.landing

    # Every noise source draws the seeded numpy stream of run.seed.
    seed = r.run.seed
    b = DiagramBuilder()
    plant, mixer, measured = AddVehicle(b, config, fault_section=r.faults,
                                        noise=r.noise, seed=seed)

    systems = {"plant": plant, "mixer": mixer}

    def add(name, system):
        systems[name] = b.AddNamedSystem(name, system)
        return system

    add("flight_controller", BacksteppingController(
        plant_config=config, gains=ctrl.flight, period=period,
        payload_attached=r.deploy))
    landing = add("landing_controller", AdrcController(
        plant_config=config, gains=lc.gains, landing=ctrl.landing_adrc,
        position_eso=lc.position_eso, altitude_imu=lc.altitude_imu,
        period=period))
    if r.imu is not None:
        add("accelerometer", Accelerometer(params=r.imu, seed=seed))
    add("controller_selector", ControllerSelector(params=config.quad))
    plan = r.plan
    if r.transit.enabled:
        # Section 7.3: the legs planned before the flight; the supervisor
        # times each transfer that flies one by its planned duration.
        legs = plan_transit_legs(r.transit)
        plan = dataclasses.replace(
            plan, transit_match_radius=r.transit.match_radius,
            transit_legs=tuple((pl.leg.start, pl.leg.goal,
                                pl.result.final_time, pl.leg.phase)
                               for pl in legs))
        add("transit_controller", TransitController(
            transit=r.transit, legs=legs, period=period))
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
    supervisor = add("supervisor", Supervisor(plan=plan,
                                              params=r.supervisor))
    add("thrust_limit_hold", ZeroOrderHold(period, 1))
    if lc.altitude_imu is not None:
        add("navigation_state_mux", Multiplexer([12, 12]))
        add("navigation_state", SparseMatrixGain(
            scipy.sparse.csc_matrix(navigation_pick())))
    wind = faults.AddWind(b, r.wind, r.faults,
                          mode_port=supervisor.GetOutputPort("mode"),
                          period=period, drag=config.quad.drag_translation,
                          seed=seed)
    # Capsules: one per sortie (capsule_physics.CapsuleLayout).
    lay = r.capsules
    capsules = add("capsules", SensorCapsules(
        layout=lay, params=config.capsule, world=r.capsule_world))
    arm = add("arm", PrismaticArm(config.arm, config.quad.gravity))
    add("arm_controller", ArmPdController(
        arm=config.arm, gains=ctrl.arm, gravity=config.quad.gravity,
        target=0.0, period=period))
    # Fig 5.1's wires, declared once (mission.wiring).
    ConnectMission(b, systems, measured=measured, wind=wind)

    # Vision (vision.camera_scene): scene, survey field (ground, clutter, sun,
    # burial, optics), the transit section's keep-out cylinders, the capsules,
    # eye-in-hand camera, CapsuleVision. The camera pose comes from the landing
    # ADRC's ESO estimate (the noise-modified altitude ESO of Eq 4.76 filters
    # sigma_z = 0.14 m, which would otherwise scale the projected position near
    # the ground).
    scene = AddCameraScene(
        b, camera_scene_spec(r), state_port=plant.GetOutputPort("state"),
        estimated_state_port=landing.GetOutputPort("estimated_state"),
        capsule_pose_ports=[capsules.position_port(i)
                            for i in range(lay.count)],
        enabled_port=faults.GateCamera(
            b, r.faults, period=period,
            enabled_port=supervisor.GetOutputPort("camera_enabled"),
            mode_port=supervisor.GetOutputPort("mode")))
    scene_graph, camera, vision = scene.scene_graph, scene.sensor, scene.vision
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
            b, scene_graph, meshcat,
            MeshcatVisualizerParams(publish_period=r.run.meshcat_period))

    # Loggers.
    lp = r.run.log_period

    def log(port, name):
        sink = LogVectorOutput(port, b, lp)
        sink.set_name(name)

    log(plant.GetOutputPort("state"), "logger_state")
    log(measured, "logger_measured_state")
    log(supervisor.GetOutputPort("reference"), "logger_reference")
    log(mixer.GetOutputPort("U"), "logger_U")
    log(supervisor.GetOutputPort("mode"), "logger_mode")
    log(supervisor.GetOutputPort("controller_mode"), "logger_controller_mode")
    log(supervisor.GetOutputPort("camera_enabled"), "logger_camera_enabled")
    log(capsules.GetOutputPort("status"), "logger_capsule_status")
    log(capsules.GetOutputPort("payload_attached"), "logger_payload")
    log(arm.GetOutputPort("arm_state"), "logger_arm_state")
    mux = b.AddNamedSystem("vision_mux", Multiplexer([3, 1, 1]))
    b.Connect(vision.GetOutputPort("capsule_position_W"), mux.get_input_port(0))
    b.Connect(vision.GetOutputPort("valid"), mux.get_input_port(1))
    b.Connect(vision.GetOutputPort("age"), mux.get_input_port(2))
    log(mux.get_output_port(0), "logger_vision")
    if "transit_controller" in systems:
        log(systems["transit_controller"].GetOutputPort("reference_state"),
            "logger_transit_reference")
    if "online_planner" in systems:
        log(systems["online_planner"].GetOutputPort("reference"),
            "logger_planner_reference")
        log(systems["online_planner"].GetOutputPort("status"),
            "logger_planner_status")
    if "obstacle_monitor" in systems:
        log(systems["obstacle_monitor"].GetOutputPort("clearance"),
            "logger_clearance")

    b.ExportOutput(camera.color_image_output_port(), "camera.color_image")
    b.ExportOutput(plant.GetOutputPort("state"), "plant.state")
    diagram = b.Build()
    diagram.set_name("mission")
    return diagram


__all__ = ["AddVehicle", "LOGGERS", "MakeMissionDiagram",
           "camera_scene_spec",
           "SetMissionInitialState", "as_resolved"]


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


def SetMissionInitialState(diagram: Diagram, context,
                           mission: ResolvedMission | MissionScenario
                           ) -> None:
    """Seeds the noise (``run.seed``) and puts the vehicle at rest on
    its skids at the base, with the landing ADRC's ESO estimating that state
    and the hover disturbance f_z = -g (z'' = f + b0 U): the ESO then starts
    consistent with the plant when the supervisor first switches it in."""
    from pydrake.common import RandomGenerator
    r = as_resolved(mission)
    diagram.SetRandomContext(context, RandomGenerator(r.run.seed))
    plant = diagram.GetSubsystemByName("plant")
    x0 = QuadrotorState(np.zeros(12))
    x0.z = r.plant.quad.skid_height
    x0.x, x0.y = r.plan.base_xy
    plant.GetMyMutableContextFromRoot(context).SetContinuousState(x0[:])
    landing = diagram.GetSubsystemByName("landing_controller")
    g = r.plant.quad.gravity
    landing.SetInitialEstimate(context, x0[:], [0.0, 0.0, 0.0, -g])
    faults.SetFaultInitialState(diagram, context, r.faults)
    supervisor = diagram.GetSubsystemByName("supervisor")
    sup_ctx = supervisor.GetMyMutableContextFromRoot(context)
    supervisor.set_initial_position(sup_ctx, (x0.x, x0.y, x0.z))
    # The held flare ceiling starts at the supervisor's initial one (the
    # first tick at t = 0 samples it again).
    hold = diagram.GetSubsystemByName("thrust_limit_hold")
    hold.SetVectorState(hold.GetMyMutableContextFromRoot(context),
                        supervisor.GetOutputPort("thrust_limit").Eval(sup_ctx))
