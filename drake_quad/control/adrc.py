"""Active disturbance rejection control, Section 4.3, z-up (docs/control_derivation.md).

One extended state observer (ESO) per actuated channel c in (phi, theta,
psi, z), told nothing of the disturbances: it sees the measured channel
value y_c and the virtual control v_c = b0_c U_c it commanded, and
estimates (c, c', F_c) with F_c the total disturbance of

    c'' = F_c + b0_c U_c                                     (Eq 4.63-4.65)

- linear ESO (Eq 4.66), states (c^, c^', F^):
      c^'  = c^' + p1 (y - c^);  c^'' = F^ + p2 (y - c^) + v;  F^' = p3 (y - c^)
- noise-modified ESO (Eq 4.75/4.76; Eq 4.81's last row is a typo), with the
  integrated measurement x0 = int y as the fictitious state. Only the
  difference eps0 = x0 - x0^ enters, so the realisation keeps eps0:
      eps0' = y - c^ - p1 eps0;  c^' = c^' + p2 eps0;
      c^'' = F^ + p3 eps0 + v;   F^' = p4 eps0

The law (Eq 4.67 with the PD of Eq 4.83) is

    v_c = c_r'' + k1 (c_r - c^) + k2 (c_r' - c^') - F^,   U_c = v_c / b0_c

with b0 = l/Ixx (roll), l/Iyy (pitch), 1/Izz (yaw), cos(phi)cos(theta)/m
(altitude; times G(z^) when landing, Section 4.3.3, with z^ the ESO's
altitude estimate: G of the raw measurement would turn sigma_z = 0.14 m of
noise into thrust noise of up to a factor 2 near the ground). x and y go
through the position loop of Eq 4.44-4.45.

Optionally (``altitude_imu``, beyond the thesis) the altitude is observed
with the IMU's accelerometer (drake_quad.plants.imu): a third-order
complementary filter on (z^, z^', accelerometer bias) from the 0.14 m-noise
altitude and the measured acceleration a_m, and the total disturbance
measured as a low-passed a_m - b^ - b0 U (gains.ImuAltitudeGains). b0 then
leaves G out: the accelerometer measures the ground effect's extra thrust,
and G of a 0.14 m-noise altitude would put that noise back into the thrust.

Optionally (``position_eso``, beyond the thesis) x and y get ESOs of their
own: x'' = F_x + a_x with a_x = (U1/m)(cos phi sin theta cos psi + sin phi
sin psi) the nominal thrust acceleration at the measured attitude (Eq 4.2),
likewise y; the position loop (its PD on the measurement as Eq 4.45)
subtracts F^_x, so wind, gusts and drag are rejected instead of leaving a
PD offset F/k1.
"""

from __future__ import annotations


from dataclasses import dataclass

import numpy as np
import scipy.linalg
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector_, LeafSystem_, ValueProducer
from pydrake.systems.primitives import LinearSystem
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.control.gains import (
    AdrcGains, ImuAltitudeGains, LandingAdrcGains, PositionEsoGains,
    check_hurwitz, check_period)
from drake_quad.control.model import ControllerModel
from drake_quad.control.position_loop import position_loop
from drake_quad.control.reference import (
    ACTUATED, REFERENCE_SIZE, STATE_INDEX)
from drake_quad.plants import scalar_math as sm
from drake_quad.plants.quadrotor import (
    PlantConfig, ground_effect, quadrotor_dynamics)

# Index of the channel in the reference vector (value; rate +1, acc +2).
_REF = {"phi": 0, "theta": 3, "psi": 6, "z": 9}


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

    def noise_modified(self, ch) -> bool:
        """True if ``ch`` runs the noise-modified ESO (Eq 4.76 / 4.81)."""
        return (ch == "z" and self.noise_modified_altitude) or (
            ch == "phi" and self.noise_modified_roll)

    def value(self, ch):
        """Index of c^ (the estimate of the channel value)."""
        s = self.start[ch]
        return s + 1 if self.noise_modified(ch) else s

    def rate(self, ch):
        return self.value(ch) + 1

    def disturbance(self, ch):
        if ch == "z" and self.imu_altitude:
            return self.start[ch] + 3
        return self.value(ch) + 2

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


