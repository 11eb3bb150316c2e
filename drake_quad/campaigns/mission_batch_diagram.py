"""The diagram of N whole missions (the batched path of mission campaigns,
drake_quad.campaigns.mission_batch flies it).

:func:`MakeMissionBatchDiagram` wires, for N resolved missions, the batched
blocks of :func:`~drake_quad.mission.diagram.MakeMissionDiagram`, box for
box and port for port (see that function's comments for why each wire is
there): the plant (the same ``quadrotor_dynamics`` on (N,) arrays, with
the capsule's mass and the soil's pull), the attitude-priority mixer with
each sample's rotor limits, each sample's sensor noise and accelerometer
(its seeded streams, its bias), the backstepping flight law and the
landing ADRC (the same laws on arrays), the controller selector, the
supervisor (each sample's plan; the pure transition function per sample),
the held flare ceiling, the navigation state (the ADRC's altitude
estimate), Eq 3.26 wind plus each sample's Dryden filters, each sample's
capsules, arm and arm PD, and each sample's own camera scene and capsule
vision (vision.camera_scene: rendering stays per sample, each camera sees
only its own field and capsule). Signals are component-major (entry i of
sample j at i N + j, drake_quad.plants.batch).

What a batch shares (everything but the sample's draws) is checked before
anything is built (:func:`check_batch`); a configuration the batch does
not fly (transit legs, gusts, camera blackouts, descent offsets, ground
capsules, Drake's RandomSource noise, Meshcat, saved frames) is refused
with the field's name: such missions fly the single path.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import scipy.sparse
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    LogVectorOutput, Multiplexer, SparseMatrixGain, ZeroOrderHold)

from drake_quad.control.batch_adrc import BatchAdrcController
from drake_quad.control.batch_arm_pd import BatchArmPdController
from drake_quad.control.batch_backstepping import BatchBacksteppingController
from drake_quad.mission import faults
from drake_quad.mission.batch_capsules import BatchSensorCapsules
from drake_quad.mission.batch_selector import BatchControllerSelector
from drake_quad.mission.batch_supervisor import BatchSupervisor
from drake_quad.mission.diagram import camera_scene_spec
from drake_quad.mission.resolve import ResolvedMission
from drake_quad.plants.batch import (
    BatchPrismaticArm, BatchQuadrotorPlant, BatchRotorMixer, BatchWind,
    MakeBatchAccelerometer, MakeBatchSensorNoise)
from drake_quad.plants.noise import STREAMS, SeededGaussianNoise
from drake_quad.plants.state import STATE_NAMES
from drake_quad.vision.batch_camera import BatchCameraVision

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
        if r.run.noise_streams != "seeded":
            raise ValueError(f"{where}.run.noise_streams = "
                             f"{r.run.noise_streams!r}; the batch draws the "
                             "seeded streams: allowed 'seeded'")
        if r.run.meshcat_period > 0 or r.run.save_frames:
            raise ValueError(f"{where}.run: meshcat_period must be 0 and "
                             "save_frames false in a batch")
        f = r.faults
        for name in ("camera_blackout", "gust"):
            if getattr(f, name) is not None:
                raise ValueError(f"{where}.faults.{name} is set; the batch "
                                 "flies no such fault (use the single path)")
        if list(f.descent_offset) != [0.0, 0.0] or f.ground_capsules:
            raise ValueError(f"{where}.faults: descent_offset and "
                             "ground_capsules must be off in a batch")
        for fld in dataclasses.fields(ResolvedMission):
            if fld.name in _PER_SAMPLE:
                continue
            if getattr(r, fld.name) != getattr(first, fld.name):
                raise ValueError(f"{where}.{fld.name} differs from "
                                 "missions[0]'s; a batch shares it")
        for name in ("duration", "log_period", "simulator"):
            if getattr(r.run, name) != getattr(first.run, name):
                raise ValueError(f"{where}.run.{name} differs from "
                                 "missions[0]'s; a batch shares it")
        if (r.imu is None) != (first.imu is None) or (
                r.imu is not None and (r.imu.sigma, r.imu.period) != (
                    first.imu.sigma, first.imu.period)):
            raise ValueError(f"{where}.imu (sigma, period) differs from "
                             "missions[0]'s; a batch shares it")
        ta, tb = f.turbulence, first.faults.turbulence
        if (ta is None) != (tb is None) or (ta is not None and (
                ta.wind_speed_20ft, ta.altitude, ta.min_advection_speed) != (
                tb.wind_speed_20ft, tb.altitude, tb.min_advection_speed)):
            raise ValueError(f"{where}.faults.turbulence (speed, altitude, "
                             "advection) differs from missions[0]'s; a batch "
                             "shares it")
        if r.capsules.n != first.capsules.n:
            raise ValueError(f"{where}.capsules.n differs from missions[0]'s"
                             "; a batch shares it")



def _kron_rows(pick: np.ndarray, n: int) -> np.ndarray:
    """A per-sample selection matrix ``pick`` (rows, cols) on component-
    major signals of n samples."""
    return np.kron(pick, np.eye(n))


def MakeMissionBatchDiagram(missions: list):
    """(diagram, handles) of the resolved ``missions`` (one batch: checked
    by :func:`check_batch`). handles: the named blocks (plant, supervisor,
    capsules, camera, landing_controller, thrust_limit_hold, wind) and
    ``loggers`` (name -> LogVectorSink of :data:`LOGS`)."""
    check_batch(missions)
    n = len(missions)
    r0 = missions[0]
    config, ctrl = r0.plant, r0.controllers
    period, lc = ctrl.period, ctrl.landing
    seeds = [r.run.seed for r in missions]
    b = DiagramBuilder()
    h = {}

    # The vehicle (AddVehicle): plant, mixer, sensor noise.
    plant = h["plant"] = b.AddNamedSystem("plant",
                                          BatchQuadrotorPlant(config, n))
    mixer = b.AddNamedSystem("mixer", BatchRotorMixer(
        params=config.quad, n=n, limits=[faults.rotor_limits(
            r.faults, config.quad) for r in missions]))
    mixer.frozen = plant.frozen
    b.Connect(mixer.GetOutputPort("U"), plant.GetInputPort("U"))
    b.Connect(mixer.GetOutputPort("Omega_r"), plant.GetInputPort("Omega_r"))
    measured = plant.GetOutputPort("state")
    if r0.noise is not None:
        sensor = b.AddNamedSystem("sensor_noise",
                                  MakeBatchSensorNoise(r0.noise, seeds))
        b.Connect(measured, sensor.GetInputPort("state"))
        measured = sensor.GetOutputPort("measured_state")

    flight = b.AddNamedSystem("flight_controller", BatchBacksteppingController(
        n=n, plant_config=config, gains=ctrl.flight, period=period,
        payload_attached=r0.deploy))
    landing = h["landing_controller"] = b.AddNamedSystem(
        "landing_controller", BatchAdrcController(
            n=n, plant_config=config, gains=lc.gains,
            landing=ctrl.landing_adrc, position_eso=lc.position_eso,
            altitude_imu=lc.altitude_imu, period=period))
    if r0.imu is not None:
        imu = b.AddNamedSystem("accelerometer", MakeBatchAccelerometer(
            r0.imu, seeds, [r.imu.bias for r in missions]))
        b.Connect(plant.GetOutputPort("state"), imu.GetInputPort("state"))
        b.Connect(imu.GetOutputPort("acceleration"),
                  landing.GetInputPort("acceleration"))
    selector = b.AddNamedSystem("controller_selector", BatchControllerSelector(
        params=config.quad, n=n))
    supervisor = h["supervisor"] = b.AddNamedSystem(
        "supervisor", BatchSupervisor(plans=[r.plan for r in missions],
                                      params=r0.supervisor))
    for c in (flight, landing):
        b.Connect(measured, c.GetInputPort("state"))
        b.Connect(supervisor.GetOutputPort("reference"),
                  c.GetInputPort("reference"))
    b.Connect(mixer.GetOutputPort("Omega_r"), flight.GetInputPort("Omega_r"))
    b.Connect(flight.GetOutputPort("U_command"),
              selector.GetInputPort("U_flight"))
    b.Connect(landing.GetOutputPort("U_command"),
              selector.GetInputPort("U_landing"))
    b.Connect(supervisor.GetOutputPort("controller_mode"),
              selector.GetInputPort("controller_mode"))
    # The flare's ceiling sampled with the controllers (MakeMissionDiagram).
    hold = h["thrust_limit_hold"] = b.AddNamedSystem(
        "thrust_limit_hold", ZeroOrderHold(period, n))
    b.Connect(supervisor.GetOutputPort("thrust_limit"), hold.get_input_port())
    b.Connect(hold.get_output_port(), selector.GetInputPort("thrust_limit"))
    b.Connect(selector.GetOutputPort("U_command"),
              mixer.GetInputPort("U_command"))
    b.Connect(mixer.GetOutputPort("U"), landing.GetInputPort("U_applied"))
    if lc.altitude_imu is not None:
        # The supervisor's z and z' from the ADRC's IMU-aided observer.
        nav = b.AddNamedSystem("navigation_state_mux",
                               Multiplexer([12 * n, 12 * n]))
        b.Connect(measured, nav.get_input_port(0))
        b.Connect(landing.GetOutputPort("estimated_state"),
                  nav.get_input_port(1))
        pick = np.zeros((12, 24))
        for i, name in enumerate(STATE_NAMES):
            pick[i, i + 12 if name in ("z", "zdot") else i] = 1.0
        # A 0/1 selection (12 N, 24 N): sparse, the same sums on finite
        # values as MatrixGain's dense product at a fraction of its cost.
        nav_state = b.AddNamedSystem("navigation_state", SparseMatrixGain(
            scipy.sparse.csc_matrix(np.hstack([
                _kron_rows(pick[:, :12], n), _kron_rows(pick[:, 12:], n)]))))
        b.Connect(nav.get_output_port(0), nav_state.get_input_port())
        b.Connect(nav_state.get_output_port(),
                  supervisor.GetInputPort("state"))
    else:
        b.Connect(measured, supervisor.GetInputPort("state"))
    b.Connect(mixer.GetOutputPort("U"), supervisor.GetInputPort("U"))

    # Wind: Eq 3.26 plus each sample's Dryden filters (faults.AddWind).
    turb = r0.faults.turbulence
    dryden = None if turb is None else faults.dryden_params(turb)
    wind = h["wind"] = None
    if r0.wind is not None or dryden is not None:
        wind = h["wind"] = b.AddNamedSystem("wind", BatchWind(
            n=n, sinusoid=r0.wind, dryden=dryden,
            headings=None if dryden is None else [
                r.faults.turbulence.heading for r in missions]))
        if dryden is not None:
            white = b.AddNamedSystem("dryden_white_noise", SeededGaussianNoise(
                size=3, interval=dryden.noise_interval, seeds=seeds,
                stream=STREAMS["dryden"]))
            b.Connect(white.get_output_port(),
                      wind.GetInputPort("white_noise"))
        b.Connect(wind.GetOutputPort("wind"), plant.GetInputPort("wind"))
        b.Connect(wind.GetOutputPort("wind"), flight.GetInputPort("wind"))

    # Capsules, arm, arm PD.
    capsules = h["capsules"] = b.AddNamedSystem(
        "capsules", BatchSensorCapsules.from_resolved(missions))
    b.Connect(plant.GetOutputPort("state"), capsules.GetInputPort("state"))
    for name in ("release", "gripper_command", "reload", "unload"):
        b.Connect(supervisor.GetOutputPort(name),
                  capsules.GetInputPort(name))
    b.Connect(capsules.GetOutputPort("payload_attached"),
              plant.GetInputPort("payload_attached"))
    b.Connect(capsules.GetOutputPort("payload_attached"),
              flight.GetInputPort("payload_attached"))
    b.Connect(capsules.GetOutputPort("external_force"),
              plant.GetInputPort("external_force"))
    b.Connect(capsules.GetOutputPort("holding"),
              supervisor.GetInputPort("holding"))
    arm = b.AddNamedSystem("arm", BatchPrismaticArm(
        [config.arm] * n, config.quad.gravity))
    arm_ctrl = b.AddNamedSystem("arm_controller", BatchArmPdController(
        arms=[config.arm] * n, gains=ctrl.arm, gravity=config.quad.gravity,
        target=0.0, period=period))
    b.Connect(supervisor.GetOutputPort("arm_command"),
              arm_ctrl.GetInputPort("arm_reference"))
    b.Connect(arm.GetOutputPort("arm_state"),
              arm_ctrl.GetInputPort("arm_state"))
    b.Connect(arm_ctrl.GetOutputPort("U_tau"), arm.GetInputPort("U_tau"))
    b.Connect(arm.GetOutputPort("arm_state"),
              supervisor.GetInputPort("arm_state"))
    b.Connect(arm.GetOutputPort("arm_state"),
              capsules.GetInputPort("arm_state"))

    # Each sample's camera scene and capsule vision.
    camera = h["camera"] = b.AddNamedSystem("capsule_vision", BatchCameraVision(
        [camera_scene_spec(r) for r in missions]))
    b.Connect(plant.GetOutputPort("state"), camera.GetInputPort("state"))
    b.Connect(landing.GetOutputPort("estimated_state"),
              camera.GetInputPort("estimated_state"))
    b.Connect(capsules.GetOutputPort("capsule_positions"),
              camera.GetInputPort("capsule_positions"))
    b.Connect(supervisor.GetOutputPort("camera_enabled"),
              camera.GetInputPort("enabled"))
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
