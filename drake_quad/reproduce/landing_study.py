"""Touchdown numbers of a landing log (Section 6.4.3,
diagrams/adrc_landing.yaml): the peak descent speed before the first
contact, the touchdown time and speed, the skid clearance after it and the
rms error against the Eq 4.85 profile.

Why the landing as written hits the ground (measured in the report's rows,
claims_landing): the ESO starts with F^ = 0 while the true altitude
disturbance is -g, so Eq 4.67's U1 = (v - F^)/b0 is about zero for the
first ~0.5 s (free fall) before the observer has caught up; and profile L1
itself descends at up to alpha beta / (4 (1 + gamma)) = 6.06 m/s around t =
c/beta = 1 s (closed_forms.profile_peak_rate), faster than Table 6.4's PD
(k1 = 1.96, k2 = 2.85: poles -1.16, -1.69 rad/s) follows.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.analysis.logging import SimulationLog

# [m] a contact is counted when the skids are within this of their rest
# height (the skid spring compresses ~2 mm under the vehicle's weight).
CONTACT_MARGIN = 0.005


@dataclasses.dataclass(frozen=True)
class LandingNumbers:
    # [m/s] the largest descent speed before the first contact.
    peak_descent_speed: float
    # [s] first time the skids reach the ground (nan: never).
    touchdown_time: float
    # [m/s] descent speed at that time.
    touchdown_speed: float
    # [m] highest skid clearance after the first contact (0: no bounce).
    bounce_height: float
    # [m] rms(z - z_L) over the whole run.
    rms_profile_error: float
    # [-] fraction of the run with a rotor at a limit.
    saturated_fraction: float


def landing_numbers(log: SimulationLog, skid_height: float) -> LandingNumbers:
    """Touchdown and bounce of a landing log (state z, zdot; reference z)."""
    t = log.t
    z = log.channel("state", "z")
    vz = log.channel("state", "zdot")
    clearance = z - skid_height
    contact = np.flatnonzero(clearance <= CONTACT_MARGIN)
    if contact.size == 0:
        td_t, td_v, bounce, k = math.nan, math.nan, 0.0, len(t)
    else:
        k = int(contact[0])
        # The last sample before contact carries the impact speed.
        j = max(k - 1, 0)
        td_t, td_v = float(t[k]), float(-vz[j])
        bounce = float(max(np.max(clearance[k:]), 0.0))
    peak = float(np.max(-vz[:max(k, 1)]))
    err = z - log.reference_value("z")
    sat = float(np.mean(log["saturated"][:, 0] > 0)) if log.has(
        "saturated") else 0.0
    return LandingNumbers(
        peak_descent_speed=peak, touchdown_time=td_t, touchdown_speed=td_v,
        bounce_height=bounce, rms_profile_error=float(np.sqrt(np.mean(
            err ** 2))), saturated_fraction=sat)
