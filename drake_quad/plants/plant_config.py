"""The plant's configuration: which plant (A, Eq 4.1, or B, Eq 4.2), its
parameters (drake_quad.plants.parameters), the ground under the skids, and the
numeric parameter vector :class:`~drake_quad.plants.quadrotor.QuadrotorPlant`
carries (one entry per name of ``P``, filled by
:meth:`PlantConfig.parameter_vector`)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from drake_quad.checks.ranges import (check_bool, check_choice,
                                     check_fields, outside)
from drake_quad.plants.ground_effect_laws import GROUND_EFFECT_LAWS
from drake_quad.plants.parameters import (
    ArmParams, CapsuleParams, QuadrotorParams,
    manipulator_mass_properties)

# Index of each entry of the numeric parameter vector.
_P_NAMES = (
    "g", "l", "Jr", "kt", "kr", "rho", "r", "G_max", "skid",
    "kf", "km", "w_max",
    # Plant A mass properties.
    "mA", "IxxA", "IyyA", "IzzA",
    # Plant B without / with the capsule: m, z_G, Ixx, Iyy, Izz.
    "m0", "zG0", "Ixx0", "Iyy0", "Izz0",
    "m1", "zG1", "Ixx1", "Iyy1", "Izz1",
    # Ground contact.
    "w_ground", "w_tilt", "c_lateral", "mu_ground", "v_stiction",
)
P = {name: i for i, name in enumerate(_P_NAMES)}



@dataclass(frozen=True, kw_only=True)
class GroundParams:
    """The ground under the skids: a stiff, critically damped unilateral
    contact (the vehicle rests on its skids, never below z = 0)."""
    # [rad/s] vertical natural frequency of the skid contact (k = m w^2,
    # c = 2 m w); 60 rad/s sags g/w^2 = 2.7 mm at rest and a 5 m/s
    # touchdown sinks the skids at most v/(w e) = 3.1 cm.
    vertical_frequency: float = 60.0
    # [rad/s] frequency of the skids' levelling moment on roll/pitch.
    tilt_frequency: float = 30.0
    # [1/s] lateral friction rate per unit of normal load (N / (m g)).
    lateral_damping: float = 20.0
    # [-] Coulomb friction coefficient of the skids on the ground (dry soil
    # or grass ~0.4-0.6). The viscous term alone lets any steady side force
    # (wind on a landed vehicle) slide it at F / (m c load): 4 cm/s in light
    # Dryden turbulence, 0.1 m in the 2.5 s before a grasp.
    friction_coefficient: float = 0.5
    # [m/s] regularisation of the Coulomb term: -mu g load v / sqrt(|v|^2 +
    # v_s^2) (Drake's stiction tolerance idea). Below mu N the vehicle
    # creeps at about v_s F / (mu N); the term's rate at rest, mu g load /
    # v_s (98 /s at the load cap), keeps the mission's 10 ms RK2 step
    # stable together with the viscous term (h x 138 /s = 1.4 < 2).
    stiction_speed: float = 0.1

    def __post_init__(self):
        check_fields(self, {
            "vertical_frequency": (1.0, False, 1000.0),
            "tilt_frequency": (0.0, False, 1000.0),
            "lateral_damping": (0.0, False, 1000.0),
            "friction_coefficient": (0.0, False, 2.0),
            "stiction_speed": (1e-4, False, 10.0)})


@dataclass(frozen=True, kw_only=True)
class PlantConfig:
    """Which plant, with which parameters."""
    # "A" (Eq 4.1: quadrotor alone) or "B" (Eq 4.2: quadrotor-manipulator).
    model: str = "B"
    quad: QuadrotorParams = field(default_factory=QuadrotorParams)
    arm: ArmParams = field(default_factory=ArmParams)
    capsule: CapsuleParams = field(default_factory=CapsuleParams)
    ground: GroundParams = field(default_factory=GroundParams)
    # Model the ground (skid contact). Off for trajectory optimisation and
    # for pure Eq 4.1/4.2 checks.
    ground_contact: bool = True
    # Plant B: payload state when the `payload_attached` port is disconnected.
    payload_attached: bool = True
    # Plant B: the ground-effect law G(z_r) on the thrust (a key of
    # GROUND_EFFECT_LAWS): "quadrotor" (Eq 3.25) or "cheeseman_bennett"
    # (Eq 3.22). Both are capped at QuadrotorParams.ground_effect_max.
    ground_effect_law: str = "quadrotor"

    def __post_init__(self):
        check_choice("PlantConfig.model", self.model, ("A", "B"))
        check_choice("PlantConfig.ground_effect_law", self.ground_effect_law,
                     sorted(GROUND_EFFECT_LAWS))
        for name in ("ground_contact", "payload_attached"):
            check_bool(f"PlantConfig.{name}", getattr(self, name))
        for with_capsule in (False, True):
            mp = manipulator_mass_properties(
                self.quad, self.arm, self.capsule, with_capsule=with_capsule)
            # The inertia about the origin, I = I_c + m z_G^2 in the
            # origin frame, must leave a positive I_c: J-bar is about the
            # CoM, so this only asks for a plausible z_G.
            if min(mp.Ixx, mp.Iyy) <= mp.mass * mp.z_G ** 2:
                raise outside(
                    "ArmParams.z_G", self.arm.z_G, 0.0,
                    float(f"{math.sqrt(min(mp.Ixx, mp.Iyy) / mp.mass):.4g}"),
                    hi_open=True, unit="m",
                    note="m z_G^2 must stay below J-bar's I (z_G < sqrt(I/m))")

    def parameter_vector(self) -> np.ndarray:
        q = self.quad
        m0 = manipulator_mass_properties(q, self.arm, self.capsule,
                                         with_capsule=False)
        m1 = manipulator_mass_properties(q, self.arm, self.capsule,
                                         with_capsule=True)
        values = dict(
            g=q.gravity, l=q.arm_length, Jr=q.rotor_inertia,
            kt=q.drag_translation, kr=q.drag_rotation,
            rho=self.ground_effect_rho(), r=q.rotor_radius,
            G_max=q.ground_effect_max, skid=q.skid_height,
            kf=q.k_f, km=q.k_m, w_max=q.max_rotor_speed,
            mA=q.mass, IxxA=q.Ixx, IyyA=q.Iyy, IzzA=q.Izz,
            m0=m0.mass, zG0=m0.z_G, Ixx0=m0.Ixx, Iyy0=m0.Iyy, Izz0=m0.Izz,
            m1=m1.mass, zG1=m1.z_G, Ixx1=m1.Ixx, Iyy1=m1.Iyy, Izz1=m1.Izz,
            w_ground=self.ground.vertical_frequency,
            w_tilt=self.ground.tilt_frequency,
            c_lateral=self.ground.lateral_damping,
            mu_ground=self.ground.friction_coefficient,
            v_stiction=self.ground.stiction_speed)
        return np.array([values[n] for n in _P_NAMES], dtype=float)

    def ground_effect_rho(self) -> float:
        """[-] rho of the selected ground-effect law (Eq 3.22: 1)."""
        law = GROUND_EFFECT_LAWS[self.ground_effect_law]
        return self.quad.ground_effect_rho if law.rho is None else law.rho

    def ground_effect_valid(self, z_r: float) -> bool:
        """True if z_r [m] is in the selected law's Table 3.1 range."""
        return GROUND_EFFECT_LAWS[self.ground_effect_law].valid(
            z_r, self.quad.rotor_radius)

    def mass(self, payload_attached: bool | None = None) -> float:
        """[kg] Mass the plant flies with."""
        if self.model == "A":
            return self.quad.mass
        attached = (self.payload_attached if payload_attached is None
                    else payload_attached)
        return manipulator_mass_properties(
            self.quad, self.arm, self.capsule,
            with_capsule=attached).mass

    def hover_thrust(self, payload_attached: bool | None = None) -> float:
        """[N] U1 that hovers out of ground effect."""
        return self.mass(payload_attached) * self.quad.gravity


__all__ = ["GroundParams", "P", "PlantConfig"]
