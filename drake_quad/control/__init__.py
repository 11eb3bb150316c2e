"""Flight and arm controllers of Chapter 4 as Drake systems.

Every flight controller has input ``state`` (12, thesis order), input
``reference`` (18, see :mod:`drake_quad.control.reference`) and output
``U_command`` (4). Gains are the frozen dataclasses of
:mod:`drake_quad.control.gains` (Tables 6.2-6.5).
"""

from drake_quad.control.gains import (  # noqa: F401
    AdrcGains, ArmPdGains, BacksteppingGains, LandingAdrcGains,
    PositionEsoGains)
from drake_quad.control.reference import (  # noqa: F401
    CHANNELS, REFERENCE_SIZE, make_reference, reference_index)
from drake_quad.control.model import ControllerModel  # noqa: F401
from drake_quad.control.backstepping import (  # noqa: F401
    BacksteppingController, BacksteppingController_, backstepping_law)
from drake_quad.control.adrc import (  # noqa: F401
    AdrcController, AdrcController_)
from drake_quad.control.adrc_law import (  # noqa: F401
    adrc_law, true_total_disturbance)
from drake_quad.control.eso import (  # noqa: F401
    MakeEsoLinearSystem, eso_matrices)
from drake_quad.control.landing_profile import (  # noqa: F401
    PROFILES, LandingProfile, LandingProfileParams, MakeLandingTrajectory,
    landing_profile)
from drake_quad.control.arm_pd import ArmPdController, arm_pd_law  # noqa: F401