def input_gains(x, model: ControllerModel, *, landing: bool, altitude=None):
    """b0 of (phi, theta, psi, z) at the (measured) state x (Section 4.3).

    ``altitude``: the height G(z) is evaluated at when landing (the ESO's
    estimate); None: the measured x[6]."""
    b_z = sm.cos(x[0]) * sm.cos(x[2]) / model.m
    if landing:
        # Section 4.3.3: b0 = G cos(phi)cos(theta)/m.
        z = x[6] if altitude is None else altitude
        b_z = b_z * ground_effect(z, model.rho, model.r, model.G_max)
    return [model.l / model.Ixx, model.l / model.Iyy, 1.0 / model.Izz, b_z]


def horizontal_thrust_acceleration(x, U1, model: ControllerModel):
    """(a_x, a_y): Eq 4.2's thrust terms of x'' and y'' (z-up) at the
    measured attitude, the input of the position ESOs."""
    sphi, cphi = sm.sin(x[0]), sm.cos(x[0])
    sth = sm.sin(x[2])
    spsi, cpsi = sm.sin(x[4]), sm.cos(x[4])
    a = U1 / model.m
    return (a * (cphi * sth * cpsi + sphi * spsi),
            a * (cphi * sth * spsi - sphi * cpsi))


def adrc_law(x, ref, eso, layout: EsoLayout, model: ControllerModel,
             gains: AdrcGains, *, landing: LandingAdrcGains | None,
             use_position_loop: bool, acceleration_feedforward: bool = True):
    """(U, v, attitude set-points) from the measured state x, the
    reference and the ESO state. Any scalar type."""
    ref = list(ref)
    b0 = input_gains(x, model,
                     landing=landing is not None and not layout.imu_altitude,
                     altitude=eso[layout.value("z")])
    ff = 1.0 if acceleration_feedforward else 0.0

    def v_of(ch, k1, k2, r, dr, ddr):
        c = eso[layout.value(ch)]
        dc = eso[layout.rate(ch)]
        F = eso[layout.disturbance(ch)]
        return ff * ddr + k1 * (r - c) + k2 * (dr - dc) - F  # Eq 4.67, 4.83

    k1z, k2z = ((landing.k1, landing.k2) if landing is not None
                else gains.pd_gains("z"))
    j = _REF["z"]
    v_z = v_of("z", k1z, k2z, ref[j], ref[j + 1], ref[j + 2])
    U1 = v_z / b0[3]
    if use_position_loop:
        # a_T = U1/m: the thrust acceleration the law produces (no G: x and
        # y feel the bare thrust, Eq 4.2).
        a_T = U1 / model.m
        if layout.position:
            # Position ESOs: the PD of Eq 4.45 stays on the measurement
            # and the estimated disturbance accelerations are subtracted.
            for ch, r in (("x", 14), ("y", 17)):
                ref[r] = ref[r] - eso[layout.disturbance(ch)]
        phi_r, th_r = position_loop(
            x, ref, a_T, kpx=gains.k1_x, kdx=gains.k2_x, kpy=gains.k1_y,
            kdy=gains.k2_y, max_tilt=gains.max_tilt)
        z0 = 0.0 * phi_r
        ref[0:6] = [phi_r, z0, z0, th_r, z0 * th_r, z0 * th_r]
    else:
        phi_r, th_r = ref[0], ref[3]
    v = []
    for ch in ("phi", "theta", "psi"):
        k1, k2 = gains.pd_gains(ch)
        j = _REF[ch]
        v.append(v_of(ch, k1, k2, ref[j], ref[j + 1], ref[j + 2]))
    v.append(v_z)
    U = [U1, v[0] / b0[0], v[1] / b0[1], v[2] / b0[2]]
    if layout.position:
        v.extend(horizontal_thrust_acceleration(x, U1, model))
    return U, v, (phi_r, th_r)


def estimated_state_and_disturbance(x, eso, layout: EsoLayout):
    """(estimated_state (12), total_disturbance (6)): ESO estimates for
    phi, theta, psi, z (and x, y with position ESOs); without them x and y
    pass the measurement through and their disturbance entries are zero."""
    est = list(x)
    dist = [0.0 * x[0]] * 6
    for k, ch in enumerate(layout.channels):
        i = STATE_INDEX[ch]
        est[i] = eso[layout.value(ch)]
        est[i + 1] = eso[layout.rate(ch)]
        dist[k] = eso[layout.disturbance(ch)]
    return est, dist


