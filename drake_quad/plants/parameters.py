"""Physical parameters of the quadrotor-manipulator system.

Frozen dataclasses; every field carries its unit and its source in a comment.
Validation happens on construction: a non-finite, negative or inconsistent
value raises ``ValueError`` naming the field and the allowed range.

Where the numbers come from (see README, "thesis to code"):

- :class:`QuadrotorParams` is Table 6.1 (the default parameter set). Table 6.1
  gives I_xx = 0.018, I_yy = 0.008 for Plant A, although Section 6.4.1 says
  a5 = (I_xx - I_yy)/I_zz = 0; we ship Table 6.1 as printed (so Plant A has
  a5 != 0) and Plant B uses the J-bar column (0.053, 0.053, 0.091), for which
  a5 = 0 holds.
- k_f, k_m and the maximum rotor speed are not in the thesis. They are chosen
  for a 15" (r = 0.1905 m) propeller: k_f = 3.0e-5 N s^2 gives a hover speed
  of sqrt(1.6*9.81/(4*3e-5)) = 361.6 rad/s (3453 rpm) for 1.6 kg, typical for
  15" props; k_m = k_f * 0.016 m (drag-to-thrust ratio of such props); the
  maximum speed 700 rad/s (6685 rpm) gives a thrust-to-weight of 3.75 for
  1.6 kg and 2.99 with the capsule (2.0 kg).
- The part geometry of Section 3.5.6 (:mod:`drake_quad.plants.part_geometry`)
  gives inertias about 100x smaller than Table 6.1; it is a calculator, not the
  default.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from drake_quad.checks.ranges import check_fields, outside


@dataclass(frozen=True, kw_only=True)
class QuadrotorParams:
    """The quadrotor (Plant A) and quadrotor-manipulator (Plant B) constants."""

    # [kg] Table 6.1 row 1: quadrotor alone (Plant A).
    mass: float = 1.6
    # [kg m^2] Table 6.1 rows 8-10, first column (Plant A).
    Ixx: float = 0.018
    Iyy: float = 0.008
    Izz: float = 0.035
    # [kg m^2] Table 6.1 rows 8-10, second column: J-bar of the
    # quadrotor-manipulator *with* the capsule (Plant B).
    Ixx_bar: float = 0.053
    Iyy_bar: float = 0.053
    Izz_bar: float = 0.091
    # [m] Table 6.1 row 13: rotor shaft to centre distance (moment arm of U2, U3).
    arm_length: float = 0.45
    # [m] Table 6.1 row 2: rotor radius (15" propeller).
    rotor_radius: float = 0.1905
    # [kg m^2] Table 6.1 row 12: rotor inertia J_r.
    rotor_inertia: float = 6e-4
    # [1/s] Table 6.1 row 4: translational drag per unit mass (Eq 3.18, 4.2).
    drag_translation: float = 0.3729
    # [1/s] Table 6.1 row 5: rotational drag per unit inertia (Eq 3.20, 4.2).
    drag_rotation: float = 0.3729
    # [-] Table 6.1 row 6: ground-effect coefficient rho (Eq 3.23-3.25).
    ground_effect_rho: float = 8.6
    # [-] project choice: upper bound of G (Eq 3.25 is singular at
    # z_r = (r/4) sqrt(rho) = 0.1397 m; G is capped here, reached at 0.1976 m).
    ground_effect_max: float = 2.0
    # [m/s^2] Table 6.1 row 7.
    gravity: float = 9.81
    # [N s^2] project choice (not in the thesis): thrust constant, Eq 3.3.
    k_f: float = 3.0e-5
    # [N m s^2] project choice (not in the thesis): drag-moment constant, Eq 3.3.
    k_m: float = 4.8e-7
    # [rad/s] project choice (not in the thesis): maximum rotor speed.
    max_rotor_speed: float = 700.0
    # [m] Fig 3.2 / Section 6.3.3: landing-skid height h_LZ (body origin
    # altitude when resting on the ground).
    skid_height: float = 0.15

    def __post_init__(self):
        check_fields(self, {
            "mass": (0.0, True, 100.0),
            "Ixx": (0.0, True, 10.0), "Iyy": (0.0, True, 10.0),
            "Izz": (0.0, True, 10.0), "Ixx_bar": (0.0, True, 10.0),
            "Iyy_bar": (0.0, True, 10.0), "Izz_bar": (0.0, True, 10.0),
            "arm_length": (0.0, True, 5.0),
            "rotor_radius": (0.0, True, 2.0),
            "rotor_inertia": (0.0, False, 1.0),
            "drag_translation": (0.0, False, 100.0),
            "drag_rotation": (0.0, False, 100.0),
            "ground_effect_rho": (0.0, False, 100.0),
            "ground_effect_max": (1.0, True, 100.0),
            "gravity": (0.0, True, 100.0),
            "k_f": (0.0, True, 1.0), "k_m": (0.0, True, 1.0),
            "max_rotor_speed": (0.0, True, 1e5),
            "skid_height": (0.0, True, 5.0),
        })
        # Table 6.1's Plant A inertia (0.018, 0.008, 0.035) violates the
        # rigid-body triangle inequality (0.018 + 0.008 < 0.035): no real
        # body has it. It is shipped as printed (it is the thesis's model);
        # see triangle_inequality_violations().
        if self.max_thrust() <= self.mass * self.gravity:
            raise outside(
                "QuadrotorParams.max_rotor_speed", self.max_rotor_speed,
                round(self.hover_rotor_speed(self.mass), 1), 1e5,
                lo_open=True, unit="rad/s",
                note=f"the maximum thrust {self.max_thrust():.3f} N must "
                f"hover mass = {self.mass!r} kg")

    def triangle_inequality_violations(self) -> list[str]:
        """Inertia sets that no rigid body can have (I_a + I_b < I_c)."""
        bad = []
        for tag, (a, b, c) in {
            "Ixx/Iyy/Izz": (self.Ixx, self.Iyy, self.Izz),
            "Ixx_bar/Iyy_bar/Izz_bar": (self.Ixx_bar, self.Iyy_bar,
                                        self.Izz_bar),
        }.items():
            if a + b < c or a + c < b or b + c < a:
                bad.append(tag)
        return bad

    def max_thrust(self) -> float:
        """[N] Total thrust with all rotors at the maximum speed (Eq 3.7)."""
        return 4.0 * self.k_f * self.max_rotor_speed ** 2

    def hover_rotor_speed(self, mass: float) -> float:
        """[rad/s] Rotor speed that hovers ``mass`` out of ground effect."""
        return math.sqrt(mass * self.gravity / (4.0 * self.k_f))

    def ground_effect_singular_height(self) -> float:
        """[m] z_r at which Eq 3.25 is singular: (r/4) sqrt(rho)."""
        return self.rotor_radius / 4.0 * math.sqrt(self.ground_effect_rho)


@dataclass(frozen=True, kw_only=True)
class ArmParams:
    """The 1-DOF prismatic arm with its Barrett-type end effector (Table 6.5)."""

    # [kg] Table 6.5 row 1: arm (prismatic joint + end effector).
    mass: float = 0.2
    # [m] Table 6.5 row 2 / Table 6.1 row 11: CoM offset z_G of the
    # quadrotor-manipulator *with* the capsule, below the body origin.
    z_G: float = 0.08
    # [m] project choice: stroke limits of the prismatic joint (Eq 3.29);
    # Section 6.4.4 extends the end effector 0.10 m.
    stroke_min: float = 0.0
    stroke_max: float = 0.15
    # [m] project choice: gripper zone-of-reach radius zeta (Eq 5.1, 0.12 m).
    reach_radius: float = 0.12

    def __post_init__(self):
        check_fields(self, {
            "mass": (0.0, True, 10.0),
            "z_G": (0.0, False, 1.0),
            "stroke_min": (0.0, False, 1.0),
            "stroke_max": (0.0, True, 2.0),
            "reach_radius": (0.0, True, 1.0),
        })
        if self.stroke_max <= self.stroke_min:
            raise outside("ArmParams.stroke_max", self.stroke_max,
                          self.stroke_min, 2.0, lo_open=True, unit="m",
                          note="the stroke ends above stroke_min")


@dataclass(frozen=True, kw_only=True)
class CapsuleParams:
    """The geophone sensor capsule (Table 6.1 row 14, Section 5.4)."""

    # [kg] Table 6.1 row 14.
    mass: float = 0.2
    # [m] project choice: distance of the grasped capsule's CoM below the
    # body origin (skids 0.15 m + gripper), used to split J-bar and z_G into
    # "with" and "without" the capsule by the parallel-axis theorem (Eq 3.30)
    # and Eq 3.31.
    attach_depth: float = 0.25
    # [m] Section 5.4: cap diameter 0.04 m.
    cap_diameter: float = 0.04
    # [m] project choice: capsule body (cylinder) radius and length.
    body_radius: float = 0.02
    body_length: float = 0.12
    # [-] project choice: drag coefficient of the falling capsule (cylinder).
    drag_coefficient: float = 0.8

    def __post_init__(self):
        check_fields(self, {
            "mass": (0.0, True, 10.0),
            "attach_depth": (0.0, False, 2.0),
            "cap_diameter": (0.0, True, 1.0),
            "body_radius": (0.0, True, 1.0),
            "body_length": (0.0, True, 2.0),
            "drag_coefficient": (0.0, False, 5.0),
        })


@dataclass(frozen=True, kw_only=True)
class MassProperties:
    """Mass, CoM offset and principal inertia of one payload configuration."""
    mass: float      # [kg]
    z_G: float       # [m] CoM below the body origin (Eq 3.31)
    Ixx: float       # [kg m^2]
    Iyy: float       # [kg m^2]
    Izz: float       # [kg m^2]


def manipulator_mass_properties(
        quad: QuadrotorParams, arm: ArmParams, capsule: CapsuleParams,
        *, with_capsule: bool) -> MassProperties:
    """Mass properties of the quadrotor-manipulator (Plant B).

    With the capsule: m-bar = m + m_arm + m_capsule (1.8 + 0.2 = 2.0 kg,
    Section 6.3.3), z_G and J-bar from Tables 6.1/6.5. Without it, the capsule
    (a point mass at ``capsule.attach_depth`` below the body origin) is removed:
    Eq 3.31 for z_G and the parallel-axis theorem of Eq 3.30 for J-bar.
    """
    m_with = quad.mass + arm.mass + capsule.mass
    if with_capsule:
        return MassProperties(mass=m_with, z_G=arm.z_G, Ixx=quad.Ixx_bar,
                              Iyy=quad.Iyy_bar, Izz=quad.Izz_bar)
    m_without = quad.mass + arm.mass
    d = capsule.attach_depth
    # Eq 3.31: sum(m_i d_i) / sum(m_i), with the capsule's moment removed.
    z_G = (m_with * arm.z_G - capsule.mass * d) / m_without
    # Eq 3.30: parallel-axis term of the (on-axis) capsule point mass, taken
    # about the composite CoM before and after removal.
    dIxy = capsule.mass * (d - arm.z_G) ** 2 + m_without * (arm.z_G - z_G) ** 2
    Ixx, Iyy = quad.Ixx_bar - dIxy, quad.Iyy_bar - dIxy
    if Ixx <= 0 or Iyy <= 0 or z_G < -1.0:
        raise ValueError(
            f"CapsuleParams.attach_depth = {d!r} removes more inertia than "
            f"J-bar holds (Ixx_bar = {quad.Ixx_bar}); allowed: a depth "
            "giving positive Ixx, Iyy without the capsule")
    return MassProperties(mass=m_without, z_G=z_G, Ixx=Ixx, Iyy=Iyy,
                          Izz=quad.Izz_bar)
