"""The camera scene of a mission: what its eye-in-hand camera renders and what reads it.

:func:`AddCameraScene` adds, in this order, a ``SceneGraph``, the vehicle's geometry
(posed by the TRUE state), the survey field (vision.mission_field: ground, clutter, sun,
burial draws, image effects), the caller's static geometry (the mission's keep-out
cylinders), one ``CapsuleGeometry`` per capsule (with its burial), the eye-in-hand
``RgbdSensor`` and :class:`~drake_quad.vision.capsule_vision.CapsuleVision` (posed by the
state estimate).

A batch of ``n`` missions (drake_quad.plants.width) gets one SceneGraph, field and camera
per sample, so each camera sees only its own sample's field, vehicle and capsules, while
the vehicle's and each capsule's geometry system and CapsuleVision are one system of
width n (each registers and poses sample j's geometry in sample j's SceneGraph). A
sample renders only when CapsuleVision evaluates its image (its camera enabled, the
sample not frozen). At n = 1 the scene is the single mission's, system for system.

Every parameter is plain data (:class:`CameraSceneSpec`): vision sits below mission
(tests/test_layering.py), so the caller resolves its configuration first.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence

from pydrake.geometry import SceneGraph

from drake_quad.plants.width import FROZEN_PORT
from drake_quad.vision.camera import AddEyeInHandCamera, HandCameraConfig
from drake_quad.vision.capsule_vision import CapsuleVision
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.mission_field import AddMissionField
from drake_quad.vision.capsule_geometry import CapsuleGeometry, RegisterCapsule
from drake_quad.vision.scene import RegisterVehicle, VehicleGeometry, VehicleShape
from drake_quad.vision.vehicle_shadow import VehicleShadow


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
    """The systems :func:`AddCameraScene` added: per sample j ``scene_graphs[j]``,
    ``fields[j]`` (vision.mission_field.MissionField) and ``sensors[j]`` (RgbdSensor); the
    width-n ``vehicle``, ``capsules[i]`` (capsule i's geometry) and ``vision``. At width 1
    ``scene_graph``, ``field`` and ``sensor`` name the one sample's."""

    scene_graphs: list
    vehicle: VehicleGeometry
    fields: list
    capsules: list
    sensors: list
    vision: CapsuleVision

    def _single(self, items):
        if len(items) != 1:
            raise ValueError(f"CameraScene of width {len(items)}: use the per-sample lists "
                             "(scene_graphs[j], fields[j], sensors[j])")
        return items[0]

    scene_graph = property(lambda self: self._single(self.scene_graphs))
    field = property(lambda self: self._single(self.fields))
    sensor = property(lambda self: self._single(self.sensors))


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


def _vision_kwargs(field, spec: CameraSceneSpec, vehicle_perception: bool) -> dict:
    """CapsuleVision's keywords of one sample: its field's, the image effects with the
    vehicle's shadow when the renderer leaves the vehicle out."""
    kwargs = dict(field.vision_kwargs)
    effects = kwargs.get("effects")
    if effects is not None and not vehicle_perception:
        shadow = VehicleShadow.from_field(spec.field, field.layout.sun,
                                          shape=spec.vehicle_shape)
        kwargs["effects"] = dataclasses.replace(effects, vehicle_shadow=shadow)
    return kwargs


def AnchorRestingCapsules(diagram, root_context) -> int:
    """Calls :meth:`CapsuleGeometry.AnchorAtRest` of every capsule geometry of
    :func:`AddCameraScene` in ``diagram`` (systems ``capsule_<i>_geometry``): each capsule
    resting at the same pose as at the previous call is anchored in its sample's
    SceneGraph context, each one that moved or left the ground released. Call it from the
    loop that advances the simulation (e.g. at each step); returns the swaps it made."""
    swaps, i = 0, 0
    while diagram.HasSubsystemNamed(f"capsule_{i}_geometry"):
        system = diagram.GetSubsystemByName(f"capsule_{i}_geometry")
        if isinstance(system, CapsuleGeometry):
            swaps += system.AnchorAtRest(root_context)
        i += 1
    return swaps


def AddCameraScene(builder, spec, *, state_port=None, estimated_state_port=None,
                   capsule_pose_ports: Sequence | None = None, enabled_port=None,
                   frozen_port=None, vehicle_perception: bool = False) -> CameraScene:
    """Adds the camera scene of ``spec`` to ``builder``: one CameraSceneSpec (width 1), or
    a sequence of one per sample (width n = its length; every sample the same ``camera``
    and ``n_capsules``).

    Systems: ``scene_graph`` and ``eye_in_hand_camera`` (``scene_graph_j`` and
    ``eye_in_hand_camera_j`` per sample at n > 1), ``quadrotor_geometry``,
    ``capsule_i_geometry`` and ``capsule_vision`` (width n).

    ``state_port`` (12 n, the true states, component-major) poses the vehicles;
    ``estimated_state_port`` (12 n) is CapsuleVision's ``state`` (the camera poses it
    projects with); ``capsule_pose_ports[i]`` (3 n, p_WS) poses capsule i;
    ``enabled_port`` (n) and ``frozen_port`` (n) are CapsuleVision's ``enabled`` and
    ``frozen``. A port left None leaves that input unconnected: to be fixed in the
    context, or (capsules) at the origin, (camera) always enabled, never frozen.

    The camera below the body never sees the vehicle: unless ``vehicle_perception``, the
    vehicle's solids have no perception role (nothing the renderer draws moves with the
    vehicle, so the sun's shadow map is baked once while the capsules rest, see
    :func:`AnchorRestingCapsules`) and CapsuleVision draws the vehicle's shadow as an image
    effect (vision.vehicle_shadow) on the realistic field. ``vehicle_perception=True``
    gives the vehicle to the renderer (e.g. for another camera that shows it).

    Every SceneGraph gets one context made and dropped once its geometry is registered
    (see the comment in the code): geometry a caller registers in it afterwards is not
    covered, so its first context may render a few edge pixels differently.
    """
    specs = _specs(spec)
    n, n_caps = len(specs), specs[0].n_capsules
    if capsule_pose_ports is not None and len(capsule_pose_ports) != n_caps:
        raise ValueError(f"capsule_pose_ports: need {n_caps} ports (n_capsules), got "
                         f"{len(capsule_pose_ports)}")

    def named(base, j):
        return base if n == 1 else f"{base}_{j}"

    # Each SceneGraph gets all its geometry in one run, in the single mission's order
    # (vehicle, field, static geometry, capsules): RenderEngineVtk draws in an order set
    # by the geometry ids, so a sample's frames equal its single mission's only when its
    # ids follow each other as they do there.
    sgs = [builder.AddNamedSystem(named("scene_graph", j), SceneGraph()) for j in range(n)]
    vehicles, fields, caps = [], [], [[] for _ in range(n_caps)]
    for sg, s in zip(sgs, specs):
        vehicles.append(RegisterVehicle(sg, s.vehicle_shape, perception=vehicle_perception))
        fields.append(AddMissionField(
            sg, s.field, seed=s.seed, base=s.base, cap_sites=list(s.cap_sites),
            n_capsules=n_caps, release_height=s.release_height,
            capsule_mass=s.capsule_mass, gravity=s.gravity, body_radius=s.body_radius,
            body_length=s.body_length))
        if s.static_geometry is not None:
            s.static_geometry(sg)
        for i in range(n_caps):
            caps[i].append(RegisterCapsule(sg, name=f"capsule_{i}"))
    vehicle = VehicleGeometry.AddToBuilder(builder, sgs, state_port,
                                           shape=[s.vehicle_shape for s in specs],
                                           registered=vehicles)
    capsules = [CapsuleGeometry.AddToBuilder(
        builder, sgs, pose_port=None if capsule_pose_ports is None else capsule_pose_ports[i],
        name=f"capsule_{i}", burial=[f.burial(i) for f in fields], registered=caps[i])
        for i in range(n_caps)]
    sensors = [AddEyeInHandCamera(builder, sg, vehicle.body_frame_ids[j], specs[j].camera,
                                  name=named("eye_in_hand_camera", j))
               for j, sg in enumerate(sgs)]
    for sg in sgs:
        # The first context made of a SceneGraph renders a few edge pixels of some frames
        # differently from every later one (drake 1.51.1, RenderEngineVtk); one made and
        # dropped here makes every context of the caller's diagram render alike.
        sg.CreateDefaultContext()
    kws = [_vision_kwargs(f, s, vehicle_perception) for f, s in zip(fields, specs)]
    if n == 1:
        kwargs = dict(kws[0])
    else:
        kwargs = dict(effects=[k.get("effects") for k in kws],
                      seed=[k.get("seed", 0) for k in kws],
                      burial_depth=[k.get("burial_depth", 0.0) for k in kws])
    vision = builder.AddNamedSystem("capsule_vision", CapsuleVision(
        n=n, camera=specs[0].camera, **kwargs))
    for j, sensor in enumerate(sensors):
        builder.Connect(sensor.color_image_output_port(), vision.color_image_input_port(j))
    for port, name in ((estimated_state_port, "state"), (enabled_port, "enabled"),
                       (frozen_port, FROZEN_PORT)):
        if port is not None:
            builder.Connect(port, vision.GetInputPort(name))
    return CameraScene(scene_graphs=sgs, vehicle=vehicle, fields=fields, capsules=capsules,
                       sensors=sensors, vision=vision)


__all__ = ["AddCameraScene", "AnchorRestingCapsules", "CameraScene", "CameraSceneSpec"]
