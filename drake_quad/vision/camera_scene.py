"""The camera scene of one mission: what its eye-in-hand camera renders and what reads it.

:func:`AddCameraScene` adds, in this order, a ``SceneGraph``, the vehicle's geometry
(posed by the TRUE state), the survey field (vision.mission_field: ground, clutter, sun,
burial draws, image effects), the caller's static geometry (the mission's keep-out
cylinders), one ``CapsuleGeometry`` per capsule (with its burial), the eye-in-hand
``RgbdSensor`` and :class:`~drake_quad.vision.capsule_vision.CapsuleVision` (posed by the
state estimate). The single mission diagram (drake_quad.mission.diagram) and the batch's
per-sample scenes (drake_quad.vision.batch_camera) both call it, so a batch sample renders
exactly the scene its single mission renders.

Every parameter is plain data (:class:`CameraSceneSpec`): vision sits below mission
(tests/test_layering.py), so the caller resolves its configuration first.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

from pydrake.geometry import SceneGraph

from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig
from drake_quad.vision.capsule_vision import CapsuleVision
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.mission_field import AddMissionField, MissionField
from drake_quad.vision.scene import CapsuleGeometry, VehicleGeometry, VehicleShape


@dataclasses.dataclass(frozen=True)
class CameraSceneSpec:
    """One mission's camera scene (the arguments of vision.mission_field.AddMissionField,
    the vehicle's shape, the camera and the extra static geometry).

    ``cap_sites``: the survey points and the ground capsules' initial positions (x, y) [m];
    ``seed``: the mission's seed (field layout, burial draws, image noise);
    ``static_geometry``: called with the SceneGraph after the field (e.g. the transit
    section's keep-out cylinders), or None.
    """

    field: FieldConfig  # the mission's survey field (vision.field)
    seed: int  # [-] the mission's seed (run.seed)
    base: tuple  # [m] (x, y) of the base
    cap_sites: tuple  # [m] (x, y) of every cap site
    n_capsules: int  # [-] capsules in the scene (one CapsuleGeometry each)
    release_height: float  # [m] drop height (burial draws: impact energy m g h)
    capsule_mass: float  # [kg] (Table 6.1: 0.2 kg)
    body_radius: float  # [m] capsule body radius (plants CapsuleParams)
    body_length: float  # [m] capsule body length (plants CapsuleParams)
    gravity: float = 9.81  # [m/s^2]
    vehicle_shape: VehicleShape = VehicleShape()  # rendered quadrotor (vision.scene)
    camera: HandCameraConfig = HandCameraConfig()  # intrinsics, rate, mounting (thesis 5.4.2)
    static_geometry: Callable | None = None  # f(scene_graph), after the field

    def __post_init__(self):
        if not (isinstance(self.n_capsules, int) and self.n_capsules >= 1):
            raise ValueError(f"CameraSceneSpec.n_capsules must be an int >= 1, got "
                             f"{self.n_capsules!r}")
        if len(self.base) != 2:
            raise ValueError(f"CameraSceneSpec.base must be (x, y), got {self.base!r}")
        if any(len(p) != 2 for p in self.cap_sites):
            raise ValueError(f"CameraSceneSpec.cap_sites must be (x, y) pairs, got "
                             f"{self.cap_sites!r}")


@dataclasses.dataclass
class CameraScene:
    """The systems :func:`AddCameraScene` added (``capsules[i]``: capsule i's geometry)."""

    scene_graph: SceneGraph
    vehicle: VehicleGeometry
    field: MissionField
    capsules: list
    sensor: object  # RgbdSensor
    vision: CapsuleVision


def AddCameraScene(builder, spec: CameraSceneSpec, *, state_port=None,
                   estimated_state_port=None, capsule_pose_ports: Sequence | None = None,
                   enabled_port=None) -> CameraScene:
    """Adds the camera scene of ``spec`` to ``builder`` (systems named ``scene_graph``,
    ``quadrotor_geometry``, ``capsule_i_geometry``, ``eye_in_hand_camera``,
    ``capsule_vision``).

    ``state_port`` (12, the true state) poses the vehicle geometry;
    ``estimated_state_port`` (12) is CapsuleVision's ``state`` (the camera pose it
    projects with); ``capsule_pose_ports[i]`` (3, p_WS) poses capsule i; ``enabled_port``
    (1) is CapsuleVision's ``enabled``. A port left None leaves that input unconnected
    (to be fixed in the context: the batch's per-sample scenes).
    """
    n = spec.n_capsules
    if capsule_pose_ports is not None and len(capsule_pose_ports) != n:
        raise ValueError(f"capsule_pose_ports: need {n} ports (n_capsules), got "
                         f"{len(capsule_pose_ports)}")
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    vehicle = VehicleGeometry.AddToBuilder(builder, scene_graph, state_port,
                                           shape=spec.vehicle_shape)
    fld = AddMissionField(
        scene_graph, spec.field, seed=spec.seed, base=spec.base,
        cap_sites=list(spec.cap_sites), n_capsules=n, release_height=spec.release_height,
        capsule_mass=spec.capsule_mass, gravity=spec.gravity,
        body_radius=spec.body_radius, body_length=spec.body_length)
    if spec.static_geometry is not None:
        spec.static_geometry(scene_graph)
    capsules = [CapsuleGeometry.AddToBuilder(
        builder, scene_graph,
        pose_port=None if capsule_pose_ports is None else capsule_pose_ports[i],
        name=f"capsule_{i}", burial=fld.burial(i)) for i in range(n)]
    sensor = AddEyeInHandCamera(builder, scene_graph, vehicle.body_frame_id, spec.camera)
    vision = builder.AddNamedSystem("capsule_vision", CapsuleVision(
        camera=spec.camera, **fld.vision_kwargs))
    builder.Connect(sensor.color_image_output_port(), vision.GetInputPort("color_image"))
    if estimated_state_port is not None:
        builder.Connect(estimated_state_port, vision.GetInputPort("state"))
    if enabled_port is not None:
        builder.Connect(enabled_port, vision.GetInputPort("enabled"))
    return CameraScene(scene_graph=scene_graph, vehicle=vehicle, field=fld,
                       capsules=capsules, sensor=sensor, vision=vision)


__all__ = ["AddCameraScene", "CameraScene", "CameraSceneSpec"]
