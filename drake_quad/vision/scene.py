"""The scene SceneGraph renders: ground, quadrotor, sensor capsule, distractors, checkerboard.

Geometry is registered by plain Python systems (no network: Drake's
``QuadrotorGeometry`` downloads a mesh at run time). Every geometry gets
``PerceptionProperties`` (for the RGB-D camera, RenderEngineVtk) and
``IllustrationProperties`` (for Meshcat replays) with the same diffuse colour.

Frames: W is the world (z up, ground z = 0), B the vehicle body (origin at the
centre of the cross, skid bottoms at z_B = -0.15 m), S the capsule frame (origin
at the centre of the capsule's base).
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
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

from drake_quad.checks.ranges import check_int, check_range

# Colours (linear RGB in [0, 1]).
SOIL_RGB = (0.76, 0.60, 0.42)  # open desert field (thesis Fig 1.4); sandy soil
CAP_RGB = (0.0, 0.0, 1.0)  # thesis 5.4.4: R = 0, G = 0, B = 255 (HSV 240 deg, 100 %, 100 %)
CAPSULE_BODY_RGB = (0.55, 0.55, 0.57)  # grey housing (not specified by the thesis)
VEHICLE_RGB = (0.15, 0.15, 0.17)
ROTOR_RGB = (0.30, 0.30, 0.32)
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


@dataclasses.dataclass(frozen=True)
class VehicleShape:
    """Dimensions of the rendered quadrotor + gripper (visual only)."""

    arm_length: float = 0.45  # m, centre to rotor axis (thesis Table 6.1, l)
    rotor_radius: float = 0.1905  # m (thesis 3.5.5, r)
    skid_height: float = 0.15  # m, body origin to skid bottom (thesis 6.1, landing at z = 0.15)
    skid_half_spacing: float = 0.16  # m, lateral offset of each skid from the centre (chosen)
    gripper_radius: float = 0.03  # m, Barrett-hand housing on the central axis (chosen)
    gripper_bottom: float = 0.10  # m below the body origin (chosen; camera sits just below it)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            check_range(f"VehicleShape.{f.name}", getattr(self, f.name), 0.0, 2.0,
                        lo_open=True, hi_open=True, unit="m")

    @staticmethod
    def from_params(params) -> "VehicleShape":
        """Arm length, rotor radius and skid height from a plants ``QuadrotorParams``."""
        return VehicleShape(arm_length=params.arm_length, rotor_radius=params.rotor_radius,
                            skid_height=params.skid_height)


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
    """

    def __init__(self, *, scene_graph, shape: VehicleShape = VehicleShape(), name="quadrotor"):
        super().__init__()
        self._state_port = self.DeclareVectorInputPort("state", 12)
        self.DeclareAbstractOutputPort(
            "geometry_pose",
            lambda: AbstractValue.Make(FramePoseVector()),
            self._calc_pose,
        )
        self.source_id = scene_graph.RegisterSource(name)
        self.body_frame_id = scene_graph.RegisterFrame(
            self.source_id, GeometryFrame(f"{name}_body")
        )
        self._register(scene_graph, shape, name)

    def _register(self, sg, sh: VehicleShape, name):
        sid, fid = self.source_id, self.body_frame_id
        I = RigidTransform()
        # Central hub and the cross arms (along body x and y).
        _add_geometry(sg, sid, fid, I, Box(0.14, 0.14, 0.05), f"{name}_hub", VEHICLE_RGB)
        _add_geometry(sg, sid, fid, I, Box(2 * sh.arm_length, 0.03, 0.02), f"{name}_arm_x",
                      VEHICLE_RGB)
        _add_geometry(sg, sid, fid, I, Box(0.03, 2 * sh.arm_length, 0.02), f"{name}_arm_y",
                      VEHICLE_RGB)
        # Four rotor discs at the arm tips (rotors 1..4 at +x, +y, -x, -y), for Meshcat only:
        # spinning propellers are nearly see-through, so they cast no solid shadow in the
        # rendered field (and the camera below the body never sees them).
        for i, (cx, cy) in enumerate(
            [(sh.arm_length, 0), (0, sh.arm_length), (-sh.arm_length, 0), (0, -sh.arm_length)]
        ):
            _add_geometry(sg, sid, fid, RigidTransform([cx, cy, 0.03]),
                          Cylinder(sh.rotor_radius, 0.005), f"{name}_rotor{i + 1}", ROTOR_RGB,
                          perception_role=False)
        # Two skids: a rail along x and two struts each; rail bottom at z_B = -skid_height.
        rail_h = 0.02
        for side, sy in (("left", sh.skid_half_spacing), ("right", -sh.skid_half_spacing)):
            _add_geometry(sg, sid, fid, RigidTransform([0, sy, -sh.skid_height + rail_h / 2]),
                          Box(0.36, 0.02, rail_h), f"{name}_skid_{side}", VEHICLE_RGB)
            strut_len = sh.skid_height - rail_h
            for sx in (-0.12, 0.12):
                _add_geometry(sg, sid, fid, RigidTransform([sx, sy, -strut_len / 2]),
                              Box(0.015, 0.015, strut_len), f"{name}_strut_{side}_{sx:+.2f}",
                              VEHICLE_RGB)
        # Prismatic arm housing + Barrett hand on the central axis, ending at -gripper_bottom.
        g_len = sh.gripper_bottom - 0.025
        _add_geometry(sg, sid, fid, RigidTransform([0, 0, -0.025 - g_len / 2]),
                      Cylinder(sh.gripper_radius, g_len), f"{name}_gripper", VEHICLE_RGB)

    def _calc_pose(self, context, output):
        X_WB = X_WB_from_state(self._state_port.Eval(context))
        output.get_mutable_value().set_value(self.body_frame_id, X_WB)

    @staticmethod
    def AddToBuilder(builder, scene_graph, state_port, *, shape: VehicleShape = VehicleShape(),
                     name="quadrotor") -> "VehicleGeometry":
        """Adds the system, connects ``state_port`` -> state and its poses -> SceneGraph."""
        system = builder.AddNamedSystem(f"{name}_geometry",
                                        VehicleGeometry(scene_graph=scene_graph, shape=shape,
                                                        name=name))
        if state_port is not None:
            builder.Connect(state_port, system.get_input_port(0))
        builder.Connect(system.get_output_port(0),
                        scene_graph.get_source_pose_port(system.source_id))
        return system


