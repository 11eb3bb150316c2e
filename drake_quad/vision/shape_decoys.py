"""Blue flat shapes of about the cap's size that a detection campaign moves into view.

The field's own decoys (drake_quad.vision.terrain) differ from the cap in size or
elongation; these differ from it in shape only, at areas from once to 2.5 times the cap's
top face (0.04 m across): rectangles 12:7 and square, strips 3:1 and 6:1, rings and
half-discs, all in the cap's own blue (the hardest case for a colour segmentation), as 4 mm
plates lying on the ground. Seen from the camera, a plate on the ground is smaller than the
cap 0.12 m above it by Z_cap / Z_ground (0.69 across at 0.5 m, 0.94 at 2 m), so across the
altitudes the plates span from a little below to well above the cap's size in the image.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from pydrake.common.eigen_geometry import Quaternion
from pydrake.common.value import AbstractValue
from pydrake.geometry import Box, FramePoseVector, GeometryFrame, Mesh
from pydrake.math import RigidTransform, RotationMatrix
from pydrake.systems.framework import LeafSystem

from drake_quad.vision.field_meshes import cached_obj, plate_obj
from drake_quad.vision.capsule_geometry import CAP_RGB
from drake_quad.vision.scene import _add_geometry

PLATE_THICKNESS = 0.004  # [m]
HIDDEN_Z = -5.0  # [m] a decoy out of view lies this far below the ground


@dataclasses.dataclass(frozen=True)
class ShapeDecoy:
    """One plate: ``kind`` is box (``aspect`` long : short side), ring (``aspect`` inner /
    outer diameter) or half_disc; ``area_ratio`` its area over the cap's top face."""

    name: str
    kind: str
    area_ratio: float
    aspect: float = 1.0

    def outline(self, cap_diameter: float):
        """(x, y) [m] of the top face's outline about its area centroid (a box: its sides)."""
        area = self.area_ratio * math.pi * cap_diameter**2 / 4.0
        if self.kind == "box":
            short = math.sqrt(area / self.aspect)
            return (self.aspect * short, short)
        a = np.linspace(0.0, 2.0 * math.pi, 48, endpoint=False)
        if self.kind == "ring":  # area pi (R^2 - r^2) with r = aspect R
            R = math.sqrt(area / (math.pi * (1.0 - self.aspect**2)))
            circle = np.stack([np.cos(a), np.sin(a)], axis=1)
            return (R * circle, self.aspect * R * circle)
        r = math.sqrt(2.0 * area / math.pi)  # half_disc: area pi r^2 / 2
        t = np.linspace(0.0, math.pi, 25)
        pts = np.stack([r * np.cos(t), r * np.sin(t) - 4.0 * r / (3.0 * math.pi)], axis=1)
        return (pts, None)

    def radius(self, cap_diameter: float) -> float:
        """[m] radius of a disc about the centroid that holds the whole plate."""
        o = self.outline(cap_diameter)
        if self.kind == "box":
            return 0.5 * math.hypot(*o)
        return float(np.max(np.hypot(o[0][:, 0], o[0][:, 1])))


SHAPE_DECOYS = (
    ShapeDecoy("box_12x7_1.0", "box", 1.0, 12.0 / 7.0),
    ShapeDecoy("box_12x7_1.5", "box", 1.5, 12.0 / 7.0),
    ShapeDecoy("box_12x7_2.5", "box", 2.5, 12.0 / 7.0),
    ShapeDecoy("square_1.5", "box", 1.5, 1.0),
    ShapeDecoy("strip_3x1_1.5", "box", 1.5, 3.0),
    ShapeDecoy("strip_6x1_2.5", "box", 2.5, 6.0),
    ShapeDecoy("ring_1.3", "ring", 1.3, 0.5),
    ShapeDecoy("ring_1.6", "ring", 1.6, 0.65),
    ShapeDecoy("half_disc_1.5", "half_disc", 1.5),
    ShapeDecoy("half_disc_2.5", "half_disc", 2.5),
)


class ShapeDecoys(LeafSystem):
    """The plates of ``decoys`` (default :data:`SHAPE_DECOYS`), each on its own frame.

    .. pydrake_system::

        name: ShapeDecoys
        input_ports:
        - decoy_poses (optional)
        output_ports:
        - geometry_pose

    ``decoy_poses`` (7 per decoy, decoy after decoy: quaternion w, x, y, z of R_WD, then
    p_WD [m] of the plate's area centroid at mid-thickness); disconnected: every plate lies
    HIDDEN_Z below the ground, out of view.
    """

    def __init__(self, *, scene_graph, decoys=SHAPE_DECOYS, cap_diameter: float = 0.04,
                 cache_dir=None, name: str = "shape_decoys"):
        super().__init__()
        self.decoys = tuple(decoys)
        if not self.decoys:
            raise ValueError("ShapeDecoys.decoys must name at least one decoy")
        self.source_id = scene_graph.RegisterSource(name)
        self._frames = []
        for d in self.decoys:
            fid = scene_graph.RegisterFrame(self.source_id, GeometryFrame(f"{name}_{d.name}"))
            o = d.outline(cap_diameter)
            if d.kind == "box":
                shape = Box(o[0], o[1], PLATE_THICKNESS)
            else:
                shape = Mesh(str(cached_obj(cache_dir, f"plate_{d.name}",
                                            plate_obj(o[0], o[1], PLATE_THICKNESS))))
            _add_geometry(scene_graph, self.source_id, fid, RigidTransform(), shape,
                          f"{name}_{d.name}", CAP_RGB)
            self._frames.append(fid)
        self._poses = self.DeclareVectorInputPort("decoy_poses", 7 * len(self.decoys))
        self.DeclareAbstractOutputPort(
            "geometry_pose", lambda: AbstractValue.Make(FramePoseVector()), self._calc_pose)

    def hidden_poses(self) -> np.ndarray:
        """The ``decoy_poses`` value with every plate out of view."""
        return np.tile([1.0, 0.0, 0.0, 0.0, 0.0, 0.0, HIDDEN_Z], len(self.decoys))

    def _calc_pose(self, context, output):
        v = (self._poses.Eval(context) if self._poses.HasValue(context)
             else self.hidden_poses())
        poses = output.get_mutable_value()
        for j, fid in enumerate(self._frames):
            q = np.asarray(v[7 * j:7 * j + 4], float)
            R = RotationMatrix(Quaternion(q / np.linalg.norm(q)))
            poses.set_value(fid, RigidTransform(R, v[7 * j + 4:7 * j + 7]))

    @staticmethod
    def AddToBuilder(builder, scene_graph, **kwargs) -> "ShapeDecoys":
        system = builder.AddNamedSystem("shape_decoys", ShapeDecoys(scene_graph=scene_graph,
                                                                    **kwargs))
        builder.Connect(system.get_output_port(0),
                        scene_graph.get_source_pose_port(system.source_id))
        return system


__all__ = ["HIDDEN_Z", "PLATE_THICKNESS", "SHAPE_DECOYS", "ShapeDecoy", "ShapeDecoys"]
