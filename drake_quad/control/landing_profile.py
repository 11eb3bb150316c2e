"""The smooth landing profile of Eq 4.85 as a reference source.

    z_L(t) = alpha - alpha / (1 + exp(-beta t + c) + gamma)

With E = exp(-beta t + c) and D = 1 + gamma + E the analytic derivatives are

    z_L'  = -alpha beta E / D^2
    z_L'' =  alpha beta^2 E (D - 2E) / D^3

z_L starts at alpha - alpha/(1 + gamma + e^c) (about alpha, the hover
height), descends around t = c/beta and tends to alpha gamma / (1 + gamma),
the height left above ground (L1: 5*0.031/1.031 = 0.150 m, the skid height).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import LeafSystem
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.control.gains import _check_number


@dataclass(frozen=True, kw_only=True)
class LandingProfileParams:
    """Eq 4.85's constants (Section 4.3.3: alpha, gamma > 0; preferably
    beta = alpha/2 for alpha < 20 and c >= beta)."""
    # [m] initial (hover) height alpha.
    alpha: float = 5.0
    # [1/s] rate of descent beta.
    beta: float = 5.0
    # [-] delay constant c (hover lasts about c/beta seconds).
    c: float = 5.0
    # [-] gamma sets the final height alpha gamma/(1 + gamma).
    gamma: float = 0.031
    # [s] time at which the profile's t = 0 is placed in the simulation.
    start_time: float = 0.0

    def __post_init__(self):
        owner = "LandingProfileParams"
        _check_number(owner, "alpha", self.alpha, hi=1000.0)
        _check_number(owner, "beta", self.beta, hi=1000.0)
        _check_number(owner, "c", self.c, lo=-100.0, lo_open=False, hi=100.0)
        _check_number(owner, "gamma", self.gamma, hi=100.0)
        _check_number(owner, "start_time", self.start_time, lo=0.0,
                      lo_open=False, hi=1e6)

    def final_height(self) -> float:
        """[m] lim z_L = alpha gamma / (1 + gamma)."""
        return self.alpha * self.gamma / (1.0 + self.gamma)


# Fig 4.3's five profiles (Section 4.3.3).
PROFILES = {
    "L1": LandingProfileParams(alpha=5.0, beta=5.0, c=5.0, gamma=0.031),
    "L2": LandingProfileParams(alpha=10.0, beta=5.0, c=1.0, gamma=0.1),
    "L3": LandingProfileParams(alpha=15.0, beta=7.5, c=1.5, gamma=0.15),
    "L4": LandingProfileParams(alpha=20.0, beta=10.0, c=2.0, gamma=0.2),
    "L5": LandingProfileParams(alpha=25.0, beta=12.5, c=2.5, gamma=0.25),
}


def landing_profile(t, params: LandingProfileParams):
    """(z_L, z_L', z_L'') of Eq 4.85 at time(s) t (numpy broadcasting)."""
    tau = np.asarray(t, dtype=float) - params.start_time
    a, b, g = params.alpha, params.beta, params.gamma
    # Clamp the exponent so very early times do not overflow (z_L = 0 + ...).
    E = np.exp(np.minimum(-b * tau + params.c, 700.0))
    D = 1.0 + g + E
    z = a - a / D
    dz = -a * b * E / D ** 2
    ddz = a * b * b * E * (D - 2.0 * E) / D ** 3
    return z, dz, ddz


def MakeLandingTrajectory(params: LandingProfileParams, *, duration: float,
                          dt: float = 0.01) -> PiecewisePolynomial:
    """Eq 4.85 as a cubic Hermite PiecewisePolynomial from start_time to
    start_time + duration (exact value and rate at every knot), for a C++
    ``TrajectorySource(traj, output_derivative_order=2)``."""
    _check_number("MakeLandingTrajectory", "duration", duration, hi=1e5)
    _check_number("MakeLandingTrajectory", "dt", dt, hi=duration)
    t = np.linspace(0.0, params.start_time + duration,
                    int(math.ceil((params.start_time + duration) / dt)) + 1)
    z, dz, _ = landing_profile(t, params)
    return PiecewisePolynomial.CubicHermite(t, z.reshape(1, -1),
                                            dz.reshape(1, -1))


class LandingProfile(LeafSystem):
    """Eq 4.85 and its analytic derivatives.

    .. pydrake_system::

        name: LandingProfile
        output_ports:
        - value
        - rate
        - acceleration
        - z_reference

    ``value`` [m], ``rate`` [m/s], ``acceleration`` [m/s^2]: z_L and its
    time derivatives; ``z_reference`` (3): the three together, the altitude
    block of a controller's ``reference``. Before ``start_time`` the profile
    is evaluated at negative tau (it is then flat at about alpha).
    """

    def __init__(self, *, params: LandingProfileParams | None = None):
        super().__init__()
        self.params = PROFILES["L1"] if params is None else params
        if not isinstance(self.params, LandingProfileParams):
            raise ValueError("params must be LandingProfileParams")
        for k, name in enumerate(("value", "rate", "acceleration")):
            self.DeclareVectorOutputPort(
                name, 1,
                lambda c, o, k=k: o.SetAtIndex(0, float(
                    landing_profile(c.get_time(), self.params)[k])),
                prerequisites_of_calc={self.time_ticket()})
        self.DeclareVectorOutputPort(
            "z_reference", 3,
            lambda c, o: o.SetFromVector(np.array(
                landing_profile(c.get_time(), self.params), dtype=float)),
            prerequisites_of_calc={self.time_ticket()})