@dataclasses.dataclass(frozen=True)
class CapsuleShape:
    """Sensor capsule: a grey cylindrical body with a blue round cap on top."""

    cap_diameter: float = 0.04  # m (thesis 5.4.1, d_s)
    cap_thickness: float = 0.005  # m (chosen: a thin lid)
    body_radius: float = 0.02  # m (plants CapsuleParams.body_radius; only the cap shows from above)
    body_height: float = 0.115  # m (CapsuleParams.body_length 0.12 minus the lid)

    def __post_init__(self):
        for f in dataclasses.fields(self):
            check_range(f"CapsuleShape.{f.name}", getattr(self, f.name), 0.0, 1.0,
                        lo_open=True, hi_open=True, unit="m")

    @staticmethod
    def from_params(params, cap_thickness: float = 0.005) -> "CapsuleShape":
        """Dimensions from a plants ``CapsuleParams`` (total length = body_length)."""
        return CapsuleShape(cap_diameter=params.cap_diameter, cap_thickness=cap_thickness,
                            body_radius=params.body_radius,
                            body_height=params.body_length - cap_thickness)

    @property
    def cap_top_height(self) -> float:
        """Height of the cap's top face above the capsule base [m]."""
        return self.body_height + self.cap_thickness


class CapsuleGeometry(LeafSystem):
    """Registers the sensor capsule with SceneGraph at a fixed or an input pose.

    .. pydrake_system::

        name: CapsuleGeometry
        input_ports:
        - capsule_pose (optional)
        output_ports:
        - geometry_pose

    ``capsule_pose`` is either a 3-vector p_WS (the base centre; the capsule stays
    upright) or, with ``pose_size=7``, [qw, qx, qy, qz, x, y, z] (Drake's free-body
    order). Disconnected: the capsule stands at the constructor's ``position``.
    ``burial`` (field.Burial, 3-vector poses only): a capsule at rest on the ground
    (p_WS z <= 0) is drawn ``depth`` lower and tilted by ``tilt`` about the horizontal axis
    at ``azimuth`` (its base centre is the pivot), as the impact left it.
    """

    def __init__(self, *, scene_graph, position=(0.0, 0.0, 0.0), pose_size: int = 3,
                 shape: CapsuleShape = CapsuleShape(), name="capsule", burial=None):
        super().__init__()
        if pose_size not in (3, 7):
            raise ValueError(f"pose_size must be 3 or 7, got {pose_size!r}")
        if burial is not None and pose_size != 3:
            raise ValueError("burial applies to 3-vector poses only (pose_size=3)")
        self._burial = None
        if burial is not None:
            axis = np.array([np.cos(burial.azimuth), np.sin(burial.azimuth), 0.0])
            self._burial = RigidTransform(RotationMatrix(AngleAxis(burial.tilt, axis)),
                                          [0.0, 0.0, -burial.depth])
        p = np.asarray(position, dtype=float).reshape(-1)
        if p.shape[0] != 3 or not np.all(np.isfinite(p)):
            raise ValueError(f"position must be 3 finite numbers, got {position!r}")
        self.shape = shape
        self._pose_size = pose_size
        self._default_X_WS = RigidTransform(p)
        self._pose_port = self.DeclareVectorInputPort("capsule_pose", pose_size)
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: AbstractValue.Make(FramePoseVector()), self._calc_pose
        )
        self.source_id = scene_graph.RegisterSource(name)
        self.frame_id = scene_graph.RegisterFrame(self.source_id, GeometryFrame(name))
        sid, fid = self.source_id, self.frame_id
        _add_geometry(scene_graph, sid, fid, RigidTransform([0, 0, shape.body_height / 2]),
                      Cylinder(shape.body_radius, shape.body_height), f"{name}_body",
                      CAPSULE_BODY_RGB)
        _add_geometry(scene_graph, sid, fid,
                      RigidTransform([0, 0, shape.body_height + shape.cap_thickness / 2]),
                      Cylinder(shape.cap_diameter / 2, shape.cap_thickness), f"{name}_cap",
                      CAP_RGB)

    def _calc_pose(self, context, output):
        if self._pose_port.HasValue(context):
            v = self._pose_port.Eval(context)
            if self._pose_size == 3:
                X_WS = RigidTransform(v)
                if self._burial is not None and v[2] <= 1e-9:
                    X_WS = RigidTransform(v) @ self._burial
            else:
                q = Quaternion(v[:4] / np.linalg.norm(v[:4]))
                X_WS = RigidTransform(RotationMatrix(q), v[4:])
        else:
            X_WS = self._default_X_WS
            if self._burial is not None and X_WS.translation()[2] <= 1e-9:
                X_WS = X_WS @ self._burial
        output.get_mutable_value().set_value(self.frame_id, X_WS)

    @staticmethod
    def AddToBuilder(builder, scene_graph, *, pose_port=None, position=(0.0, 0.0, 0.0),
                     pose_size: int = 3, shape: CapsuleShape = CapsuleShape(),
                     name="capsule", burial=None) -> "CapsuleGeometry":
        system = builder.AddNamedSystem(
            f"{name}_geometry",
            CapsuleGeometry(scene_graph=scene_graph, position=position, pose_size=pose_size,
                            shape=shape, name=name, burial=burial),
        )
        if pose_port is not None:
            builder.Connect(pose_port, system.get_input_port(0))
        builder.Connect(system.get_output_port(0),
                        scene_graph.get_source_pose_port(system.source_id))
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


