"""Controller gains of Chapter 6 (Tables 6.2-6.5) as validated frozen dataclasses.

Every field carries its unit and its source in a comment. Construction
validates: each gain is a finite number inside its allowed range, and the
extended state observer gains of the ADRC controllers must make the ESO's
characteristic polynomial Hurwitz (Eq 4.66: s^3 + p1 s^2 + p2 s + p3; Eq 4.76:
s^4 + p1 s^3 + p2 s^2 + p3 s + p4); otherwise a ``ValueError`` names the field
and the allowed range.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from drake_quad.checks.ranges import (check_choice, check_fields,
                                     check_range, outside)

# [rad] Section 4.2.4: the position loop assumes |eps| <= 20 degrees.
MAX_TILT_DEFAULT = math.radians(20.0)


def _check_number(owner: str, name: str, value, *, lo: float = 0.0,
                  lo_open: bool = True, hi: float = 1e6,
                  unit: str = "") -> None:
    check_range(f"{owner}.{name}", value, lo, hi, lo_open=lo_open, unit=unit)


def _check_all_positive(obj, skip=()) -> None:
    check_fields(obj, {}, default=(0.0, True, 1e6), skip=skip)


def _check_tilt(obj) -> None:
    _check_number(type(obj).__name__, "max_tilt", obj.max_tilt, lo=0.0,
                  lo_open=True, hi=math.radians(60.0), unit="rad")


def check_period(period) -> None:
    """A controller's sampling period: None (continuous) or [1e-5, 0.1] s."""
    if period is not None:
        check_range("period", period, 1e-5, 0.1, unit="s",
                    note="or None: a continuous controller")


def check_hurwitz(owner: str, names: tuple[str, ...], coeffs) -> None:
    """Routh-Hurwitz test of s^n + c1 s^(n-1) + ... + cn (n = 3 or 4).

    Raises ValueError naming the coefficient (field) that breaks the
    condition, with the range of that field given the others.
    """
    c = [float(v) for v in coeffs]
    poly = " + ".join(
        [f"s^{len(c)}"] + [f"{n} s^{len(c) - 1 - i}" if len(c) - 1 - i > 1
                           else (f"{n} s" if len(c) - 1 - i == 1 else n)
                           for i, n in enumerate(names)])
    why = f"outside it the ESO characteristic polynomial {poly} is not Hurwitz"
    for n, v in zip(names, c):
        if v <= 0.0:
            raise outside(f"{owner}.{n}", v, 0.0, math.inf, lo_open=True,
                          note=why)
    if len(c) not in (3, 4):
        raise ValueError(f"{owner}: only 3rd/4th order ESOs, got {len(c)}")
    c1, c2, c3 = c[:3]
    if c1 * c2 <= c3:  # Routh: c1 c2 > c3
        raise outside(f"{owner}.{names[2]}", c3, 0.0,
                      float(f"{c1 * c2:.6g}"), lo_open=True, hi_open=True,
                      note=f"{why} ({names[2]} < {names[0]} {names[1]})")
    if len(c) == 4:
        c4 = c[3]
        # Routh: c1 c2 c3 > c3^2 + c1^2 c4
        if c1 * c2 * c3 <= c3 * c3 + c1 * c1 * c4:
            bound = (c1 * c2 * c3 - c3 * c3) / (c1 * c1)
            raise outside(
                f"{owner}.{names[3]}", c4, 0.0, float(f"{bound:.6g}"),
                lo_open=True, hi_open=True,
                note=f"{why} ({names[3]} < ({names[0]} {names[1]} "
                f"{names[2]} - {names[2]}^2)/{names[0]}^2)")


@dataclass(frozen=True, kw_only=True)
class BacksteppingGains:
    """Backstepping gains, Table 6.2 (Eq 4.24, 4.38-4.40, 4.44-4.45, 4.59-4.62).

    Each channel's error dynamics are e' = [[-pa, -1], [1, -pb]] e, so its
    design poles are the roots of s^2 + (pa + pb) s + (pa pb + 1).
    """
    # [1/s] Table 6.2 rows 1-2: roll, Eq 4.24 / 4.59.
    p1: float = 11.52
    p2: float = 8.40
    # [1/s] Table 6.2 rows 3-4: pitch, Eq 4.39 / 4.60.
    p3: float = 8.00
    p4: float = 7.50
    # [1/s] Table 6.2 rows 5-6: yaw, Eq 4.40 / 4.61.
    p5: float = 13.6263
    p6: float = 13.5392
    # [1/s] Table 6.2 rows 7-8: altitude, Eq 4.38 / 4.62.
    p7: float = 2.54
    p8: float = 5.49
    # [1/s^2] Table 6.2 rows 9-10: position loop proportional gains, Eq 4.45.
    kpx: float = 4.9
    kpy: float = 4.9
    # [1/s] Table 6.2 rows 11-12: position loop derivative gains, Eq 4.45.
    kdx: float = 7.3
    kdy: float = 8.3
    # [rad] Section 4.2.4: bound on the roll/pitch set-points of Eq 4.44.
    max_tilt: float = MAX_TILT_DEFAULT

    def __post_init__(self):
        _check_all_positive(self, skip=("max_tilt",))
        _check_tilt(self)

    def channel_gains(self, channel: str) -> tuple[float, float]:
        """(p_a, p_b) of 'phi', 'theta', 'psi' or 'z'."""
        return {"phi": (self.p1, self.p2), "theta": (self.p3, self.p4),
                "psi": (self.p5, self.p6), "z": (self.p7, self.p8)}[channel]


