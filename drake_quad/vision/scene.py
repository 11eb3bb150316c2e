"""The scene SceneGraph renders: ground, quadrotor, distractors (the sensor capsule:
vision.capsule_geometry).

Geometry is registered by plain Python systems (no network: Drake's
``QuadrotorGeometry`` downloads a mesh at run time). Every geometry gets
``PerceptionProperties`` (for the RGB-D camera, RenderEngineVtk) and
``IllustrationProperties`` (for Meshcat replays) with the same diffuse colour.

Frames: W is the world (z up, ground z = 0), B the vehicle body (origin at the
centre of the cross, skid bottoms at z_B = -0.15 m).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.geometry import (
    Box,
    Cylinder,
    FramePoseVector,
    GeometryFrame,
    GeometryInstance,
    IllustrationProperties,
    PerceptionProperties,
    RenderLabel,
    Rgba,
)
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_quad.checks.ranges import check_range
from drake_quad.vision.vehicle_shape import VehicleShape, vehicle_solids

# Colours (linear RGB in [0, 1]).
SOIL_RGB = (0.76, 0.60, 0.42)  # open desert field (thesis Fig 1.4); sandy soil
RED_RGB = (1.0, 0.0, 0.0)
GREEN_RGB = (0.0, 1.0, 0.0)

_next_label = [10]


def _label() -> RenderLabel:
    _next_label[0] += 1
    return RenderLabel(_next_label[0])


def _assign_roles(scene_graph, source_id, geometry_id, rgb, label=None, *,
                  perception_role: bool = True) -> None:
    rgba = Rgba(rgb[0], rgb[1], rgb[2], 1.0)
    if perception_role:
        perception = PerceptionProperties()
        perception.AddProperty("phong", "diffuse", rgba)
        perception.AddProperty("label", "id", label if label is not None else _label())
        scene_graph.AssignRole(source_id, geometry_id, perception)
    illustration = IllustrationProperties()
    illustration.AddProperty("phong", "diffuse", rgba)
    scene_graph.AssignRole(source_id, geometry_id, illustration)


def _add_geometry(scene_graph, source_id, frame_id, X_FG, shape, name, rgb, *,
                  perception_role: bool = True):
    gid = scene_graph.RegisterGeometry(source_id, frame_id, GeometryInstance(X_FG, shape, name))
    _assign_roles(scene_graph, source_id, gid, rgb, perception_role=perception_role)
    return gid


def _add_anchored(scene_graph, source_id, X_WG, shape, name, rgb):
    gid = scene_graph.RegisterAnchoredGeometry(source_id, GeometryInstance(X_WG, shape, name))
    _assign_roles(scene_graph, source_id, gid, rgb)
    return gid


def X_WB_from_state(state) -> RigidTransform:
    """Pose of the body B in W from the 12-state (thesis 3.4 order).

    x = [phi, phi', theta, theta', psi, psi', z, z', x, x', y, y'];
    R_WB = Rz(psi) Ry(theta) Rx(phi) (ZYX Euler), p_WB = (x, y, z), z up.
    """
    s = np.asarray(state, dtype=float).reshape(-1)
    if s.shape[0] != 12:
        raise ValueError(f"state must have 12 entries (thesis 3.4 order), got {s.shape[0]}")
    phi, theta, psi = s[0], s[2], s[4]
    # RollPitchYaw(r, p, y).ToRotationMatrix() == Rz(y) Ry(p) Rx(r).
    R_WB = RollPitchYaw(phi, theta, psi).ToRotationMatrix()
    return RigidTransform(R_WB, [s[8], s[10], s[6]])


def state_from_pose(*, x=0.0, y=0.0, z=0.0, roll=0.0, pitch=0.0, yaw=0.0) -> np.ndarray:
    """A 12-state (thesis order) at rest at the given position [m] and ZYX angles [rad]."""
    s = np.zeros(12)
    s[0], s[2], s[4] = roll, pitch, yaw
    s[6], s[8], s[10] = z, x, y
    return s


def per_sample(value, n: int, name: str, is_one) -> list:
    """``value`` for each of ``n`` samples (drake_quad.plants.width): one value
    (``is_one(value)``) serves every sample, else a sequence of exactly n; ValueError
    naming ``name`` otherwise."""
    try:
        values = [value] * n if is_one(value) else list(value)
    except TypeError:
        values = []
    if len(values) != n or not all(is_one(v) for v in values):
        raise ValueError(f"{name} = {value!r}: need one value or a sequence of {n} (one per "
                         "sample)")
    return values


def _scene_graphs(scene_graph) -> list:
    """One SceneGraph (width 1) or a sequence of one per sample, as a list."""
    return [scene_graph] if hasattr(scene_graph, "RegisterSource") else list(scene_graph)


def _pose_port(system, n: int, j: int, calc, prerequisite) -> None:
    """Declares sample ``j``'s FramePoseVector output (``geometry_pose`` at n = 1), computed
    from ``prerequisite`` alone (a clock tick does not invalidate SceneGraph's poses)."""
    system.DeclareAbstractOutputPort(
        "geometry_pose" if n == 1 else f"geometry_pose_{j}",
        lambda: AbstractValue.Make(FramePoseVector()),
        lambda context, output: calc(context, output, j),
        prerequisites_of_calc={prerequisite.ticket()})


def _connect_poses(builder, system, scene_graph) -> None:
    """Each sample's poses of ``system`` -> its SceneGraph's source pose port."""
    for j, sg in enumerate(_scene_graphs(scene_graph)):
        builder.Connect(system.get_output_port(j), sg.get_source_pose_port(system.source_ids[j]))


def _ids(registered, n: int, owner: str):
    """(source ids, frame ids) of ``registered`` [(source id, frame id)], one per sample."""
    registered = list(registered)
    if len(registered) != n:
        raise ValueError(f"{owner}.registered: need {n} (source id, frame id) pairs, one per "
                         f"SceneGraph, got {len(registered)}")
    return [r[0] for r in registered], [r[1] for r in registered]


def RegisterVehicle(scene_graph, shape: VehicleShape = VehicleShape(), name="quadrotor", *,
                    perception: bool = True):
    """Registers the quadrotor's source, body frame ``{name}_body`` and geometry with
    ``scene_graph``; returns (source id, body frame id) for :class:`VehicleGeometry`.
    ``perception=False``: no solid gets the perception role (the renderer neither draws it
    nor its shadow; e.g. for a camera below the body that never sees it, with the shadow
    drawn as an image effect: vision.vehicle_shadow)."""
    sid = scene_graph.RegisterSource(name)
    fid = scene_graph.RegisterFrame(sid, GeometryFrame(f"{name}_body"))
    VehicleGeometry._register(scene_graph, sid, fid, shape, name, perception)
    return sid, fid


class VehicleGeometry(LeafSystem):
    """Registers the quadrotor and its gripper with SceneGraph and moves them with the state.

    .. pydrake_system::

        name: VehicleGeometry
        input_ports:
        - state
        output_ports:
        - geometry_pose

    ``state`` is the 12-vector of thesis 3.4 (it must be connected);
    ``geometry_pose`` is a FramePoseVector for SceneGraph's source pose port,
    holding X_WB with p_WB = (x, y, z) and R_WB = Rz(psi) Ry(theta) Rx(phi).

    Width n (drake_quad.plants.width): ``scene_graph`` a sequence of n SceneGraphs, one
    per sample (sample j's vehicle is registered in the j-th; ``shape`` one or n);
    ``state`` has 12 n entries (component-major) and the outputs are ``geometry_pose_0``
    ... ``geometry_pose_{n-1}``, sample j's for the j-th SceneGraph (``source_ids[j]``,
    ``body_frame_ids[j]``; ``source_id``, ``body_frame_id`` at n = 1). ``registered``:
    the (source id, frame id) :func:`RegisterVehicle` gave in each SceneGraph (None: the
    constructor registers them).
    """

    def __init__(self, *, scene_graph, shape: VehicleShape = VehicleShape(), name="quadrotor",
                 registered=None):
        super().__init__()
        sgs = _scene_graphs(scene_graph)
        self._n = n = len(sgs)
        shapes = per_sample(shape, n, "VehicleGeometry.shape",
                            lambda v: isinstance(v, VehicleShape))
        if registered is None:
            registered = [RegisterVehicle(sg, shapes[j], name) for j, sg in enumerate(sgs)]
        self.source_ids, self.body_frame_ids = _ids(registered, n, "VehicleGeometry")
        self._state_port = self.DeclareVectorInputPort("state", 12 * n)
        for j in range(n):
            _pose_port(self, n, j, self._calc_pose, self._state_port)
        if n == 1:  # the one sample's
            self.source_id, self.body_frame_id = self.source_ids[0], self.body_frame_ids[0]

    @staticmethod
    def _register(sg, sid, fid, sh: VehicleShape, name, perception: bool = True):
        for part, X_BG, shape, rgb, perceived in vehicle_solids(sh):
            _add_geometry(sg, sid, fid, X_BG, shape, f"{name}_{part}", rgb,
                          perception_role=perceived and perception)

    def _calc_pose(self, context, output, j):
        state = self._state_port.Eval(context)
        if self._n > 1:
            state = state.reshape(12, self._n)[:, j]
        output.get_mutable_value().set_value(self.body_frame_ids[j], X_WB_from_state(state))

    @staticmethod
    def AddToBuilder(builder, scene_graph, state_port, *, shape: VehicleShape = VehicleShape(),
                     name="quadrotor", registered=None) -> "VehicleGeometry":
        """Adds the system (``{name}_geometry``), connects ``state_port`` -> state and each
        sample's poses -> its SceneGraph (``scene_graph``: one, or one per sample)."""
        system = builder.AddNamedSystem(f"{name}_geometry", VehicleGeometry(
            scene_graph=scene_graph, shape=shape, name=name, registered=registered))
        if state_port is not None:
            builder.Connect(state_port, system.get_input_port(0))
        _connect_poses(builder, system, scene_graph)
        return system


def AddGround(scene_graph, *, size: float = 60.0, rgb=SOIL_RGB, name="ground"):
    """Adds a large box whose top face is the plane z = 0 (anchored). Returns its source id."""
    check_range("AddGround.size", size, 1.0, 1000.0, unit="m")
    sid = scene_graph.RegisterSource(name)
    _add_anchored(scene_graph, sid, RigidTransform([0, 0, -0.05]), Box(size, size, 0.1),
                  name, rgb)
    return sid


def AddDistractors(scene_graph, *, red_xy=None, green_xy=None, size: float = 0.05,
                   name="distractors"):
    """Adds a red and/or a green object (a squat cylinder, the cap's size or larger) on the ground.

    Either position may be None (that object is left out). Returns the source id.
    """
    check_range("AddDistractors.size", size, 0.005, 1.0, unit="m")
    sid = scene_graph.RegisterSource(name)
    for tag, xy, rgb in (("red", red_xy, RED_RGB), ("green", green_xy, GREEN_RGB)):
        if xy is None:
            continue
        _add_anchored(scene_graph, sid, RigidTransform([xy[0], xy[1], size / 2]),
                      Cylinder(size / 2, size), f"{name}_{tag}", rgb)
    return sid


class PoseFrame(LeafSystem):
    """A SceneGraph frame with no geometry, placed by an input pose (e.g. a free camera).

    .. pydrake_system::

        name: PoseFrame
        input_ports:
        - X_WF (optional)
        output_ports:
        - geometry_pose

    ``X_WF`` is an abstract RigidTransform; disconnected, the frame sits at ``default_X_WF``.
    """

    def __init__(self, *, scene_graph, default_X_WF: RigidTransform = RigidTransform(),
                 name="pose_frame"):
        super().__init__()
        self._default = RigidTransform(default_X_WF)
        self._pose_port = self.DeclareAbstractInputPort(
            "X_WF", AbstractValue.Make(RigidTransform())
        )
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: AbstractValue.Make(FramePoseVector()), self._calc_pose
        )
        self.source_id = scene_graph.RegisterSource(name)
        self.frame_id = scene_graph.RegisterFrame(self.source_id, GeometryFrame(name))

    def _calc_pose(self, context, output):
        if self._pose_port.HasValue(context):
            X = self._pose_port.Eval(context)
        else:
            X = self._default
        output.get_mutable_value().set_value(self.frame_id, X)


def look_at(p_WC, p_WT, up_W=(0.0, 1.0, 0.0)) -> RigidTransform:
    """Camera pose X_WC with optical axis +Z_C from p_WC towards p_WT, image-up roughly ``up_W``.

    Camera axes follow Drake's convention: +Z optical axis, +X right, +Y down.
    """
    p_WC = np.asarray(p_WC, float)
    z = np.asarray(p_WT, float) - p_WC
    nz = np.linalg.norm(z)
    if nz < 1e-9:
        raise ValueError("look_at: target coincides with the camera position")
    z /= nz
    up = np.asarray(up_W, float)
    y = -(up - np.dot(up, z) * z)  # +Y_C is image-down
    if np.linalg.norm(y) < 1e-9:
        raise ValueError("look_at: up_W is parallel to the viewing direction")
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return RigidTransform(RotationMatrix(np.column_stack([x, y, z])), p_WC)


__all__ = [
    "AddDistractors",
    "AddGround",
    "PoseFrame",
    "RegisterVehicle",
    "SOIL_RGB",
    "VehicleGeometry",
    "VehicleShape",
    "X_WB_from_state",
    "per_sample",
    "look_at",
    "state_from_pose",
    "vehicle_solids",
]
