"""The part-geometry calculator of Section 3.5.6-3.5.7 (Eq 3.30, Eq 3.31).

The thesis builds J-bar from five parts aligned on the central axis: the
cross-axis frame (two cylinders, q), the arm linker rod (cuboid, l), the end
effector (cube, c), two landing skids (cylinders, s) and the sensor capsule
(cylinder, k). Each formula below is the thesis's, term for term. With the
thesis's millimetre dimensions the result is about 100x smaller than the
J-bar column of Table 6.1 (e.g. I_xx ~ 6e-4 against 0.053), so Table 6.1
stays the default parameter set and this calculator is offered on its own
(README, "thesis to code", item 2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from drake_quad.checks.ranges import check_int, check_range


@dataclass(frozen=True, kw_only=True)
class PartGeometry:
    """Dimensions [m] and masses [kg] of Section 3.5.6 (defaults: the thesis's)."""
    # Cross-axis frame, cylinder q.
    R_q: float = 5e-3
    L_q: float = 45e-3
    m_q: float = 1.0
    # Arm linker rod, cuboid l.
    W_l: float = 5e-3
    H_l: float = 10e-3
    D_l: float = 0.0
    L_l: float = 5e-3
    m_l: float = 0.15
    # End effector, cube c (D_c: displacement from the central axis; the
    # thesis gives none, so 0).
    L_c: float = 10e-3
    D_c: float = 0.0
    m_c: float = 0.1
    # Two landing skids, cylinders s (mass each).
    R_s: float = 3e-3
    H_s: float = 20e-3
    D_s: float = 10e-3
    L_s: float = 22.5e-3
    m_s: float = 0.05
    n_skids: int = 2
    # Sensor capsule, cylinder k. D_k = (37.5 + epsilon) x 1e-3 m.
    R_k: float = 3e-3
    H_k: float = 10e-3
    D_k: float = (37.5 + 0.0333) * 1e-3
    L_k: float = 0.0
    m_k: float = 0.2

    def __post_init__(self):
        for name in self.__dataclass_fields__:
            value = getattr(self, name)
            if name == "n_skids":
                check_int("PartGeometry.n_skids", value, 0, 8)
                continue
            check_range(f"PartGeometry.{name}", value, 0.0, 10.0,
                        lo_open=name.startswith("m_"))


@dataclass(frozen=True)
class PartInertia:
    """Principal moments [kg m^2] of one part, as Eq 3.30 adds them."""
    Ix: float
    Iy: float
    Iz: float


@dataclass(frozen=True)
class CompositeInertia:
    parts: dict[str, PartInertia] = field(default_factory=dict)
    Ixx: float = 0.0
    Iyy: float = 0.0
    Izz: float = 0.0
    mass: float = 0.0


def part_inertias(g: PartGeometry = PartGeometry(),
                  *, with_capsule: bool = True) -> CompositeInertia:
    """J-bar by Eq 3.30: the parts' moments of Section 3.5.6 added."""
    parts = {}
    # Cylinder q (cross-axis frame).
    parts["frame"] = PartInertia(
        Ix=g.m_q * (g.R_q**2 / 4 + g.L_q**2 / 12 + g.R_q**2 / 2),
        Iy=g.m_q * (g.R_q**2 / 4 + g.L_q**2 / 12 + g.R_q**2 / 2),
        Iz=g.m_q * (g.R_q**2 / 4 + g.L_q**2 / 12 + g.R_q**2 / 4
                    + g.L_q**2 / 12))
    # Cuboid l (linker rod).
    parts["arm_rod"] = PartInertia(
        Ix=g.m_l * (g.W_l**2 / 12 + g.H_l**2 / 12 + g.D_l**2),
        Iy=g.m_l * (g.L_l**2 / 12 + g.H_l**2 / 12 + g.D_l**2),
        Iz=g.m_l * (g.L_l**2 / 2 + g.W_l**2 / 2))
    # Cube c (end effector).
    Ic = g.m_c * (g.L_c**2 / 6 + g.D_c**2)
    parts["end_effector"] = PartInertia(Ix=Ic, Iy=Ic, Iz=Ic)
    # Cylinders s (landing skids), n_skids of them.
    n = g.n_skids
    parts["skids"] = PartInertia(
        Ix=n * g.m_s * (g.R_s**2 / 4 + g.H_s**2 / 12 + g.D_s**2),
        Iy=n * g.m_s * (g.R_s**2 / 4 + g.H_s**2 / 12 + g.D_s**2 + g.L_s**2),
        Iz=n * g.m_s * (g.R_s**2 / 2 + g.L_s**2))
    mass = g.m_q + g.m_l + g.m_c + n * g.m_s
    if with_capsule:
        # Cylinder k (sensor capsule).
        parts["capsule"] = PartInertia(
            Ix=g.m_k * (g.R_k**2 / 4 + g.H_k**2 / 12 + g.D_k**2),
            Iy=g.m_k * (g.R_k**2 / 4 + g.H_k**2 / 12 + g.D_k**2 + g.L_k**2),
            Iz=g.m_k * (g.R_k**2 / 2 + g.L_k**2))
        mass += g.m_k
    return CompositeInertia(
        parts=parts,
        Ixx=math.fsum(p.Ix for p in parts.values()),
        Iyy=math.fsum(p.Iy for p in parts.values()),
        Izz=math.fsum(p.Iz for p in parts.values()),
        mass=mass)


def center_of_mass(masses, distances) -> float:
    """Eq 3.31: z_G = sum(m_i d_i) / sum(m_i) of parts on the central axis.

    ``masses`` [kg] and ``distances`` [m] (d_0 = 0 is the quadrotor itself).
    """
    masses, distances = list(masses), list(distances)
    if len(masses) != len(distances) or not masses:
        raise ValueError(
            f"center_of_mass: masses ({len(masses)}) and distances "
            f"({len(distances)}) must be non-empty and of equal length")
    for i, (m, d) in enumerate(zip(masses, distances)):
        check_range(f"center_of_mass.masses[{i}]", m, 0.0, math.inf,
                    unit="kg")
        check_range(f"center_of_mass.distances[{i}]", d, -100.0, 100.0,
                    unit="m")
    total = math.fsum(masses)
    if total <= 0:
        raise ValueError("center_of_mass: the masses must not all be zero")
    return math.fsum(m * d for m, d in zip(masses, distances)) / total
