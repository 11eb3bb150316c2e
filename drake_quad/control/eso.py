"""The extended state observers (ESO) of the ADRC, Section 4.3, z-up
(docs/control_derivation.md).

One ESO per actuated channel c in (phi, theta, psi, z), told nothing of the
disturbances: it sees the measured channel value y_c and the virtual control
v_c = b0_c U_c it commanded, and estimates (c, c', F_c) with F_c the total
disturbance of

    c'' = F_c + b0_c U_c                                     (Eq 4.63-4.65)

- linear ESO (Eq 4.66), states (c^, c^', F^)::

      c^'  = c^' + p1 (y - c^);  c^'' = F^ + p2 (y - c^) + v;  F^' = p3 (y - c^)

- noise-modified ESO (Eq 4.75/4.76; Eq 4.81's last row is a typo), with the
  integrated measurement x0 = int y as the fictitious state. Only the
  difference eps0 = x0 - x0^ enters, so the realisation keeps eps0::

      eps0' = y - c^ - p1 eps0;  c^' = c^' + p2 eps0;
      c^'' = F^ + p3 eps0 + v;   F^' = p4 eps0

- on the roll channel, the same noise-modified structure (Eq 4.80/4.81,
  :class:`NoiseModifiedEsoGains`);
- beyond the thesis: the IMU-aided altitude observer
  (gains.ImuAltitudeGains) and ESOs on x and y (gains.PositionEsoGains).

The law and the controller that runs these observers are in
:mod:`drake_quad.control.adrc`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from pydrake.systems.primitives import LinearSystem

from drake_quad.control.gains import (
    AdrcGains, ImuAltitudeGains, LandingAdrcGains, PositionEsoGains,
    check_hurwitz)
from drake_quad.control.reference import ACTUATED, STATE_INDEX


class EsoLayout:
    """Where each channel's estimates live in the ESO state vector.

    Channels in order (phi, theta, psi, z), then (x, y) with position ESOs;
    3 states each (Eq 4.66), the altitude 4 states (eps0 first) when it uses
    the noise-modified ESO, or (z^, z^', b^, F^) with ``imu_altitude``.
    """

    def __init__(self, *, noise_modified_altitude: bool,
                 position: bool = False, imu_altitude: bool = False,
                 noise_modified_roll: bool = False):
        if imu_altitude and noise_modified_altitude:
            raise ValueError("the altitude uses either the noise-modified "
                             "ESO or the IMU-aided observer, not both")
        self.noise_modified_altitude = noise_modified_altitude
        self.noise_modified_roll = bool(noise_modified_roll)
        self.imu_altitude = bool(imu_altitude)
        self.position = bool(position)
        self.channels = ACTUATED + (("x", "y") if position else ())
        self.start = {}
        n = 0
        for ch in self.channels:
            self.start[ch] = n
            n += 4 if (self.noise_modified(ch) or (
                ch == "z" and imu_altitude)) else 3
        self.size = n
        # (value, rate, disturbance) index of each channel, and per channel
        # (state index, value, rate, disturbance) for the per-tick readers.
        self._index = {}
        for ch in self.channels:
            s = self.start[ch]
            v = s + 1 if self.noise_modified(ch) else s
            d = s + 3 if (ch == "z" and imu_altitude) else v + 2
            self._index[ch] = (v, v + 1, d)
        self.slots = tuple((STATE_INDEX[ch], *self._index[ch])
                           for ch in self.channels)

    def noise_modified(self, ch) -> bool:
        """True if ``ch`` runs the noise-modified ESO (Eq 4.76 / 4.81)."""
        return (ch == "z" and self.noise_modified_altitude) or (
            ch == "phi" and self.noise_modified_roll)

    def value(self, ch):
        """Index of c^ (the estimate of the channel value): the entry after
        eps0 in a noise-modified channel, else the channel's first."""
        return self._index[ch][0]

    def rate(self, ch):
        """Index of the rate estimate (after the value)."""
        return self._index[ch][1]

    def disturbance(self, ch):
        """Index of the total-disturbance estimate: after the rate, or the
        fourth entry (F^) of the IMU-aided altitude."""
        return self._index[ch][2]

    def measurement_size(self):
        """Entries of the ESO's measurement input y: the channel values,
        then (a_m, a_m - b0 U_last) of z with ``imu_altitude``."""
        return len(self.channels) + (2 if self.imu_altitude else 0)


@dataclass(frozen=True, kw_only=True)
class NoiseModifiedEsoGains:
    """Gains p1..p4 of the noise-modified ESO of Eq 4.80/4.81 on the roll
    channel (Section 4.3.2). The thesis prints no roll set; the defaults
    are Table 6.4's (its only noise-modified set). The error dynamics have
    the characteristic polynomial s^4 + p1 s^3 + p2 s^2 + p3 s + p4."""
    # [1/s] Table 6.4 row 1 (default).
    p1: float = 32.3993
    # [1/s^2] Table 6.4 row 2.
    p2: float = 239.0597
    # [1/s^3] Table 6.4 row 3.
    p3: float = 817.1598
    # [1/s^4] Table 6.4 row 4.
    p4: float = 2346.6

    def __post_init__(self):
        check_hurwitz("NoiseModifiedEsoGains", ("p1", "p2", "p3", "p4"),
                      (self.p1, self.p2, self.p3, self.p4))

    def eso_gains(self) -> tuple[float, float, float, float]:
        return (self.p1, self.p2, self.p3, self.p4)


def _noise_modified_block(A, By, Bv, s: int, k: int, p) -> None:
    """Eq 4.76 / 4.80-4.81 on (eps0, c^, c^', F^), eps0 = x0 - x0^ with
    x0 = int y: eps0' = y - c^ - p1 eps0, c^' = c^' + p2 eps0,
    c^'' = F^ + p3 eps0 + v, F^' = p4 eps0 (Eq 4.81's last row is a typo:
    x3^ must not feed itself)."""
    p1, p2, p3, p4 = p
    A[s:s + 4, s:s + 4] = [[-p1, -1.0, 0.0, 0.0],
                           [p2, 0.0, 1.0, 0.0],
                           [p3, 0.0, 0.0, 1.0],
                           [p4, 0.0, 0.0, 0.0]]
    By[s, k] = 1.0
    Bv[s + 2, k] = 1.0


def eso_matrices(gains: AdrcGains, landing: LandingAdrcGains | None = None,
                 position: PositionEsoGains | None = None,
                 imu: ImuAltitudeGains | None = None,
                 roll: NoiseModifiedEsoGains | None = None):
    """(A, B_y, B_v, layout) of the ESO bank x^' = A x^ + B_y y + B_v v.

    y = measured (phi, theta, psi, z[, x, y]) and, with ``imu``, the
    measured vertical acceleration a_m and d_m = a_m - b0 U_last; v =
    virtual controls b0 U of the channels (for x, y: the nominal thrust
    accelerations). Eq 4.66 per channel; Eq 4.76 for the altitude if
    ``landing`` is given (the IMU-aided observer of ImuAltitudeGains if
    ``imu`` is too); x and y only with ``position``; the roll channel
    runs Eq 4.80/4.81 if ``roll`` is given.
    """
    if imu is not None and landing is None:
        raise ValueError("imu (ImuAltitudeGains) needs landing gains: the "
                         "IMU-aided observer replaces the landing ESO")
    layout = EsoLayout(
        noise_modified_altitude=landing is not None and imu is None,
        position=position is not None, imu_altitude=imu is not None,
        noise_modified_roll=roll is not None)
    n, m = layout.size, len(layout.channels)
    A = np.zeros((n, n))
    By = np.zeros((n, layout.measurement_size()))
    Bv = np.zeros((n, m))
    for k, ch in enumerate(layout.channels):
        s = layout.start[ch]
        if ch == "z" and imu is not None:
            l1, l2, l3 = imu.filter_gains()
            wF = imu.disturbance_bandwidth
            ka, kd = m, m + 1
            # (z^, w^, b^, F^): e = z_m - z^;  z^' = w^ + l1 e;
            # w^' = a_m - b^ + l2 e;  b^' = -l3 e;  F^' = wF (d_m - b^ - F^).
            A[s:s + 4, s:s + 4] = [[-l1, 1.0, 0.0, 0.0],
                                   [-l2, 0.0, -1.0, 0.0],
                                   [l3, 0.0, 0.0, 0.0],
                                   [0.0, 0.0, -wF, -wF]]
            By[s:s + 3, k] = [l1, l2, -l3]
            By[s + 1, ka] = 1.0
            By[s + 3, kd] = wF
        elif ch == "z" and landing is not None:
            # Eq 4.76 on (eps0, c^, c^', F^), eps0 = x0 - x0^, x0 = int y.
            _noise_modified_block(A, By, Bv, s, k, landing.eso_gains())
        elif ch == "phi" and roll is not None:
            # Eq 4.80/4.81: the same structure on the roll channel.
            _noise_modified_block(A, By, Bv, s, k, roll.eso_gains())
        else:
            p1, p2, p3 = (position.eso_gains() if ch in ("x", "y")
                          else gains.eso_gains())
            # Eq 4.66 on (c^, c^', F^).
            A[s:s + 3, s:s + 3] = [[-p1, 1.0, 0.0],
                                   [-p2, 0.0, 1.0],
                                   [-p3, 0.0, 0.0]]
            By[s:s + 3, k] = [p1, p2, p3]
            Bv[s + 1, k] = 1.0
    return A, By, Bv, layout


def discretize_eso(A, By, Bv, period: float):
    """Exact zero-order-hold discretisation: x^[k+1] = Ad x^[k] + Bd [y; v]."""
    n, m = A.shape[0], By.shape[1] + Bv.shape[1]
    M = np.zeros((n + m, n + m))
    M[:n, :n] = A
    M[:n, n:] = np.hstack([By, Bv])
    E = scipy.linalg.expm(M * period)
    return E[:n, :n], E[:n, n:]


def MakeEsoLinearSystem(*, gains: AdrcGains | None = None,
                        landing: LandingAdrcGains | None = None,
                        position: PositionEsoGains | None = None,
                        imu: ImuAltitudeGains | None = None,
                        period: float | None = None) -> LinearSystem:
    """The ESO bank as a Drake LinearSystem (C++; no Python at run time).

    Input (8, or 12 with ``position``): measured (phi, theta, psi, z[, x,
    y]), then the virtual controls v of the same channels. Output: the full
    ESO state (see :class:`EsoLayout`). ``period``: None continuous, else
    exact ZOH.
    """
    gains = AdrcGains() if gains is None else gains
    A, By, Bv, layout = eso_matrices(gains, landing, position, imu)
    B = np.hstack([By, Bv])
    C = np.eye(layout.size)
    D = np.zeros((layout.size, B.shape[1]))
    if period is None:
        return LinearSystem(A, B, C, D)
    Ad, Bd = discretize_eso(A, By, Bv, period)
    return LinearSystem(Ad, Bd, C, D, period)


def estimated_state_and_disturbance(x, eso, layout: EsoLayout):
    """(estimated_state (12), total_disturbance (6)): ESO estimates for
    phi, theta, psi, z (and x, y with position ESOs); without them x and y
    pass the measurement through and their disturbance entries are zero."""
    est = list(x)
    dist = [0.0 * x[0]] * 6
    for k, (i, v, r, d) in enumerate(layout.slots):
        est[i] = eso[v]
        est[i + 1] = eso[r]
        dist[k] = eso[d]
    return est, dist


def initial_eso_state(layout: EsoLayout, state, total_disturbance=None):
    """ESO state vector (``layout``) estimating ``state`` (12) and
    ``total_disturbance`` (4 or 6, default zero)."""
    eso = np.zeros(layout.size)
    for k, ch in enumerate(layout.channels):
        i = STATE_INDEX[ch]
        eso[layout.value(ch)] = state[i]
        eso[layout.rate(ch)] = state[i + 1]
        if total_disturbance is not None and k < len(
                total_disturbance):
            eso[layout.disturbance(ch)] = total_disturbance[k]
    return eso


__all__ = ["EsoLayout", "MakeEsoLinearSystem", "NoiseModifiedEsoGains",
           "discretize_eso", "eso_matrices",
           "estimated_state_and_disturbance", "initial_eso_state"]