@dataclasses.dataclass(frozen=True)
class CheckerboardSpec:
    """Calibration board of thesis 5.4.2: 50x50 cm, 10x10 squares of 5 cm."""

    squares: int = 10  # per side (thesis 5.4.2)
    square_size: float = 0.05  # m (thesis 5.4.2)
    margin: float = 0.05  # m of white border around the squares (chosen; helps detection)
    thickness: float = 0.002  # m

    def __post_init__(self):
        check_int("CheckerboardSpec.squares", self.squares, 3, 30)
        check_range("CheckerboardSpec.square_size", self.square_size, 0.005, 0.5, unit="m")
        check_range("CheckerboardSpec.margin", self.margin, 0.0, 0.5, unit="m")
        check_range("CheckerboardSpec.thickness", self.thickness, 0.0, 0.1, lo_open=True,
                    unit="m")

    @property
    def inner_corners(self) -> tuple[int, int]:
        return (self.squares - 1, self.squares - 1)

    def corner_points_F(self) -> np.ndarray:
        """Inner-corner positions in the board frame F (origin at the board centre, z up), (N, 3).

        Order: x fastest, then y. (Calibration uses planar object points with OpenCV's
        own corner order; the board is symmetric, so only spacing matters there.)
        """
        n = self.squares - 1
        half = self.squares * self.square_size / 2
        pts = []
        for j in range(n):
            for i in range(n):
                pts.append([-half + (i + 1) * self.square_size, -half + (j + 1) * self.square_size,
                            self.thickness])
        return np.array(pts)


def AddCheckerboard(scene_graph, *, spec: CheckerboardSpec = CheckerboardSpec(),
                    X_WF: RigidTransform = RigidTransform(), name="checkerboard"):
    """Adds the board as a white backing plate and 50 black squares (anchored).

    Board frame F: origin at the centre of the squares, z normal to the board; the top face
    of the squares is at z_F = thickness. Returns the source id.
    """
    sid = scene_graph.RegisterSource(name)
    s, n = spec.square_size, spec.squares
    half = n * s / 2
    side = n * s + 2 * spec.margin
    t = spec.thickness
    _add_anchored(scene_graph, sid, X_WF @ RigidTransform([0, 0, t / 2 - 0.0005]),
                  Box(side, side, t - 0.001), f"{name}_backing", (1.0, 1.0, 1.0))
    for j in range(n):
        for i in range(n):
            if (i + j) % 2:
                continue
            c = [-half + (i + 0.5) * s, -half + (j + 0.5) * s, t / 2]
            _add_anchored(scene_graph, sid, X_WF @ RigidTransform(c), Box(s, s, t),
                          f"{name}_sq_{i}_{j}", (0.0, 0.0, 0.0))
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
    "AddCheckerboard",
    "AddDistractors",
    "AddGround",
    "CAP_RGB",
    "CapsuleGeometry",
    "CapsuleShape",
    "CheckerboardSpec",
    "PoseFrame",
    "SOIL_RGB",
    "VehicleGeometry",
    "VehicleShape",
    "X_WB_from_state",
    "look_at",
    "state_from_pose",
]
