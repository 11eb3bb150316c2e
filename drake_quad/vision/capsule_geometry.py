"""The sensor capsule in SceneGraph: its shape (a grey cylindrical body, a blue cap) and the
system that registers it and poses it, at rest anchored for the renderer.

Frame S is the capsule frame (origin at the centre of the capsule's base, z up); W the world.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis, Quaternion
from pydrake.common.value import AbstractValue
from pydrake.geometry import Cylinder, GeometryFrame
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_quad.checks.ranges import check_range
from drake_quad.vision.rest_anchor import anchor_frame, release_frame
from drake_quad.vision.scene import (_add_geometry, _connect_poses, _ids, _pose_port,
                                     _scene_graphs, per_sample)

# Colours (linear RGB in [0, 1]).
CAP_RGB = (0.0, 0.0, 1.0)  # thesis 5.4.4: R = 0, G = 0, B = 255 (HSV 240 deg, 100 %, 100 %)
CAPSULE_BODY_RGB = (0.55, 0.55, 0.57)  # grey housing (not specified by the thesis)


def RegisterCapsule(scene_graph, shape: "CapsuleShape" = None, name="capsule"):
    """Registers a sensor capsule's source, frame ``name`` and geometry (grey body, blue
    cap) with ``scene_graph``; returns (source id, frame id) for :class:`CapsuleGeometry`."""
    shape = CapsuleShape() if shape is None else shape
    sid = scene_graph.RegisterSource(name)
    fid = scene_graph.RegisterFrame(sid, GeometryFrame(name))
    _add_geometry(scene_graph, sid, fid, RigidTransform([0, 0, shape.body_height / 2]),
                  Cylinder(shape.body_radius, shape.body_height), f"{name}_body",
                  CAPSULE_BODY_RGB)
    _add_geometry(scene_graph, sid, fid,
                  RigidTransform([0, 0, shape.body_height + shape.cap_thickness / 2]),
                  Cylinder(shape.cap_diameter / 2, shape.cap_thickness), f"{name}_cap", CAP_RGB)
    return sid, fid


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


def burial_transform(burial) -> RigidTransform:
    """X_SB of a capsule at rest in the soil (field.Burial): tilted by ``tilt`` about the
    horizontal axis at ``azimuth`` through its base centre, then ``depth`` down."""
    b = burial
    return RigidTransform(
        RotationMatrix(AngleAxis(b.tilt, [np.cos(b.azimuth), np.sin(b.azimuth), 0.0])),
        [0.0, 0.0, -b.depth])


def cap_lean(burial, shape: CapsuleShape = CapsuleShape()) -> tuple:
    """[m] (x, y) of the cap's top centre from the capsule's base point once at rest with
    ``burial`` (None: upright, (0, 0)): where the camera sees the cap and the hand closes."""
    if burial is None:
        return (0.0, 0.0)
    p = burial_transform(burial).multiply(np.array([0.0, 0.0, shape.cap_top_height]))
    return (float(p[0]), float(p[1]))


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

    Width n (drake_quad.plants.width): ``scene_graph`` a sequence of n SceneGraphs, one
    per sample, ``burial`` one or n (None: not buried); ``capsule_pose`` has
    ``pose_size`` n entries (component-major) and the outputs are ``geometry_pose_0`` ...
    ``geometry_pose_{n-1}``, sample j's for the j-th SceneGraph (``source_ids[j]``,
    ``frame_ids[j]``; ``source_id``, ``frame_id`` at n = 1). ``registered``: the (source
    id, frame id) :func:`RegisterCapsule` gave in each SceneGraph (None: the constructor
    registers them).

    :meth:`AnchorAtRest` (called by the loop that advances the simulation) swaps a resting
    capsule for an anchored copy in its SceneGraph context, so that the renderer's shadow
    map is not baked again at every frame; its abstract state records the pose it last
    saw and whether the copy is in place.
    """

    def __init__(self, *, scene_graph, position=(0.0, 0.0, 0.0), pose_size: int = 3,
                 shape: CapsuleShape = CapsuleShape(), name="capsule", burial=None,
                 registered=None):
        super().__init__()
        sgs = _scene_graphs(scene_graph)
        self._n = n = len(sgs)
        if pose_size not in (3, 7):
            raise ValueError(f"pose_size must be 3 or 7, got {pose_size!r}")
        burials = per_sample(burial, n, "CapsuleGeometry.burial",
                             lambda v: not isinstance(v, (list, tuple)))
        if any(b is not None for b in burials) and pose_size != 3:
            raise ValueError("burial applies to 3-vector poses only (pose_size=3)")
        self._burial = [None if b is None else burial_transform(b) for b in burials]
        p = np.asarray(position, dtype=float).reshape(-1)
        if p.shape[0] != 3 or not np.all(np.isfinite(p)):
            raise ValueError(f"position must be 3 finite numbers, got {position!r}")
        self.shape = shape
        self._pose_size = pose_size
        self._default_X_WS = RigidTransform(p)
        self._pose_port = self.DeclareVectorInputPort("capsule_pose", pose_size * n)
        if registered is None:
            registered = [RegisterCapsule(sg, shape, name) for sg in sgs]
        self.source_ids, self.frame_ids = _ids(registered, n, "CapsuleGeometry")
        self._scene_graphs = sgs
        # per sample: (its pose X_WS (3 x 4) at the last AnchorAtRest call if at rest, else
        # None; whether its anchored copy is in its SceneGraph context)
        self._rest_index = self.DeclareAbstractState(AbstractValue.Make(((None, False),) * n))
        for j in range(n):
            _pose_port(self, n, j, self._calc_pose, self._pose_port)
        if n == 1:  # the one sample's
            self.source_id, self.frame_id = self.source_ids[0], self.frame_ids[0]

    def _X_WS(self, context, j):
        """Sample ``j``'s capsule pose X_WS (with its burial when at rest on the ground)."""
        burial = self._burial[j]
        if self._pose_port.HasValue(context):
            v = self._pose_port.Eval(context)
            if self._n > 1:
                v = v.reshape(self._pose_size, self._n)[:, j].copy()
            if self._pose_size == 3:
                X_WS = RigidTransform(v)
                if burial is not None and v[2] <= 1e-9:
                    X_WS = RigidTransform(v) @ burial
            else:
                q = Quaternion(v[:4] / np.linalg.norm(v[:4]))
                X_WS = RigidTransform(RotationMatrix(q), v[4:])
        else:
            X_WS = self._default_X_WS
            if burial is not None and X_WS.translation()[2] <= 1e-9:
                X_WS = X_WS @ burial
        return X_WS

    def _calc_pose(self, context, output, j):
        output.get_mutable_value().set_value(self.frame_ids[j], self._X_WS(context, j))

    def at_rest(self, context, j: int = 0) -> bool:
        """Whether sample ``j``'s capsule is on or below the ground (its input p_WS z <= 0,
        or the constructor's position when disconnected)."""
        if self._pose_port.HasValue(context):
            v = self._pose_port.Eval(context)
            z = v[(2 if self._pose_size == 3 else 6) * self._n + j]
        else:
            z = self._default_X_WS.translation()[2]
        return bool(z <= 1e-9)

    def AnchorAtRest(self, root_context) -> int:
        """Keeps each sample's resting capsule fixed for the renderer: once sample j's
        capsule is on the ground (:meth:`at_rest`) with the same pose as at the previous
        call, its perceived geometry in sample j's SceneGraph context becomes an anchored
        copy at that pose (vision.rest_anchor), so a camera's sun shadow map is baked once
        instead of at every frame; once the pose changes or it leaves the ground (carried,
        grasped), the copy goes and the frame's geometry is drawn again. The pose seen at
        each call and whether the copy is in place are this system's abstract state (the
        copy itself lives in the SceneGraph context). Call it from the loop that advances
        the simulation (each step: a few microseconds while nothing changes), twice before
        a first render of a resting capsule. Returns the number of swaps made."""
        ctx = self.GetMyMutableContextFromRoot(root_context)
        seen = ctx.get_abstract_state(self._rest_index).get_value()
        now, swapped = [], 0
        for j, sg in enumerate(self._scene_graphs):
            X_seen, anchored = seen[j]
            X_WS = self._X_WS(ctx, j) if self.at_rest(ctx, j) else None
            X34 = None if X_WS is None else X_WS.GetAsMatrix34()
            still = X34 is not None and X_seen is not None and np.array_equal(X_seen, X34)
            if anchored != still:  # a swap: in sample j's SceneGraph context
                sg_ctx = sg.GetMyMutableContextFromRoot(root_context)
                if anchored:
                    release_frame(sg, sg_ctx, self.source_ids[j], self.frame_ids[j])
                else:
                    anchor_frame(sg, sg_ctx, self.source_ids[j], self.frame_ids[j], X_WS)
                swapped += 1
            now.append((X34, still))
        if swapped or any((a[0] is None) != (b[0] is None) or (
                a[0] is not None and not np.array_equal(a[0], b[0])) for a, b in zip(seen, now)):
            ctx.get_mutable_abstract_state(self._rest_index).set_value(tuple(now))
        return swapped

    @staticmethod
    def AddToBuilder(builder, scene_graph, *, pose_port=None, position=(0.0, 0.0, 0.0),
                     pose_size: int = 3, shape: CapsuleShape = CapsuleShape(),
                     name="capsule", burial=None, registered=None) -> "CapsuleGeometry":
        """Adds the system (``{name}_geometry``), connects ``pose_port`` -> capsule_pose
        (None: disconnected) and each sample's poses -> its SceneGraph."""
        system = builder.AddNamedSystem(f"{name}_geometry", CapsuleGeometry(
            scene_graph=scene_graph, position=position, pose_size=pose_size, shape=shape,
            name=name, burial=burial, registered=registered))
        if pose_port is not None:
            builder.Connect(pose_port, system.get_input_port(0))
        _connect_poses(builder, system, scene_graph)
        return system


__all__ = ["CAPSULE_BODY_RGB", "CAP_RGB", "CapsuleGeometry", "CapsuleShape", "RegisterCapsule",
           "burial_transform", "cap_lean"]
