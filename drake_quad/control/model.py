"""What a controller knows about the plant: its nominal model.

Backstepping for Plant B is designed with the disturbances known (Section
4.2.5: drag, ground effect G, CoM offset z_G, m-bar, and the wind when its
port is connected). ADRC uses only the input gains b0 of each channel
(Section 4.3: l/Ixx, l/Iyy, 1/Izz, cos(phi)cos(theta)/m, times G when landing).
"""

from __future__ import annotations

from dataclasses import dataclass

from drake_quad.plants.parameters import manipulator_mass_properties
from drake_quad.plants.quadrotor import PlantConfig


@dataclass(frozen=True, kw_only=True)
class ControllerModel:
    """Nominal plant constants a controller is designed with."""
    model_b: bool          # [-] Plant B (Eq 4.2) or Plant A (Eq 4.1)
    m: float               # [kg] m (Plant A) or m-bar (Plant B)
    Ixx: float             # [kg m^2]
    Iyy: float             # [kg m^2]
    Izz: float             # [kg m^2]
    l: float               # [m] moment arm of U2, U3 (Table 6.1)
    g: float               # [m/s^2]
    Jr: float              # [kg m^2] rotor inertia (Table 6.1)
    kt: float              # [1/s] translational drag (Plant B; 0 for A)
    kr: float              # [1/s] rotational drag (Plant B; 0 for A)
    zG: float              # [m] CoM below the body origin (Plant B; 0 for A)
    rho: float             # [-] ground-effect coefficient (Eq 3.25)
    r: float               # [m] rotor radius (Eq 3.25)
    G_max: float           # [-] cap of G (project choice, see plants)

    @staticmethod
    def from_plant_config(config: PlantConfig,
                          payload_attached: bool | None = None
                          ) -> "ControllerModel":
        """The model of ``config``'s plant; Plant B with or without the
        capsule (default: ``config.payload_attached``)."""
        if not isinstance(config, PlantConfig):
            raise ValueError(
                f"plant_config must be a PlantConfig, got "
                f"{type(config).__name__}")
        q = config.quad
        common = dict(l=q.arm_length, g=q.gravity, Jr=q.rotor_inertia,
                      rho=q.ground_effect_rho, r=q.rotor_radius,
                      G_max=q.ground_effect_max)
        if config.model == "A":
            return ControllerModel(model_b=False, m=q.mass, Ixx=q.Ixx,
                                   Iyy=q.Iyy, Izz=q.Izz, kt=0.0, kr=0.0,
                                   zG=0.0, **common)
        attached = (config.payload_attached if payload_attached is None
                    else bool(payload_attached))
        mp = manipulator_mass_properties(q, config.arm, config.capsule,
                                         with_capsule=attached)
        return ControllerModel(model_b=True, m=mp.mass, Ixx=mp.Ixx,
                               Iyy=mp.Iyy, Izz=mp.Izz,
                               kt=q.drag_translation, kr=q.drag_rotation,
                               zG=mp.z_G, **common)
