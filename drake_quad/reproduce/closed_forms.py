"""The closed forms the verdicts use. Each is derived in
``docs/closed_forms.md`` (the section named in its docstring) and tested
against a case solved independently (tests/test_claims_closed_forms.py).
"""

from __future__ import annotations

import math


def backstepping_altitude_offset(*, gravity: float, plant_mass: float,
                                 model_mass: float, pa: float,
                                 pb: float) -> float:
    """[m] steady z - z_r of the backstepping altitude loop (Eq 4.38 / 4.62,
    z-up) whose model mass ``model_mass`` differs from the plant's
    ``plant_mass``: -g (m/m_model - 1) / (pa pb + 1), with (pa, pb) =
    (p7, p8) of Table 6.2 (closed_forms.md, "Backstepping altitude offset").
    """
    if plant_mass <= 0 or model_mass <= 0:
        raise ValueError("plant_mass and model_mass must be > 0")
    return -gravity * (plant_mass / model_mass - 1.0) / (pa * pb + 1.0)


def eso_disturbance_lag(p, omega: float) -> float:
    """|1 - H(j omega)| of the linear ESO of Eq 4.66 with exact b0,
    H(s) = F^/F = p3 / (s^3 + p1 s^2 + p2 s + p3): the fraction of a
    sinusoidal total disturbance at ``omega`` the estimate misses
    (closed_forms.md, "ESO disturbance lag")."""
    p1, p2, p3 = p
    s = 1j * omega
    return float(abs((s ** 3 + p1 * s ** 2 + p2 * s)
                     / (s ** 3 + p1 * s ** 2 + p2 * s + p3)))


def bandwidth_for_lag(lag: float, omega: float) -> float:
    """[rad/s] the bandwidth w0 of an ESO with a triple pole at -w0
    (p = 3 w0, 3 w0^2, w0^3) whose |1 - H(j omega)| equals ``lag``
    (bisection; the lag falls monotonically with w0)."""
    if not 0.0 < lag < 1.0:
        raise ValueError(f"lag = {lag!r}: must be in (0, 1)")
    lo, hi = 1e-3, 1e4
    for _ in range(200):
        w = math.sqrt(lo * hi)
        if eso_disturbance_lag((3 * w, 3 * w * w, w ** 3), omega) > lag:
            lo = w
        else:
            hi = w
    return math.sqrt(lo * hi)


def profile_peak_rate(alpha: float, beta: float, gamma: float) -> float:
    """[m/s] max |z_L'| of Eq 4.85: alpha beta / (4 (1 + gamma)), reached
    at t = c / beta (closed_forms.md, "Landing profile")."""
    return alpha * beta / (4.0 * (1.0 + gamma))


def profile_final_height(alpha: float, gamma: float) -> float:
    """[m] z_L(t -> inf) of Eq 4.85: alpha gamma / (1 + gamma)."""
    return alpha * gamma / (1.0 + gamma)


def held_noise_integral_std(sigma: float, hold: float, t: float) -> float:
    """[m s] std of the integral over [0, t] of zero-mean noise of std
    ``sigma`` held constant for ``hold`` seconds at a time (independent
    samples): sigma sqrt(hold t) at t a multiple of ``hold``
    (closed_forms.md, "Integrated noise")."""
    return sigma * math.sqrt(hold * t)


def ground_effect_hover_thrust(mass: float, gravity: float,
                               G: float) -> float:
    """[N] the thrust that hovers m at a height where the ground effect is
    G (Eq 3.25 acts on the thrust): m g / G."""
    return mass * gravity / G
