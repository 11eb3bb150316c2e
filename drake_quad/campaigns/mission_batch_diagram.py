"""The diagram of N whole missions (the batched path of mission campaigns,
drake_quad.campaigns.mission_batch flies it).

:func:`MakeMissionBatchDiagram` wires, for N resolved missions, the batched
blocks of :func:`~drake_quad.mission.diagram.MakeMissionDiagram`, box for
box, and connects them with the mission's own wires
(:func:`~drake_quad.mission.wiring.ConnectMission`, which says why each wire
is there): the plant (the same ``quadrotor_dynamics`` on (N,) arrays, with
the capsule's mass and the soil's pull), the attitude-priority mixer with
each sample's rotor limits, each sample's sensor noise and accelerometer
(its seeded streams, its bias), the backstepping flight law and the
landing ADRC (the same laws on arrays), the controller selector, the
supervisor (each sample's plan; the pure transition function per sample),
the held flare ceiling, the navigation state (the ADRC's altitude
estimate), Eq 3.26 wind plus each sample's Dryden filters, each sample's
capsules, arm and arm PD, each sample's gust and camera blackout keyed to
its own supervisor mode (mission.faults), each sample's own camera scene
and the one capsule vision of width N (vision.camera_scene: rendering
stays per sample, each camera sees only its own field and capsule).
Signals are component-major (entry i of sample j at i N + j,
drake_quad.plants.width).

What a batch shares (everything but the sample's draws) is checked before
anything is built (:func:`check_batch`); a configuration the batch does
not fly (transit legs, descent offsets, ground capsules, Meshcat, saved
frames) is refused with the field's name: such missions fly the single
path.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    LogVectorOutput, Multiplexer, SparseMatrixGain,
    ZeroOrderHold)

from drake_quad.control.adrc import AdrcController
from drake_quad.control.arm_pd import ArmPdController
from drake_quad.control.backstepping import BacksteppingController
from drake_quad.mission import faults
from drake_quad.mission.capsules.sensor_capsules import SensorCapsules
from drake_quad.mission.supervisor.controller_selector import ControllerSelector
from drake_quad.mission.diagram import camera_scene_spec
from drake_quad.mission.resolve import ResolvedMission
from drake_quad.mission.supervisor.system import Supervisor
from drake_quad.mission.wiring import ConnectMission, navigation_pick
from drake_quad.plants.arm import PrismaticArm
from drake_quad.plants.disturbances import SensorNoise
from drake_quad.plants.imu import Accelerometer
from drake_quad.plants.mixer import RotorMixer
from drake_quad.plants.quadrotor import QuadrotorPlant
from drake_quad.plants.width import SAMPLE_MASK, AddSampleMask
from drake_quad.vision.camera_scene import AddCameraScene

# The per-sample logs a mission row and its report read (name -> port).
LOGS = ("logger_state", "logger_U", "logger_mode", "logger_camera_enabled")

# ResolvedMission fields a sample may have of its own (its draws); every
# other field is shared by the batch.
_PER_SAMPLE = ("description", "plan", "plan_info", "imu", "faults", "run",
               "capsules")


def check_batch(missions) -> None:
    """Raises ValueError naming the first field the batch cannot fly or
    that differs from sample 0's where a batch shares it."""
    if not missions:
        raise ValueError("mission batch: missions must hold at least one "
                         "ResolvedMission")
    first = missions[0]
    for k, r in enumerate(missions):
        if not isinstance(r, ResolvedMission):
            raise ValueError(f"mission batch: missions[{k}] must be a "
                             f"ResolvedMission, got {type(r).__name__}")
        where = f"mission batch: missions[{k}]"
        if r.transit.enabled:
            raise ValueError(f"{where}.transit.enabled is true; the batch "
                             "flies no transit legs (use the single path)")
        if r.transit.online is not None or r.transit.obstacles:
            raise ValueError(f"{where}.transit has obstacles or the online "
                             "planner; the batch flies neither (use the "
                             "single path)")
        if r.run.meshcat_period > 0 or r.run.save_frames:
            raise ValueError(f"{where}.run: meshcat_period must be 0 and "
                             "save_frames false in a batch")
        f = r.faults
        if list(f.descent_offset) != [0.0, 0.0] or f.ground_capsules:
            raise ValueError(f"{where}.faults: descent_offset and "
                             "ground_capsules must be off in a batch")
        for fld in dataclasses.fields(ResolvedMission):
            if fld.name in _PER_SAMPLE:
                continue
            if getattr(r, fld.name) != getattr(first, fld.name):
                raise ValueError(f"{where}.{fld.name} differs from "
                                 "missions[0]'s; a batch shares it")
        for name in ("duration", "log_period", "simulator_values"):
            if getattr(r.run, name) != getattr(first.run, name):
                raise ValueError(f"{where}.run.{name} differs from "
                                 "missions[0]'s; a batch shares it")
        if (r.imu is None) != (first.imu is None) or (
                r.imu is not None and (r.imu.sigma, r.imu.period) != (
                    first.imu.sigma, first.imu.period)):
            raise ValueError(f"{where}.imu (sigma, period) differs from "
                             "missions[0]'s; a batch shares it")
        if not faults.turbulence_shared(f.turbulence,
                                        first.faults.turbulence):
            raise ValueError(f"{where}.faults.turbulence (speed, altitude, "
                             "advection) differs from missions[0]'s; a batch "
                             "shares it")
        if r.capsules.count != first.capsules.count:
            raise ValueError(f"{where}.capsules.count differs from "
                             "missions[0]'s; a batch shares it")



def _kron_rows(pick: np.ndarray, n: int) -> np.ndarray:
    """A per-sample selection matrix ``pick`` (rows, cols) on component-
    major signals of n samples."""
    return np.kron(pick, np.eye(n))