@dataclass(frozen=True, kw_only=True)
class AdrcGains:
    """ADRC gains of Plant B, Table 6.3 (ESO Eq 4.66, PD Eq 4.83).

    One linear ESO per channel phi, theta, psi, z with the same observer gains
    p1..p3 (Table 6.3 lists one set); PD gains per channel; x/y go through
    the position loop of Eq 4.44-4.45 with k1x, k2x, k1y, k2y.
    """
    # [1/s] Table 6.3 row 1: ESO gain p1 (Eq 4.66).
    p1: float = 29.5659
    # [1/s^2] Table 6.3 row 2: ESO gain p2.
    p2: float = 2907.0
    # [1/s^3] Table 6.3 row 3: ESO gain p3.
    p3: float = 3000.0
    # [1/s^2], [1/s] Table 6.3 rows 4-11: PD gains k1 (on e), k2 (on e'), Eq 4.83.
    k1_phi: float = 100.0
    k2_phi: float = 80.4975
    k1_theta: float = 100.0
    k2_theta: float = 21.5361
    k1_psi: float = 69.8457
    k2_psi: float = 16.8096
    k1_z: float = 10.5246
    k2_z: float = 9.5557
    # [1/s^2], [1/s] Table 6.3 rows 12-15: position loop, Eq 4.45.
    k1_x: float = 3.9
    k2_x: float = 7.3
    k1_y: float = 3.9
    k2_y: float = 8.3
    # [rad] Section 4.2.4: bound on the roll/pitch set-points of Eq 4.44.
    max_tilt: float = MAX_TILT_DEFAULT

    def __post_init__(self):
        _check_all_positive(self, skip=("max_tilt",))
        _check_tilt(self)
        check_hurwitz("AdrcGains", ("p1", "p2", "p3"),
                      (self.p1, self.p2, self.p3))

    def eso_gains(self) -> tuple[float, float, float]:
        return (self.p1, self.p2, self.p3)

    def pd_gains(self, channel: str) -> tuple[float, float]:
        """(k1, k2) of 'phi', 'theta', 'psi', 'z', 'x' or 'y'."""
        return (getattr(self, f"k1_{channel}"), getattr(self, f"k2_{channel}"))


@dataclass(frozen=True, kw_only=True)
class LandingAdrcGains:
    """Landing ADRC gains, Table 6.4: the noise-modified ESO of Eq 4.76
    (integrated measurement as the fictitious state x0) and the PD of Eq 4.83
    on the altitude channel."""
    # [1/s] Table 6.4 row 1: ESO gain p1 (Eq 4.76).
    p1: float = 32.3993
    # [1/s^2] Table 6.4 row 2.
    p2: float = 239.0597
    # [1/s^3] Table 6.4 row 3.
    p3: float = 817.1598
    # [1/s^4] Table 6.4 row 4.
    p4: float = 2346.6
    # [1/s^2] Table 6.4 row 5: PD gain on the altitude error, Eq 4.83.
    k1: float = 1.9628
    # [1/s] Table 6.4 row 6: PD gain on the altitude-rate error, Eq 4.83.
    k2: float = 2.8522

    def __post_init__(self):
        _check_all_positive(self)
        check_hurwitz("LandingAdrcGains", ("p1", "p2", "p3", "p4"),
                      (self.p1, self.p2, self.p3, self.p4))

    def eso_gains(self) -> tuple[float, float, float, float]:
        return (self.p1, self.p2, self.p3, self.p4)


@dataclass(frozen=True, kw_only=True)
class PositionEsoGains:
    """Extended state observers on x and y (beyond the thesis, which runs the
    position loop of Eq 4.44-4.45 as a plain PD, Section 4.3).

    Each horizontal channel is c'' = F_c + a_c with a_c the thrust
    acceleration of the nominal model at the measured attitude (Eq 4.2's
    x/y rows without drag or wind); the ESO of Eq 4.66 estimates
    (c, c', F_c) and the position loop subtracts F^_c, which gives the PD of
    Eq 4.45 integral action against wind, gusts and drag. Gains by the
    bandwidth parameterisation p = (3 w, 3 w^2, w^3) (a triple pole at
    -w), kept below the attitude loops' bandwidth.
    """
    # [rad/s] observer bandwidth w (triple pole at -w).
    bandwidth: float = 2.5

    def __post_init__(self):
        _check_number("PositionEsoGains", "bandwidth", self.bandwidth,
                      hi=50.0)

    def eso_gains(self) -> tuple[float, float, float]:
        w = self.bandwidth
        return (3.0 * w, 3.0 * w * w, w ** 3)


