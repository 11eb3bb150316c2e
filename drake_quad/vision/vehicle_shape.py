"""The rendered quadrotor's shape: its dimensions and its solids in the body frame B.

B: origin at the centre of the cross, z up, skid bottoms at z_B = -skid_height. One list
of solids (:func:`vehicle_solids`) serves the registration with SceneGraph
(vision.scene.RegisterVehicle) and the shadow drawn as an image effect
(vision.vehicle_shadow).
"""

from __future__ import annotations

import dataclasses

from pydrake.geometry import Box, Cylinder
from pydrake.math import RigidTransform

from drake_quad.checks.ranges import check_range

VEHICLE_RGB = (0.15, 0.15, 0.17)  # linear RGB in [0, 1]
ROTOR_RGB = (0.30, 0.30, 0.32)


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


def vehicle_solids(sh: VehicleShape) -> list:
    """The rendered quadrotor's solids in B: (part name, X_BG, shape, rgb, perceived), where
    ``perceived`` says whether the RGB-D camera's renderer draws it (and its shadow)."""
    I = RigidTransform()
    # Central hub and the cross arms (along body x and y).
    parts = [("hub", I, Box(0.14, 0.14, 0.05), VEHICLE_RGB, True),
             ("arm_x", I, Box(2 * sh.arm_length, 0.03, 0.02), VEHICLE_RGB, True),
             ("arm_y", I, Box(0.03, 2 * sh.arm_length, 0.02), VEHICLE_RGB, True)]
    # Four rotor discs at the arm tips (rotors 1..4 at +x, +y, -x, -y), for Meshcat only:
    # spinning propellers are nearly see-through, so they cast no solid shadow in the
    # rendered field (and the camera below the body never sees them).
    for i, (cx, cy) in enumerate(
        [(sh.arm_length, 0), (0, sh.arm_length), (-sh.arm_length, 0), (0, -sh.arm_length)]
    ):
        parts.append((f"rotor{i + 1}", RigidTransform([cx, cy, 0.03]),
                      Cylinder(sh.rotor_radius, 0.005), ROTOR_RGB, False))
    # Two skids: a rail along x and two struts each; rail bottom at z_B = -skid_height.
    rail_h = 0.02
    for side, sy in (("left", sh.skid_half_spacing), ("right", -sh.skid_half_spacing)):
        parts.append((f"skid_{side}", RigidTransform([0, sy, -sh.skid_height + rail_h / 2]),
                      Box(0.36, 0.02, rail_h), VEHICLE_RGB, True))
        strut_len = sh.skid_height - rail_h
        for sx in (-0.12, 0.12):
            parts.append((f"strut_{side}_{sx:+.2f}", RigidTransform([sx, sy, -strut_len / 2]),
                          Box(0.015, 0.015, strut_len), VEHICLE_RGB, True))
    # Prismatic arm housing + Barrett hand on the central axis, ending at -gripper_bottom.
    g_len = sh.gripper_bottom - 0.025
    parts.append(("gripper", RigidTransform([0, 0, -0.025 - g_len / 2]),
                  Cylinder(sh.gripper_radius, g_len), VEHICLE_RGB, True))
    return parts


__all__ = ["ROTOR_RGB", "VEHICLE_RGB", "VehicleShape", "vehicle_solids"]