def MakeMissionBatchDiagram(missions: list):
    """(diagram, handles) of the resolved ``missions`` (one batch: checked
    by :func:`check_batch`). handles: the named blocks (plant, supervisor,
    capsules, camera, landing_controller, thrust_limit_hold) and
    ``loggers`` (name -> LogVectorSink of :data:`LOGS`)."""
    check_batch(missions)
    n = len(missions)
    r0 = missions[0]
    config, ctrl = r0.plant, r0.controllers
    period, lc = ctrl.period, ctrl.landing
    seeds = [r.run.seed for r in missions]
    b = DiagramBuilder()
    h = {}

    systems = {}

    def add(name, system):
        systems[name] = b.AddNamedSystem(name, system)
        return system

    # The per-sample frozen flags (plants.width), set by the run loop.
    systems[SAMPLE_MASK] = AddSampleMask(b, n)
    # The vehicle (AddVehicle): plant, mixer, sensor noise.
    fault_sections = [r.faults for r in missions]
    plant = h["plant"] = add("plant", QuadrotorPlant(config, n=n))
    mixer = add("mixer", RotorMixer(
        params=config.quad, n=n,
        limits=faults.rotor_limits(fault_sections, config.quad)))
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    measured = plant.GetOutputPort("state")
    if r0.noise is not None:
        sensor = b.AddNamedSystem("sensor_noise", SensorNoise(
            params=r0.noise, seed=seeds, n=n))
        b.Connect(measured, sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("measured_state")
    add("flight_controller", BacksteppingController(
        n=n, plant_config=config, gains=ctrl.flight, period=period,
        payload_attached=r0.deploy))
    landing = h["landing_controller"] = add(
        "landing_controller", AdrcController(
            n=n, plant_config=config, gains=lc.gains,
            landing=ctrl.landing_adrc, position_eso=lc.position_eso,
            altitude_imu=lc.altitude_imu, period=period))
    if r0.imu is not None:
        add("accelerometer", Accelerometer(
            params=r0.imu, seed=seeds, n=n,
            biases=[r.imu.bias for r in missions]))
    add("controller_selector", ControllerSelector(params=config.quad, n=n))
    supervisor = h["supervisor"] = add("supervisor", Supervisor(
        plan=[r.plan for r in missions], params=r0.supervisor, n=n))
    h["thrust_limit_hold"] = add("thrust_limit_hold",
                                 ZeroOrderHold(period, n))
    if lc.altitude_imu is not None:
        add("navigation_state_mux", Multiplexer([12 * n, 12 * n]))
        # A 0/1 selection (12 N, 24 N): sparse, the same sums on finite
        # values as a dense product at a fraction of its cost, and a
        # non-finite entry stays in its own sample's row.
        pick = navigation_pick()
        add("navigation_state", SparseMatrixGain(scipy.sparse.csc_matrix(
            np.hstack([_kron_rows(pick[:, :12], n),
                       _kron_rows(pick[:, 12:], n)]))))
    # Wind: Eq 3.26 plus each sample's Dryden filters and gust.
    wind = faults.AddWind(b, r0.wind, fault_sections,
                          mode_port=supervisor.GetOutputPort("mode"),
                          period=period, drag=config.quad.drag_translation,
                          seed=seeds, n=n)
    capsules = h["capsules"] = add("capsules", SensorCapsules(
        layout=[r.capsules for r in missions],
        params=[r.plant.capsule for r in missions],
        world=[r.capsule_world for r in missions], n=n))
    add("arm", PrismaticArm(config.arm, config.quad.gravity, n=n))
    add("arm_controller", ArmPdController(
        arm=config.arm, gains=ctrl.arm, gravity=config.quad.gravity,
        target=0.0, period=period, n=n))
    # Fig 5.1's wires, as MakeMissionDiagram makes them (mission.wiring).
    ConnectMission(b, systems, measured=measured, wind=wind)

    # Each sample's camera scene (its own SceneGraph, field, vehicle,
    # capsules and camera) and the one capsule vision of width n, gated by
    # each sample's camera blackouts.
    count = r0.capsules.count
    scene = AddCameraScene(
        b, [camera_scene_spec(r) for r in missions],
        state_port=plant.GetOutputPort("state"),
        estimated_state_port=landing.GetOutputPort("estimated_state"),
        capsule_pose_ports=[capsules.position_port(i) for i in range(count)],
        enabled_port=faults.GateCamera(
            b, fault_sections, period=period, n=n,
            enabled_port=supervisor.GetOutputPort("camera_enabled"),
            mode_port=supervisor.GetOutputPort("mode")),
        frozen_port=systems[SAMPLE_MASK].get_output_port())
    camera = h["camera"] = scene.vision
    for name, port in (("capsule_position_W", "capsule_position_W"),
                       ("valid", "capsule_valid"), ("age", "capsule_age")):
        b.Connect(camera.GetOutputPort(name), supervisor.GetInputPort(port))

    lp = r0.run.log_period
    sources = {"logger_state": plant.GetOutputPort("state"),
               "logger_U": mixer.GetOutputPort("U"),
               "logger_mode": supervisor.GetOutputPort("mode"),
               "logger_camera_enabled":
                   supervisor.GetOutputPort("camera_enabled")}
    h["loggers"] = {}
    for name in LOGS:
        sink = LogVectorOutput(sources[name], b, lp)
        sink.set_name(name)
        h["loggers"][name] = sink
    diagram = b.Build()
    diagram.set_name("mission_batch")
    return diagram, h


__all__ = ["LOGS", "MakeMissionBatchDiagram", "check_batch"]