@dataclass(frozen=True, kw_only=True)
class ImuAltitudeGains:
    """Accelerometer-aided altitude observer (beyond the thesis): replaces
    the landing ESO of Eq 4.76 on z when the IMU's acceleration is fed in
    (drake_quad.plants.imu).

    States (z^, w^, b^, F^): a third-order complementary filter

        z^' = w^ + l1 e,  w^' = a_m - b^ + l2 e,  b^' = -l3 e,  e = z_m - z^

    (error polynomial s^3 + l1 s^2 + l2 s + l3, triple pole at
    -``bandwidth``: l = (3 w, 3 w^2, w^3); b^ the accelerometer bias), and
    the total disturbance measured rather than inferred:

        F^' = w_F (a_m - b^ - b0 U_last - F^)

    a first-order low-pass at ``disturbance_bandwidth`` of the measured
    acceleration minus the thrust acceleration commanded over the same
    interval. The PD of Eq 4.83 keeps Table 6.4's k1, k2.
    """
    # [rad/s] complementary-filter bandwidth (triple pole): how fast the
    # altitude estimate follows the 0.14 m-noise measurement.
    bandwidth: float = 1.5
    # [rad/s] low-pass on the measured total disturbance.
    disturbance_bandwidth: float = 20.0

    def __post_init__(self):
        _check_number("ImuAltitudeGains", "bandwidth", self.bandwidth,
                      hi=50.0)
        _check_number("ImuAltitudeGains", "disturbance_bandwidth",
                      self.disturbance_bandwidth, hi=200.0)

    def filter_gains(self) -> tuple[float, float, float]:
        w = self.bandwidth
        return (3.0 * w, 3.0 * w * w, w ** 3)


# Landing-controller variants by name (mission and campaign scenarios'
# ``landing_controller``): (AdrcGains, PositionEsoGains or None).
# - "thesis": Table 6.3 as printed, x/y by the PD of Eq 4.45. Its roll PD
#   (k1 = 100, k2 = 80.5) puts a closed-loop pole at -1.27 rad/s, so the
#   vehicle answers a lateral gust in y only after ~1 s, and the PD position
#   loop leaves an offset F/k1 (0.13 m for a 0.5 m/s^2 gust).
# - "gust_rejecting": roll and pitch PD critically damped at 10 rad/s
#   (s^2 + 20 s + 100, like Table 6.3's k1 = 100), position ESOs at 8 rad/s.
#   Light Dryden landings: 39.7 % -> 100 % inside the zone of reach
#   (see README, campaigns).
# - "imu_aided": "gust_rejecting" with the altitude observed by
#   ImuAltitudeGains from the accelerometer and the 0.14 m-noise altitude
#   (b0 without G: the accelerometer measures the ground effect's thrust),
#   and the position loop of Eq 4.45 critically damped at 5 rad/s
#   (s^2 + 10 s + 25, half the attitude loops' 10 rad/s). Table 6.3's
#   k1 = 3.9, k2 = 7.3 put a pole at -0.58 rad/s: a turbulent push is
#   taken back over seconds, and a 5 m descent ends where the gusts left
#   it. Light Dryden landings (mc_landing_dryden_light_imu_aided, 300
#   samples): landing error P95 0.101 -> 0.061 m, touchdown speed
#   unchanged; touchdown speed P95 0.44 -> 0.1 m/s against
#   "gust_rejecting" (README).
LANDING_CONTROLLERS = ("thesis", "gust_rejecting", "imu_aided")


@dataclass(frozen=True)
class LandingController:
    """A named landing controller's parts (see LANDING_CONTROLLERS)."""
    gains: AdrcGains
    position_eso: PositionEsoGains | None
    altitude_imu: ImuAltitudeGains | None


def landing_controller_gains(name: str) -> LandingController:
    """The parts of a named landing controller."""
    check_choice("landing_controller", name, LANDING_CONTROLLERS)
    if name == "thesis":
        return LandingController(AdrcGains(), None, None)
    attitude = dict(k1_phi=100.0, k2_phi=20.0, k1_theta=100.0,
                    k2_theta=20.0)
    eso = PositionEsoGains(bandwidth=8.0)
    if name == "gust_rejecting":
        return LandingController(AdrcGains(**attitude), eso, None)
    position = dict(k1_x=25.0, k2_x=10.0, k1_y=25.0, k2_y=10.0)
    return LandingController(AdrcGains(**attitude, **position), eso,
                             ImuAltitudeGains())  # imu_aided


@dataclass(frozen=True, kw_only=True)
class ArmPdGains:
    """Prismatic-arm PD gains, Table 6.5 (Eq 4.100)."""
    # [N/m] Table 6.5 row 3: proportional gain k_p.
    kp: float = 1.3
    # [N s/m] Table 6.5 row 4: derivative gain k_D.
    kd: float = 1.1

    def __post_init__(self):
        _check_all_positive(self)


def backstepping_channel_poles(pa: float, pb: float) -> np.ndarray:
    """Design poles of one backstepping channel: roots of
    s^2 + (pa + pb) s + (pa pb + 1) (error dynamics of Eq 4.24/4.38)."""
    return np.roots([1.0, pa + pb, pa * pb + 1.0])
