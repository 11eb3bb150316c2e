"""Plant A (Eq 4.1) and Plant B (Eq 4.2), z-up, from one implementation.

The dynamics are one function, :func:`quadrotor_dynamics`, written on lists of
scalars so the same code runs on float, AutoDiffXd and symbolic Expression;
:class:`QuadrotorPlant` is the Drake TemplateSystem around it.

z-up re-derivation (the thesis writes "z points down" but treats x7 as the
height above ground; the project's fixed convention): thrust acts along body +z,
R_WB = Rz(psi) Ry(theta) Rx(phi), so Eq 3.16 becomes

    z'' = (G U1 / m) cos(phi) cos(theta) - g
    x'' = (U1 / m) (cos phi sin theta cos psi + sin phi sin psi)
    y'' = (U1 / m) (cos phi sin theta sin psi - sin phi cos psi)

The rotational rows are Eq 3.12 (the gyroscopic signs follow from the cross
product of Eq 3.10: phi'' gets -a2 theta' Omega_r, theta'' gets +a4 phi'
Omega_r; Eq 3.11's theta'' sign is the inconsistent one). The frame change
z-down -> z-up flips x and z of the body frame together with y, which leaves
the Euler equations' form unchanged.

Plant B adds to Plant A (Eq 4.2): drag on every velocity (Eq 3.18, 3.20,
k = 0.3729 per unit mass/inertia, i.e. [1/s]), ground effect G on the thrust
(Eq 3.24/3.25, capped), wind on every velocity channel (Eq 3.26, as an
acceleration), the mass properties of the quadrotor-manipulator with or
without the capsule, and the CoM-offset coupling of Eq 4.4 (re-derived, see
:func:`quadrotor_dynamics`). Both plants rest on the ground on their skids.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector_, LeafSystem_, NumericParameterIndex, SystemScalarConverter,
    ValueProducer)
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.plants import scalar_math as sm
# Re-exported: the ground-effect laws' home is plants/ground_effect_laws.py.
from drake_quad.plants.ground_effect_laws import (  # noqa: F401
    GROUND_EFFECT_LAWS, GroundEffectLaw, ground_effect)
# Re-exported: the configuration's home is plants/plant_config.py.
from drake_quad.plants.plant_config import (  # noqa: F401
    P, GroundParams, PlantConfig)

from drake_quad.plants.state import STATE_NAMES  # noqa: E402
from drake_quad.plants.width import (  # noqa: E402
    FROZEN_PORT, check_width, frozen_indices, rows)
# Wind enters the six velocity rows of Eq 4.2, in state order.
WIND_NAMES = ("w_phi", "w_theta", "w_psi", "w_z", "w_x", "w_y")

# [-] normal load (in weights) beyond which the skids' friction and levelling
# terms stop growing (see quadrotor_dynamics).
LOAD_CAP = 2.0


def rotor_relative_speed_from_U(U, kf, km, w_max):
    """Omega_r = -W1 + W2 - W3 + W4 (Eq 3.2) from U by Eq 3.8, each rotor
    saturated to [0, w_max]. Used when the `Omega_r` port is disconnected."""
    U1, U2, U3, U4 = U
    a, b, c = U1 / (4.0 * kf), 1.0 / (2.0 * kf), U4 / (4.0 * km)
    sq = (a + b * U3 + c, a - b * U2 - c, a - b * U3 + c, a + b * U2 - c)
    w2max = w_max * w_max
    if isinstance(U1, float) and isinstance(U4, float):
        # Plain-float path (the simulation's hot loop).
        w = [0.0 if s <= 0.0 else (w_max if s >= w2max else math.sqrt(s))
             for s in sq]
        return -w[0] + w[1] - w[2] + w[3]
    if isinstance(U1, np.ndarray) and U1.dtype.kind == "f":
        # (n,) rows of a batch: the float path's values, per sample.
        w = [np.where(s <= 0.0, 0.0, np.where(
            s >= w2max, w_max, np.sqrt(np.maximum(s, 0.0)))) for s in sq]
        return -w[0] + w[1] - w[2] + w[3]
    w = []
    for s in sq:
        s = sm.relu(s)
        s = w2max - sm.relu(w2max - s)  # min(s, w_max^2)
        # sqrt with a derivative-safe zero: sqrt(s + tiny).
        w.append(sm.sqrt(s + 1e-12))
    return -w[0] + w[1] - w[2] + w[3]


def quadrotor_dynamics(x, U, p, *, model_b: bool, ground_contact: bool,
                       Omega_r=None, wind=None, payload=None, f_ext=None):
    """Time derivatives of the 12 states (thesis order), any scalar type.

    Args:
      x: 12 states; U: [U1..U4]; p: the numeric parameter vector (see ``P``).
      Omega_r: relative rotor speed [rad/s] (None: from U by Eq 3.8).
      wind: 6 accelerations on the velocity rows (Plant B; None: zero).
      payload: 1 = capsule attached, 0 = detached (Plant B).
      f_ext: external force on the vehicle, world frame [N] (Plant B; the
        ground coupling of Eq 6.1 enters here).

    Plant B's CoM coupling (Eq 4.4 / 3.32, re-derived z-up): the state is
    the body origin's, the CoM hangs z_G below it. The thrust acts along
    body z through the origin, i.e. on the line through the CoM, so about
    the CoM it has no moment: the rotational rows are Eq 3.12 about the CoM
    (with J-bar) and carry no translational coupling. The origin's
    acceleration is the CoM's minus the CoM offset's rotation
    (a_o = a_c - R (alpha x r_c + w x (w x r_c))), which for small angles is
    exactly the translational part of Eq 4.4. Its rotational part
    (U_phi = -m z_G (y'' + x' psi') etc.) takes moments about the origin
    but omits the gravity and vertical-acceleration moment of the offset
    CoM (m z_G (g + z'') sin phi); kept as printed, it gives the hovering
    vehicle a spurious unstable mode sqrt(m g z_G / (I - m z_G^2)) =
    6.2 rad/s. The accelerations stay coupled (x'' needs theta''), and the
    coupling is solved exactly at every evaluation (it is triangular once
    the moments are taken about the CoM).
    """
    phi, dphi, th, dth, psi, dpsi, z, dz, px, dx, py, dy = x
    U1, U2, U3, U4 = U
    (g, l, Jr, kt, kr, rho, r, G_max, skid, kf, km, w_max,
     mA, IxxA, IyyA, IzzA,
     m0, zG0, Ixx0, Iyy0, Izz0, m1, zG1, Ixx1, Iyy1, Izz1,
     w_g, w_t, c_lat, mu_g, v_s) = p
    if Omega_r is None:
        Omega_r = rotor_relative_speed_from_U(U, kf, km, w_max)
    if model_b:
        s = 1.0 if payload is None else payload
        m = m0 + s * (m1 - m0)
        zG = zG0 + s * (zG1 - zG0)
        Ixx = Ixx0 + s * (Ixx1 - Ixx0)
        Iyy = Iyy0 + s * (Iyy1 - Iyy0)
        Izz = Izz0 + s * (Izz1 - Izz0)
    else:
        m, Ixx, Iyy, Izz = mA, IxxA, IyyA, IzzA
    sphi, cphi = sm.sin(phi), sm.cos(phi)
    sth, cth = sm.sin(th), sm.cos(th)
    spsi, cpsi = sm.sin(psi), sm.cos(psi)

    # Eq 3.12 (a1..a8 with the plant's inertia).
    a_phi = (l / Ixx) * U2 - (Jr / Ixx) * dth * Omega_r \
        + ((Iyy - Izz) / Ixx) * dth * dpsi
    a_th = (l / Iyy) * U3 + (Jr / Iyy) * dphi * Omega_r \
        + ((Izz - Ixx) / Iyy) * dphi * dpsi
    a_psi = (1.0 / Izz) * U4 + ((Ixx - Iyy) / Izz) * dphi * dth
    # Eq 3.16 written z-up.
    thrust_over_m = U1 / m
    a_x = thrust_over_m * (cphi * sth * cpsi + sphi * spsi)
    a_y = thrust_over_m * (cphi * sth * spsi - sphi * cpsi)
    if model_b:
        # Eq 3.24/3.25: ground effect on the altitude thrust, z_r = z.
        G = ground_effect(z, rho, r, G_max)
        a_z = G * thrust_over_m * cphi * cth - g
        # Eq 3.18/3.20: drag on every velocity.
        a_phi = a_phi - kr * dphi
        a_th = a_th - kr * dth
        a_psi = a_psi - kr * dpsi
        a_z = a_z - kt * dz
        a_x = a_x - kt * dx
        a_y = a_y - kt * dy
        if wind is not None:  # Eq 3.26 / 4.3, one acceleration per row.
            a_phi, a_th, a_psi = a_phi + wind[0], a_th + wind[1], a_psi + wind[2]
            a_z, a_x, a_y = a_z + wind[3], a_x + wind[4], a_y + wind[5]
        if f_ext is not None:
            a_x = a_x + f_ext[0] / m
            a_y = a_y + f_ext[1] / m
            a_z = a_z + f_ext[2] / m
    else:
        a_z = thrust_over_m * cphi * cth - g

    if ground_contact:
        # Skid contact: penetration of the skids below z = 0.
        pen = skid - z
        normal = sm.where_positive(
            pen, sm.relu(m * w_g * w_g * pen - 2.0 * m * w_g * dz), 0.0 * pen)
        load = normal / (m * g)  # 1 when resting with the full weight
        a_z = a_z + normal / m
        # Friction and the skids' levelling moment follow the load, capped
        # at twice the weight: a hard touchdown's impulse would otherwise
        # make these terms stiff enough (rate ~ load x 60 /s) to destabilise
        # a 10 ms explicit step.
        load = load - sm.relu(load - LOAD_CAP)
        # Viscous skid friction plus regularised Coulomb friction, both
        # along the horizontal velocity (isotropic skids).
        coulomb = mu_g * g * load / sm.sqrt(dx * dx + dy * dy + v_s * v_s)
        a_x = a_x - load * c_lat * dx - coulomb * dx
        a_y = a_y - load * c_lat * dy - coulomb * dy
        a_phi = a_phi - load * (w_t * w_t * phi + 2.0 * w_t * dphi)
        a_th = a_th - load * (w_t * w_t * th + 2.0 * w_t * dth)
        a_psi = a_psi - load * 2.0 * w_t * dpsi

    if model_b:
        # Eq 4.4 / 3.32, re-derived: the state tracks the body origin o, the
        # CoM c hangs z_G below it (r_c = [0, 0, -z_G] in the body frame).
        # The a_* above are the CoM's accelerations and the rotations about
        # the CoM. The origin's acceleration follows exactly:
        #   a_o = a_c - R_WB (alpha x r_c + w x (w x r_c)),
        # with w ~ (phi', theta', psi') and alpha ~ their rates (the
        # thesis's small-angle rates, Section 3.2). Small angles give Eq 4.4's
        # translational rows: x'' += z_G (theta'' + phi' psi'),
        # y'' -= z_G (phi'' - theta' psi'), z'' -= z_G (phi'^2 + theta'^2).
        v0 = -zG * (a_th + dphi * dpsi)
        v1 = zG * (a_phi - dth * dpsi)
        v2 = zG * (dphi * dphi + dth * dth)
        # R_WB = Rz(psi) Ry(theta) Rx(phi).
        ddx = a_x - (cpsi * cth * v0
                     + (cpsi * sth * sphi - spsi * cphi) * v1
                     + (cpsi * sth * cphi + spsi * sphi) * v2)
        ddy = a_y - (spsi * cth * v0
                     + (spsi * sth * sphi + cpsi * cphi) * v1
                     + (spsi * sth * cphi - cpsi * sphi) * v2)
        a_z = a_z - (-sth * v0 + cth * sphi * v1 + cth * cphi * v2)
    else:
        ddx, ddy = a_x, a_y
    ddth, ddphi = a_th, a_phi
    return [dphi, ddphi, dth, ddth, dpsi, a_psi, dz, a_z, dx, ddx, dy, ddy]


def _param_rows(p: np.ndarray) -> list:
    """Rows of the (31, n) parameter array: a float where every sample has
    the same value (numpy then broadcasts a scalar), else the (n,) row."""
    return [float(r[0]) if np.all(r == r[0]) else r.copy() for r in p]


@TemplateSystem.define("QuadrotorPlant_")
def QuadrotorPlant_(T):

    class Impl(LeafSystem_[T]):
        """Plant A (Eq 4.1) or Plant B (Eq 4.2) of the thesis, z-up.

        .. pydrake_system::

            name: QuadrotorPlant
            input_ports:
            - U
            - Omega_r (optional)
            - wind (optional, Plant B)
            - payload_attached (optional, Plant B)
            - external_force (optional, Plant B)
            - frozen (optional)
            output_ports:
            - state

        - ``U`` [N, N, N, N m]: U1..U4 of Eq 3.7.
        - ``Omega_r`` [rad/s]: relative rotor speed -W1+W2-W3+W4 of the
          *achieved* rotor speeds (a :class:`RotorMixer` output).
          Disconnected: computed from U by Eq 3.8, saturated.
        - ``wind`` [rad/s^2 x3, m/s^2 x3]: accelerations on the velocity rows
          (phi, theta, psi, z, x, y), Eq 3.26. Disconnected: zero.
        - ``payload_attached`` [-]: 1 with the capsule (m-bar = 2.0 kg),
          0 without (1.8 kg). Disconnected: ``config.payload_attached``.
        - ``external_force`` [N]: a force on the vehicle in the world frame
          (e.g. the ground coupling of Eq 6.1). Disconnected: zero.
        - ``state``: the 12 states in thesis order (x1..x12).

        The numeric parameter vector (index ``plant.P[name]``) holds every
        constant, so Monte Carlo and optimisers can change it per context
        (:meth:`SetParameters`).

        Width ``n`` (drake_quad.plants.width): every port above carries n
        samples component-major (``U`` 4 n, ``Omega_r`` n, ``wind`` 6 n,
        ``payload_attached`` n, ``external_force`` 3 n, ``state`` 12 n;
        entry i of sample j at i n + j), the same
        :func:`quadrotor_dynamics` runs on (n,) rows, and the numeric
        parameter holds one parameter vector per sample ((31, n)
        component-major: ``P[name] * n + j``). ``frozen`` (n; > 0.5: that
        sample's derivatives are zero, it holds its state; disconnected:
        none frozen). A sample that diverges (inf, nan) stays in its own
        column. At n = 1 the system supports scalar
        conversion (AutoDiffXd, Expression); at n > 1 it is float only.
        """

        def _construct(self, config: PlantConfig | None = None, *,
                       n: int = 1, converter=None):
            n = check_width(n, "QuadrotorPlant")
            if n > 1:
                if T is not float:
                    raise ValueError(f"QuadrotorPlant: n = {n} is float "
                                     "only; scalar conversion needs n = 1")
                converter = SystemScalarConverter()  # float only
            LeafSystem_[T].__init__(self, converter)
            config = PlantConfig() if config is None else config
            if not isinstance(config, PlantConfig):
                raise ValueError(
                    f"QuadrotorPlant: config must be a PlantConfig, got "
                    f"{type(config).__name__}")
            self._config = config
            self.n = n
            self._model_b = config.model == "B"
            self._U = self.DeclareVectorInputPort("U", 4 * n)
            self._Omega_r = self.DeclareVectorInputPort("Omega_r", n)
            if self._model_b:
                self._wind = self.DeclareVectorInputPort("wind", 6 * n)
                self._payload = self.DeclareVectorInputPort(
                    "payload_attached", n)
                self._f_ext = self.DeclareVectorInputPort(
                    "external_force", 3 * n)
            self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
            p0 = config.parameter_vector()
            self._n_p = p0.size
            self.DeclareNumericParameter(BasicVector_[T](
                p0 if n == 1 else np.repeat(p0[:, None], n, axis=1).ravel()))
            if T is float:
                # The parameters as Python floats (n = 1) or rows (n > 1),
                # recomputed only when the context's parameters change.
                self._p_list = self.DeclareCacheEntry(
                    description="parameter list",
                    value_producer=ValueProducer(
                        allocate=AbstractValue.Make([]).Clone,
                        calc=self._calc_p_list),
                    prerequisites_of_calc={self.numeric_parameter_ticket(
                        NumericParameterIndex(0))})
                # What a sampled loop holds between ticks (U, Omega_r from
                # the mixer, payload and force from the capsules, the
                # frozen flags), read when one of these ports changes, not
                # at every stage; the wind (a function of time) is read
                # per stage.
                held = [self._U, self._Omega_r]
                if self._model_b:
                    held += [self._payload, self._f_ext]
                held.append(self._frozen)
                self._held_inputs = self.DeclareCacheEntry(
                    description="held inputs",
                    value_producer=ValueProducer(
                        allocate=AbstractValue.Make(()).Clone,
                        calc=self._calc_held_inputs),
                    prerequisites_of_calc={p.ticket() for p in held})
            x0 = np.zeros((12, n))
            x0[6] = config.quad.skid_height
            self._x_index = self.DeclareContinuousState(
                BasicVector_[T](x0.ravel()), 6 * n, 6 * n, 0)
            self.DeclareStateOutputPort("state", self._x_index)
            self._default_payload = 1.0 if config.payload_attached else 0.0

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._config, n=other.n,
                            converter=converter)

        def config(self) -> PlantConfig:
            return self._config

        def SetParameters(self, context, p) -> None:
            """Sets the numeric parameters in this plant's ``context``:
            ``p`` one parameter vector (31; at n > 1 every sample's) or,
            at n > 1, (31, n) one column per sample."""
            p = np.asarray(p, float)
            if p.shape == (self._n_p,) and self.n > 1:
                p = np.repeat(p[:, None], self.n, axis=1)
            if p.size != self._n_p * self.n:
                raise ValueError(
                    f"QuadrotorPlant.SetParameters: p has shape {p.shape}; "
                    f"allowed: ({self._n_p},) or ({self._n_p}, {self.n})")
            context.get_mutable_numeric_parameter(0).SetFromVector(p.ravel())

        def DoCalcTimeDerivatives(self, context, derivatives):
            if T is float:
                if self.n == 1:
                    self._calc_float(context, derivatives)
                else:
                    self._calc_rows(context, derivatives)
                return
            x = context.get_continuous_state_vector().CopyToVector()
            U = self._U.Eval(context)
            p = context.get_numeric_parameter(0).CopyToVector()
            Omega_r = None
            if self._Omega_r.HasValue(context):
                Omega_r = self._Omega_r.Eval(context)[0]
            kwargs = {}
            if self._model_b:
                if self._wind.HasValue(context):
                    kwargs["wind"] = self._wind.Eval(context)
                kwargs["payload"] = (
                    self._payload.Eval(context)[0]
                    if self._payload.HasValue(context)
                    else self._default_payload)
                if self._f_ext.HasValue(context):
                    kwargs["f_ext"] = self._f_ext.Eval(context)
            xdot = quadrotor_dynamics(
                x, U, p, model_b=self._model_b,
                ground_contact=self._config.ground_contact,
                Omega_r=Omega_r, **kwargs)
            derivatives.SetFromVector(xdot)

        def _calc_p_list(self, context, value):
            p = context.get_numeric_parameter(0).value()
            value.set_value(p.tolist() if self.n == 1 else _param_rows(
                p.reshape(self._n_p, self.n)))

        def _calc_held_inputs(self, context, value):
            """(U rows, Omega_r or None, payload, f_ext rows or None, the
            frozen samples' indices or None): floats at n = 1, (n,)
            arrays at n > 1."""
            # (Port.Eval returns a fresh array: the rows need no copy.)
            n = self.n
            U = rows(self._U.Eval(context), 4, n)
            Omega_r = payload = f_ext = None
            if self._Omega_r.HasValue(context):
                Omega_r = self._Omega_r.Eval(context)
                Omega_r = Omega_r[0].item() if n == 1 else Omega_r
            if self._model_b:
                payload = self._default_payload
                if self._payload.HasValue(context):
                    payload = self._payload.Eval(context)
                    payload = payload[0].item() if n == 1 else payload
                f_ext = (rows(self._f_ext.Eval(context), 3, n)
                         if self._f_ext.HasValue(context) else None)
            frozen = frozen_indices(self._frozen, context)
            value.set_value((U, Omega_r, payload, f_ext, frozen))

        def _calc_float(self, context, derivatives):
            # The simulation's hot path: plain Python floats throughout
            # (numpy scalars would make every operation several times
            # slower), the same quadrotor_dynamics as every scalar type.
            x = context.get_continuous_state_vector().value().tolist()
            U, Omega_r, payload, f_ext, frozen = self._held_inputs.Eval(
                context)
            if frozen is not None:
                derivatives.SetFromVector([0.0] * 12)
                return
            wind = (self._wind.Eval(context).tolist() if self._model_b
                    and self._wind.HasValue(context) else None)
            derivatives.SetFromVector(quadrotor_dynamics(
                x, U, self._p_list.Eval(context), model_b=self._model_b,
                ground_contact=self._config.ground_contact, Omega_r=Omega_r,
                wind=wind, payload=payload, f_ext=f_ext))

        def _calc_rows(self, context, derivatives):
            # n > 1: the same quadrotor_dynamics on (n,) rows.
            n = self.n
            x = rows(context.get_continuous_state_vector().value(), 12, n)
            U, Omega_r, payload, f_ext, frozen = self._held_inputs.Eval(
                context)
            wind = (rows(self._wind.Eval(context), 6, n) if self._model_b
                    and self._wind.HasValue(context) else None)
            with np.errstate(all="ignore"):  # a diverged sample stays its own
                xdot = np.array(quadrotor_dynamics(
                    x, U, self._p_list.Eval(context), model_b=self._model_b,
                    ground_contact=self._config.ground_contact,
                    Omega_r=Omega_r, wind=wind, payload=payload,
                    f_ext=f_ext))
            if frozen is not None:
                xdot[:, frozen] = 0.0
            derivatives.SetFromVector(xdot.ravel())

    return Impl


QuadrotorPlant = QuadrotorPlant_[None]  # float by default
QuadrotorPlant.P = P
QuadrotorPlant.STATE_NAMES = STATE_NAMES


def hover_state(altitude: float = 5.0, x: float = 0.0, y: float = 0.0,
                yaw: float = 0.0) -> np.ndarray:
    """A state at rest at the given position (thesis order)."""
    s = np.zeros(12)
    s[4], s[6], s[8], s[10] = yaw, altitude, x, y
    return s
