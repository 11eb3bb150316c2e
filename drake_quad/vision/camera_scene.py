"""The camera scene of a mission: what its eye-in-hand camera renders and what reads it.

:func:`AddCameraScene` adds, in this order, a ``SceneGraph``, the vehicle's geometry
(posed by the TRUE state), the survey field (vision.mission_field: ground, clutter, sun,
burial draws, image effects), the caller's static geometry (the mission's keep-out
cylinders), one ``CapsuleGeometry`` per capsule (with its burial), the eye-in-hand
``RgbdSensor`` and :class:`~drake_quad.vision.capsule_vision.CapsuleVision` (posed by the
state estimate).

A batch of ``n`` missions (drake_quad.plants.width) gets ``n`` such scenes, one per
sample, each a sub-diagram ``camera_scene_j`` with its own SceneGraph, field, vehicle,
capsules and camera, so each camera sees only its own sample's world; they feed ONE
CapsuleVision of width n. A sample renders only when CapsuleVision evaluates its image
(its camera enabled, the sample not frozen). At n = 1 the scene is the single mission's,
system for system.

Every parameter is plain data (:class:`CameraSceneSpec`): vision sits below mission
(tests/test_layering.py), so the caller resolves its configuration first.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

import numpy as np
import scipy.sparse
from pydrake.geometry import SceneGraph
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import SparseMatrixGain

from drake_quad.plants.width import FROZEN_PORT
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
class SampleScene:
    """One sample's render scene (``capsules[i]``: capsule i's geometry); ``diagram``: the
    sub-diagram ``camera_scene_j`` holding it (None at width 1: the systems are the
    caller's builder's own)."""

    scene_graph: SceneGraph
    vehicle: VehicleGeometry
    field: MissionField
    capsules: list
    sensor: object  # RgbdSensor
    diagram: object = None


@dataclasses.dataclass
class CameraScene:
    """The systems :func:`AddCameraScene` added: ``samples[j]``, sample j's render scene,
    and the one ``vision`` of width n. At width 1 ``scene_graph``, ``vehicle``, ``field``,
    ``capsules`` and ``sensor`` name the one sample's."""

    samples: list
    vision: CapsuleVision

    def _single(self) -> SampleScene:
        if len(self.samples) != 1:
            raise ValueError(f"CameraScene of width {len(self.samples)}: use samples[j]")
        return self.samples[0]

    scene_graph = property(lambda self: self._single().scene_graph)
    vehicle = property(lambda self: self._single().vehicle)
    field = property(lambda self: self._single().field)
    capsules = property(lambda self: self._single().capsules)
    sensor = property(lambda self: self._single().sensor)


def _add_render_scene(builder, spec: CameraSceneSpec, state_port, capsule_pose_ports
                      ) -> SampleScene:
    """SceneGraph, vehicle, field, static geometry, capsules and camera of ``spec``."""
    scene_graph = builder.AddNamedSystem("scene_graph", SceneGraph())
    vehicle = VehicleGeometry.AddToBuilder(builder, scene_graph, state_port,
                                           shape=spec.vehicle_shape)
    n_caps = spec.n_capsules
    fld = AddMissionField(
        scene_graph, spec.field, seed=spec.seed, base=spec.base,
        cap_sites=list(spec.cap_sites), n_capsules=n_caps,
        release_height=spec.release_height, capsule_mass=spec.capsule_mass,
        gravity=spec.gravity, body_radius=spec.body_radius, body_length=spec.body_length)
    if spec.static_geometry is not None:
        spec.static_geometry(scene_graph)
    capsules = [CapsuleGeometry.AddToBuilder(
        builder, scene_graph,
        pose_port=None if capsule_pose_ports is None else capsule_pose_ports[i],
        name=f"capsule_{i}", burial=fld.burial(i)) for i in range(n_caps)]
    sensor = AddEyeInHandCamera(builder, scene_graph, vehicle.body_frame_id, spec.camera)
    # The first context made of a SceneGraph renders a few edge pixels of some frames
    # differently from every later one (drake 1.51.1, RenderEngineVtk); one made and
    # dropped here makes every context of the caller's diagram render alike.
    scene_graph.CreateDefaultContext()
    return SampleScene(scene_graph=scene_graph, vehicle=vehicle, field=fld,
                       capsules=capsules, sensor=sensor)


def _sample_pick(size: int, j: int, n: int) -> SparseMatrixGain:
    """The (size, size n) 0/1 selection of sample ``j``'s entries of a component-major
    vector of width ``n`` (entry i of sample j at i n + j)."""
    rows = np.arange(size)
    return SparseMatrixGain(scipy.sparse.csc_matrix(
        (np.ones(size), (rows, rows * n + j)), shape=(size, size * n)))