def true_total_disturbance(x, U, plant_config: PlantConfig, *,
                           model: ControllerModel | None = None,
                           landing: bool = False, U_command=None,
                           Omega_r=None, wind=None, payload=None,
                           f_ext=None) -> np.ndarray:
    """Eq 4.63's total disturbance F_c = c'' - b0_c u_c that the ESOs
    estimate, channels (phi, theta, psi, z, x, y), from the plant's own
    equations (quadrotor_dynamics) at the true state x. The one definition
    in the package (the closed-loop ``true_disturbance`` monitor logs it).

    - phi, theta, psi, z: c'' - b0_c u_c with b0 of :func:`input_gains`
      (``landing``: the altitude's b0 includes G(z)) and u = (U2, U3, U4,
      U1);
    - x, y: the position ESOs' disturbance x'' - a_x, y'' - a_y, with a the
      thrust's horizontal acceleration at the measured attitude
      (:func:`horizontal_thrust_acceleration`): what wind and drag add. A
      controller without position ESOs estimates none (its entries are 0).

    c'' comes from the U the rotors produce (``U``); b0 u and a from
    ``U_command`` (default ``U``): a saturated rotor's shortfall is part of
    the disturbance, as an ESO driven by the command sees it.
    ``model``: the ADRC's nominal model (default: from ``plant_config``).
    """
    model = (ControllerModel.from_plant_config(plant_config)
             if model is None else model)
    x = [float(v) for v in x]
    U = [float(v) for v in U]
    kwargs = {}
    if plant_config.model == "B":
        kwargs = dict(wind=wind, f_ext=f_ext, payload=(
            (1.0 if plant_config.payload_attached else 0.0)
            if payload is None else float(payload)))
    xdot = quadrotor_dynamics(
        x, U, plant_config.parameter_vector().tolist(),
        model_b=plant_config.model == "B",
        ground_contact=plant_config.ground_contact, Omega_r=Omega_r, **kwargs)
    Uc = U if U_command is None else [float(v) for v in U_command]
    b0 = input_gains(x, model, landing=landing)
    acc = [xdot[1], xdot[3], xdot[5], xdot[7]]
    u = [Uc[1], Uc[2], Uc[3], Uc[0]]
    ax, ay = horizontal_thrust_acceleration(x, Uc[0], model)
    return np.array([a - b * w for a, b, w in zip(acc, b0, u)]
                    + [xdot[9] - ax, xdot[11] - ay])


