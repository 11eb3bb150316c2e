"""The thesis's plants as Drake systems: parameters (Tables 6.1, 6.5),
Plant A/B (Eq 4.1/4.2), the rotor mixer (Eq 3.7/3.8), the prismatic arm
(Eq 3.29), the part-geometry calculator (Eq 3.30/3.31) and disturbances
(Eq 3.26, Section 3.5.4)."""

from drake_quad.plants.parameters import (  # noqa: F401
    ArmParams, CapsuleParams, MassProperties, QuadrotorParams,
    manipulator_mass_properties)
from drake_quad.plants.quadrotor import (  # noqa: F401
    GroundParams, PlantConfig, QuadrotorPlant, QuadrotorPlant_, STATE_NAMES,
    ground_effect, hover_state, quadrotor_dynamics)
from drake_quad.plants.mixer import (  # noqa: F401
    RotorMixer, U_from_rotor_speeds, mixer_matrix, rotor_speeds_from_U)
from drake_quad.plants.arm import PrismaticArm, PrismaticArm_  # noqa: F401
from drake_quad.plants.disturbances import (  # noqa: F401
    NoiseParams, SensorNoise, SinusoidalWind, WindParams)
