"""What the controller selector does with one sample's inputs: which
controller's U it passes (by the supervisor's ``controller_mode``) and the
flare's or spool-down's thrust ceiling. Pure functions of floats, called
per sample by
:class:`~drake_quad.mission.supervisor.controller_selector.ControllerSelector`.
"""

from __future__ import annotations

import math

import numpy as np

from drake_quad.mission.supervisor.modes import ControllerMode

# Names of the selector's U input ports (the sources of selected_input).
U_FLIGHT, U_LANDING, U_TRANSIT = "U_flight", "U_landing", "U_transit"


def mode_code(value: float) -> int:
    """The ControllerMode code of a ``controller_mode`` input entry."""
    return int(value + 0.5)


def selected_input(mode: int, *, transit_connected: bool) -> str | None:
    """The U input passed in controller mode ``mode``: TRANSIT_LQR the
    transit controller's (the flight controller's while ``U_transit`` is
    disconnected), FLIGHT the flight controller's, LANDING_ADRC the landing
    ADRC's; None (zero U) for MOTORS_OFF and any other code."""
    if mode == ControllerMode.TRANSIT_LQR and transit_connected:
        return U_TRANSIT
    if mode in (ControllerMode.FLIGHT, ControllerMode.TRANSIT_LQR):
        return U_FLIGHT
    if mode == ControllerMode.LANDING_ADRC:
        return U_LANDING
    return None


def limited_U(mode: int, U: np.ndarray, limit: float | None,
              kf_over_km: float) -> np.ndarray:
    """The applied U of the picked ``U`` (4): in LANDING_ADRC with a finite
    ``limit`` [N] (None: the port disconnected), U1 capped to [0, limit]
    and U2..U4 scaled down until every rotor's thrust of Eq 3.8 at the
    capped U1 is >= 0 (the rotors spool down together; docs/decisions.md,
    "The spool-down scales the torques too"). Otherwise ``U`` itself.
    ``kf_over_km``: k_f / k_m, the yaw moment per unit of rotor thrust
    difference."""
    if mode != ControllerMode.LANDING_ADRC or limit is None or \
            not math.isfinite(limit):
        return U
    U = U.copy()
    U[0] = max(min(U[0], limit), 0.0)
    # Eq 3.8: F_i = U1/4 +- U2/2 or U3/2 +- (kf/km) U4/4.
    need = (max(abs(U[1]), abs(U[2])) / 2.0
            + kf_over_km * abs(U[3]) / 4.0)
    if need > U[0] / 4.0:
        U[1:] *= (U[0] / 4.0) / need
    return U


__all__ = ["U_FLIGHT", "U_LANDING", "U_TRANSIT", "limited_U", "mode_code",
           "selected_input"]