@TemplateSystem.define("AdrcController_")
def AdrcController_(T):

    class Impl(LeafSystem_[T]):
        """ADRC of Section 4.3 (ESO Eq 4.66 or 4.76, law Eq 4.67 + PD Eq
        4.83) on phi, theta, psi, z, with the position loop of Eq 4.44-4.45.

        .. pydrake_system::

            name: AdrcController
            input_ports:
            - state
            - reference
            - U_applied (optional)
            - acceleration (with altitude_imu)
            output_ports:
            - U_command
            - estimated_state
            - total_disturbance
            - attitude_setpoint

        - ``state`` (12): the *measured* state (noise allowed), thesis order.
          The ESO uses the phi, theta, psi, z entries; the position loop the
          measured x, x', y, y'; b0 the measured phi, theta (and z when
          landing).
        - ``reference`` (18): the contract's layout; with the position loop
          on, the phi/theta entries are replaced by Eq 4.44's set-points.
        - ``U_applied`` (4): the U the plant really receives (e.g. the
          mixer's achieved ``U``, or the output of a controller selector).
          The ESO is driven by b0 times it, so the estimates stay right
          while another controller flies or the rotors saturate (bumpless
          switching). Disconnected: the ESO uses this controller's own
          command. No direct feedthrough to ``U_command``.
        - ``acceleration`` (3) [m/s^2], only with ``altitude_imu``: the
          IMU's world-frame acceleration (plants.imu.Accelerometer); the
          z entry drives the IMU-aided altitude observer.
        - ``U_command`` (4): U1..U4.
        - ``estimated_state`` (12): ESO estimates of phi, phi', theta,
          theta', psi, psi', z, z'; x, x', y, y' passed through.
        - ``total_disturbance`` (6): F^ of (phi, theta, psi, z, x, y); the
          x and y entries are 0 without ``position_eso``.
        - ``attitude_setpoint`` (2) [rad]: (phi_r, theta_r) in use.

        ``landing``: LandingAdrcGains switches the altitude to the
        noise-modified ESO (Eq 4.76) with Table 6.4's gains and b0 = G(z)
        cos(phi)cos(theta)/m (Section 4.3.3, z the ESO's estimate).
        ``position_eso``: PositionEsoGains adds ESOs on x and y (module
        doc); the ``estimated_state`` then carries their x, x', y, y'.
        ``altitude_imu``: ImuAltitudeGains (needs ``landing``, whose k1, k2
        stay) observes the altitude from the 0.14 m-noise measurement and
        the ``acceleration`` input instead of Eq 4.76, b0 = cos(phi)
        cos(theta)/m without G (module doc).
        ``roll_eso``: NoiseModifiedEsoGains runs the roll channel on the
        noise-modified ESO of Eq 4.80/4.81 (Section 4.3.2).
        ``period`` None: continuous
        ESO, direct-feedthrough law. ``period`` > 0: the law is sampled and
        held and the ESO advanced by its exact ZOH discretisation (no
        direct feedthrough). The ESO starts at ``initial_state`` (default:
        at rest on the skids) with zero disturbance estimates; use
        :meth:`SetInitialEstimate` to change it in a context.
        """

        def _construct(self, *, plant_config: PlantConfig | None = None,
                       gains: AdrcGains | None = None,
                       landing: LandingAdrcGains | None = None,
                       position_eso: PositionEsoGains | None = None,
                       altitude_imu: ImuAltitudeGains | None = None,
                       roll_eso: NoiseModifiedEsoGains | None = None,
                       use_position_loop: bool = True,
                       period: float | None = 0.001,
                       acceleration_feedforward: bool = True,
                       initial_state=None, converter=None):
            LeafSystem_[T].__init__(self, converter)
            plant_config = PlantConfig() if plant_config is None \
                else plant_config
            gains = AdrcGains() if gains is None else gains
            if not isinstance(gains, AdrcGains):
                raise ValueError(f"gains must be AdrcGains, got "
                                 f"{type(gains).__name__}")
            if landing is not None and not isinstance(landing,
                                                      LandingAdrcGains):
                raise ValueError(f"landing must be LandingAdrcGains or None, "
                                 f"got {type(landing).__name__}")
            if position_eso is not None and not isinstance(
                    position_eso, PositionEsoGains):
                raise ValueError(
                    f"position_eso must be PositionEsoGains or None, got "
                    f"{type(position_eso).__name__}")
            if altitude_imu is not None and not isinstance(
                    altitude_imu, ImuAltitudeGains):
                raise ValueError(
                    f"altitude_imu must be ImuAltitudeGains or None, got "
                    f"{type(altitude_imu).__name__}")
            if roll_eso is not None and not isinstance(
                    roll_eso, NoiseModifiedEsoGains):
                raise ValueError(
                    f"roll_eso must be NoiseModifiedEsoGains or None, got "
                    f"{type(roll_eso).__name__}")
            if altitude_imu is not None and landing is None:
                raise ValueError("altitude_imu needs landing "
                                 "(LandingAdrcGains: its k1, k2 stay)")
            if position_eso is not None and not use_position_loop:
                raise ValueError("position_eso needs use_position_loop=True")
            check_period(period)
            if initial_state is None:
                initial_state = np.zeros(12)
                initial_state[6] = plant_config.quad.skid_height
            initial_state = np.asarray(initial_state, dtype=float)
            if initial_state.shape != (12,) or not np.all(
                    np.isfinite(initial_state)):
                raise ValueError(
                    "initial_state must be 12 finite numbers (thesis order)")
            self._kwargs = dict(
                plant_config=plant_config, gains=gains, landing=landing,
                position_eso=position_eso, altitude_imu=altitude_imu,
                roll_eso=roll_eso,
                use_position_loop=use_position_loop, period=period,
                acceleration_feedforward=acceleration_feedforward,
                initial_state=initial_state)
            self.plant_config, self.gains, self.landing = (
                plant_config, gains, landing)
            self.model = ControllerModel.from_plant_config(plant_config)
            self.use_position_loop = bool(use_position_loop)
            self.acceleration_feedforward = bool(acceleration_feedforward)
            self.period = period
            self.position_eso = position_eso
            self.altitude_imu = altitude_imu
            A, By, Bv, self.layout = eso_matrices(gains, landing,
                                                  position_eso, altitude_imu,
                                                  roll_eso)
            self._A, self._By, self._Bv = A, By, Bv
            self._ABB = np.hstack([A, By, Bv])
            n = self.layout.size
            eso0 = self.initial_eso_state(initial_state)
            self._state = self.DeclareVectorInputPort("state", 12)
            self._ref = self.DeclareVectorInputPort("reference",
                                                    REFERENCE_SIZE)
            self._U_applied = self.DeclareVectorInputPort("U_applied", 4)
            self._accel = (self.DeclareVectorInputPort("acceleration", 3)
                           if altitude_imu is not None else None)
            if period is None:
                self._eso_index = self.DeclareContinuousState(
                    BasicVector_[T](eso0), 0, 0, n)
                # The law (U, v, set-points), evaluated once per (state,
                # reference, ESO) and shared by U_command, attitude_setpoint
                # and the ESO derivatives.
                self._law_cache = self.DeclareCacheEntry(
                    description="adrc law",
                    value_producer=ValueProducer(
                        allocate=AbstractValue.Make(()).Clone,
                        calc=self._calc_law_cache),
                    prerequisites_of_calc={
                        self._state.ticket(), self._ref.ticket(),
                        self.xc_ticket()})
                if altitude_imu is not None:
                    raise ValueError("altitude_imu needs a sampled "
                                     "controller (period > 0): the IMU "
                                     "reports per tick")
                self.DeclareVectorOutputPort(
                    "U_command", 4, self._calc_U,
                    prerequisites_of_calc={self._law_cache.ticket()})
                eso_ticket = self.all_state_ticket()
                self.DeclareVectorOutputPort(
                    "estimated_state", 12, self._calc_est,
                    prerequisites_of_calc={eso_ticket,
                                           self._state.ticket()})
                self.DeclareVectorOutputPort(
                    "total_disturbance", 6, self._calc_dist,
                    prerequisites_of_calc={eso_ticket})
                self.DeclareVectorOutputPort(
                    "attitude_setpoint", 2, self._calc_att,
                    prerequisites_of_calc={self._law_cache.ticket()})
            else:
                self._Ad, self._Bd = discretize_eso(A, By, Bv, period)
                # Discrete state: ESO (n), held U (4), held set-points (2).
                x0 = np.concatenate([eso0, [self.model.m * self.model.g,
                                            0.0, 0.0, 0.0, 0.0, 0.0]])
                self._eso_index = self.DeclareDiscreteState(
                    BasicVector_[T](x0))
                self.DeclarePeriodicDiscreteUpdateEvent(
                    period_sec=period, offset_sec=0.0, update=self._update)
                ticket = {self.discrete_state_ticket(self._eso_index)}
                self.DeclareVectorOutputPort(
                    "U_command", 4,
                    lambda c, o: o.SetFromVector(self._vec(c)[n:n + 4]),
                    prerequisites_of_calc=ticket)
                self.DeclareVectorOutputPort(
                    "estimated_state", 12, self._calc_est,
                    prerequisites_of_calc=ticket | {self._state.ticket()})
                self.DeclareVectorOutputPort(
                    "total_disturbance", 6, self._calc_dist,
                    prerequisites_of_calc=ticket)
                self.DeclareVectorOutputPort(
                    "attitude_setpoint", 2,
                    lambda c, o: o.SetFromVector(self._vec(c)[n + 4:n + 6]),
                    prerequisites_of_calc=ticket)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, **other._kwargs, converter=converter)

        def initial_eso_state(self, state, total_disturbance=None):
            """ESO state vector estimating ``state`` (12) and
            ``total_disturbance`` (4 or 6, default zero)."""
            eso = np.zeros(self.layout.size)
            for k, ch in enumerate(self.layout.channels):
                i = STATE_INDEX[ch]
                eso[self.layout.value(ch)] = state[i]
                eso[self.layout.rate(ch)] = state[i + 1]
                if total_disturbance is not None and k < len(
                        total_disturbance):
                    eso[self.layout.disturbance(ch)] = total_disturbance[k]
            return eso

        def SetInitialEstimate(self, root_context, state,
                               total_disturbance=None):
            """Sets the ESO (in the diagram's ``root_context``, or this
            system's own context when it is the root) to estimate
            ``state`` (12) and ``total_disturbance`` (4, default zero)."""
            context = self.GetMyMutableContextFromRoot(root_context)
            eso = self.initial_eso_state(np.asarray(state, float),
                                         total_disturbance)
            if self.period is None:
                context.SetContinuousState(eso)
            else:
                v = context.get_discrete_state(0).CopyToVector()
                v[:eso.size] = eso
                context.SetDiscreteState(0, v)

        # -- helpers ---------------------------------------------------
        def _vec(self, context):
            if self.period is None:
                v = context.get_continuous_state_vector()
            else:
                v = context.get_discrete_state(0)
            return v.value() if T is float else v.CopyToVector()

        def _inputs(self, context):
            if T is float:
                return (self._state.Eval(context).tolist(),
                        self._ref.Eval(context).tolist())
            return self._state.Eval(context), self._ref.Eval(context)

        def _law(self, context, eso):
            x, ref = self._inputs(context)
            return x, adrc_law(
                x, ref, eso, self.layout, self.model, self.gains,
                landing=self.landing,
                use_position_loop=self.use_position_loop,
                acceleration_feedforward=self.acceleration_feedforward)

        def _y(self, x, context=None, v_last=None):
            """The ESO's measurement vector (EsoLayout.measurement_size);
            with the IMU also (a_m, a_m - v_last), v_last = b0 U1 of the
            interval the accelerometer has just averaged over."""
            y = ([x[0], x[2], x[4], x[6], x[8], x[10]]
                 if self.layout.position else [x[0], x[2], x[4], x[6]])
            if self.layout.imu_altitude:
                a_m = self._accel.Eval(context)[2]
                y.extend([a_m, a_m - v_last])
            return y

        def _v_driving_eso(self, context, x, v, eso):
            """The ESO's input b0 U: of the U really applied when the
            ``U_applied`` port is connected (another controller flying, a
            saturated mixer), else of this controller's own command."""
            if not self._U_applied.HasValue(context):
                return v
            Ua = self._U_applied.Eval(context)
            b0 = input_gains(x, self.model, landing=(
                self.landing is not None and not self.layout.imu_altitude),
                altitude=eso[self.layout.value("z")])
            out = [b0[0] * Ua[1], b0[1] * Ua[2], b0[2] * Ua[3],
                   b0[3] * Ua[0]]
            if self.layout.position:
                out.extend(horizontal_thrust_acceleration(x, Ua[0],
                                                          self.model))
            return out

        # -- continuous ------------------------------------------------
        def _calc_law_cache(self, context, value):
            eso = self._vec(context)
            x, law = self._law(context,
                               eso.tolist() if T is float else eso)
            value.set_value((x, law))

        def DoCalcTimeDerivatives(self, context, derivatives):
            if self.period is not None:
                return  # discrete: no continuous state
            x, (U, v, _) = self._law_cache.Eval(context)
            eso = self._vec(context)
            v = self._v_driving_eso(context, x, v, eso)
            if T is float:
                # One product with [A | B_y | B_v] (the same matrices).
                xdot = self._ABB @ np.concatenate((eso, self._y(x), v))
                derivatives.SetFromVector(xdot)
                return
            with np.errstate(invalid="ignore"):  # object arrays
                    xdot = (self._A.dot(eso)
                            + self._By.dot(np.array(self._y(x)))
                            + self._Bv.dot(np.array(v)))
            derivatives.get_mutable_vector().SetFromVector(xdot)

        def _calc_U(self, context, output):
            output.SetFromVector(self._law_cache.Eval(context)[1][0])

        def _calc_att(self, context, output):
            output.SetFromVector(list(self._law_cache.Eval(context)[1][2]))

        def _calc_est(self, context, output):
            x = self._state.Eval(context)
            eso = self._vec(context)
            est, _ = estimated_state_and_disturbance(x, eso, self.layout)
            output.SetFromVector(est)

        def _calc_dist(self, context, output):
            eso = self._vec(context)
            x0 = eso[0] * 0.0
            _, dist = estimated_state_and_disturbance([x0] * 12, eso,
                                                      self.layout)
            output.SetFromVector(dist)

        # -- discrete --------------------------------------------------
        def _update(self, context, discrete_state):
            n = self.layout.size
            vec = self._vec(context)
            eso = vec[:n]
            x, (U, v, att) = self._law(
                context, eso.tolist() if T is float else eso)
            v_last = None
            if self.layout.imu_altitude:
                # b0 U1 of the held command (the interval the IMU averaged).
                U_last = vec[n]
                if self._U_applied.HasValue(context):
                    U_last = self._U_applied.Eval(context)[0]
                v_last = input_gains(x, self.model, landing=False)[3] * U_last
            v = self._v_driving_eso(context, x, v, eso)
            yv = np.array(self._y(x, context, v_last) + list(v))
            with np.errstate(invalid="ignore"):  # object arrays (non-float T)
                eso_next = self._Ad.dot(eso) + self._Bd.dot(yv)
            discrete_state.get_mutable_vector(0).SetFromVector(
                np.concatenate([eso_next, np.array(list(U) + list(att))]))

    return Impl


AdrcController = AdrcController_[None]
