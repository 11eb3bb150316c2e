"""The ADRC law, Section 4.3, z-up (docs/control_derivation.md).

The law (Eq 4.67 with the PD of Eq 4.83) is

    v_c = c_r'' + k1 (c_r - c^) + k2 (c_r' - c^') - F^,   U_c = v_c / b0_c

with (c^, c^', F^) the ESO's estimates (drake_quad.control.eso) and
b0 = l/Ixx (roll), l/Iyy (pitch), 1/Izz (yaw), cos(phi)cos(theta)/m
(altitude; times G(z^) when landing, Section 4.3.3, with z^ the ESO's
altitude estimate: G of the raw measurement would turn sigma_z = 0.14 m of
noise into thrust noise of up to a factor 2 near the ground). x and y go
through the position loop of Eq 4.44-4.45; with position ESOs their PD
(on the measurement, Eq 4.45) subtracts F^_x, F^_y.

Also here: Eq 4.63's true total disturbance (:func:`true_total_disturbance`,
the one definition), and the nominal horizontal thrust accelerations the
position ESOs are driven by. The controller running the law is
:class:`drake_quad.control.adrc.AdrcController`.
"""

from __future__ import annotations

import numpy as np

from drake_quad.control.eso import EsoLayout
from drake_quad.control.gains import AdrcGains, LandingAdrcGains
from drake_quad.control.model import ControllerModel
from drake_quad.control.position_loop import position_loop
from drake_quad.plants import scalar_math as sm
from drake_quad.plants.quadrotor import (
    PlantConfig, ground_effect, quadrotor_dynamics)

# Index of the channel in the reference vector (value; rate +1, acc +2).
_REF = {"phi": 0, "theta": 3, "psi": 6, "z": 9}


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


def applied_virtual_controls(x, U_applied, eso, layout: EsoLayout,
                             model: ControllerModel, *, landing: bool):
    """The ESO's input b0 U (and the nominal thrust accelerations of x, y
    with position ESOs) of the U the plant really receives, b0 at the
    measured state x and (``landing``, unless the altitude is IMU-aided)
    G at the ESO's altitude estimate."""
    Ua = U_applied
    b0 = input_gains(x, model, landing=(
        landing and not layout.imu_altitude),
        altitude=eso[layout.value("z")])
    out = [b0[0] * Ua[1], b0[1] * Ua[2], b0[2] * Ua[3],
           b0[3] * Ua[0]]
    if layout.position:
        out.extend(horizontal_thrust_acceleration(x, Ua[0],
                                                  model))
    return out


__all__ = ["adrc_law", "applied_virtual_controls",
           "horizontal_thrust_acceleration", "input_gains",
           "true_total_disturbance"]