def _add_sample_scene(builder, spec: CameraSceneSpec, j: int, n: int, *,
                      posed_capsules: bool) -> SampleScene:
    """Sample ``j``'s render scene as the sub-diagram ``camera_scene_j``: inputs ``state``
    (12 n) and, if ``posed_capsules``, ``capsule_i_position`` (3 n each; sample j's
    entries pose its vehicle and capsules; else the capsules stand at the origin, as a
    disconnected CapsuleGeometry does), output ``color_image`` (its camera's)."""
    b = DiagramBuilder()
    pick = b.AddNamedSystem("state_pick", _sample_pick(12, j, n))
    b.ExportInput(pick.get_input_port(), "state")
    caps = None
    if posed_capsules:
        caps = []
        for i in range(spec.n_capsules):
            c = b.AddNamedSystem(f"capsule_{i}_pick", _sample_pick(3, j, n))
            b.ExportInput(c.get_input_port(), f"capsule_{i}_position")
            caps.append(c.get_output_port())
    scene = _add_render_scene(b, spec, pick.get_output_port(), caps)
    b.ExportOutput(scene.sensor.color_image_output_port(), "color_image")
    diagram = b.Build()
    diagram.set_name(f"camera_scene_{j}")
    scene.diagram = builder.AddSystem(diagram)
    return scene


def _specs(spec) -> list:
    specs = [spec] if isinstance(spec, CameraSceneSpec) else list(spec)
    if not specs or not all(isinstance(s, CameraSceneSpec) for s in specs):
        raise ValueError("AddCameraScene: spec must be a CameraSceneSpec or a non-empty "
                         "sequence of them (one per sample)")
    for name in ("camera", "n_capsules"):
        values = [getattr(s, name) for s in specs]
        if any(v != values[0] for v in values):
            raise ValueError(f"AddCameraScene: every sample needs the same {name}, got "
                             f"{values!r}")
    return specs


def AddCameraScene(builder, spec, *, state_port=None, estimated_state_port=None,
                   capsule_pose_ports: Sequence | None = None, enabled_port=None,
                   frozen_port=None) -> CameraScene:
    """Adds the camera scene of ``spec`` to ``builder``: one CameraSceneSpec (width 1), or
    a sequence of one per sample (width n = its length; every sample the same ``camera``
    and ``n_capsules``).

    Width 1: systems named ``scene_graph``, ``quadrotor_geometry``,
    ``capsule_i_geometry``, ``eye_in_hand_camera``, ``capsule_vision``. Width n > 1: the
    sub-diagrams ``camera_scene_0`` ... ``camera_scene_{n-1}`` (each holding those systems
    but ``capsule_vision``, module doc) and one ``capsule_vision`` of width n.

    ``state_port`` (12 n, the true states, component-major) poses the vehicles;
    ``estimated_state_port`` (12 n) is CapsuleVision's ``state`` (the camera poses it
    projects with); ``capsule_pose_ports[i]`` (3 n, p_WS) poses capsule i;
    ``enabled_port`` (n) and ``frozen_port`` (n) are CapsuleVision's ``enabled`` and
    ``frozen``. A port left None leaves that input unconnected: to be fixed in the
    context (``state``: the vehicle geometry's at width 1, ``camera_scene_j``'s at
    width n), or the capsules at the origin, the camera always enabled, never frozen.
    """
    specs = _specs(spec)
    n, n_caps = len(specs), specs[0].n_capsules
    if capsule_pose_ports is not None and len(capsule_pose_ports) != n_caps:
        raise ValueError(f"capsule_pose_ports: need {n_caps} ports (n_capsules), got "
                         f"{len(capsule_pose_ports)}")
    if n == 1:
        samples = [_add_render_scene(builder, specs[0], state_port, capsule_pose_ports)]
        kwargs = dict(samples[0].field.vision_kwargs)
    else:
        posed = capsule_pose_ports is not None
        samples = [_add_sample_scene(builder, s, j, n, posed_capsules=posed)
                   for j, s in enumerate(specs)]
        for scene in samples:
            d = scene.diagram
            if state_port is not None:
                builder.Connect(state_port, d.GetInputPort("state"))
            for i in range(n_caps if posed else 0):
                builder.Connect(capsule_pose_ports[i],
                                d.GetInputPort(f"capsule_{i}_position"))
        kws = [s.field.vision_kwargs for s in samples]
        kwargs = dict(effects=[k.get("effects") for k in kws],
                      seed=[k.get("seed", 0) for k in kws],
                      burial_depth=[k.get("burial_depth", 0.0) for k in kws])
    vision = builder.AddNamedSystem("capsule_vision", CapsuleVision(
        n=n, camera=specs[0].camera, **kwargs))
    for j, scene in enumerate(samples):
        image = (scene.sensor.color_image_output_port() if scene.diagram is None
                 else scene.diagram.GetOutputPort("color_image"))
        builder.Connect(image, vision.color_image_input_port(j))
    for port, name in ((estimated_state_port, "state"), (enabled_port, "enabled"),
                       (frozen_port, FROZEN_PORT)):
        if port is not None:
            builder.Connect(port, vision.GetInputPort(name))
    return CameraScene(samples=samples, vision=vision)


__all__ = ["AddCameraScene", "CameraScene", "CameraSceneSpec", "SampleScene"]
