"""Backstepping control, Section 4.2, re-derived for z-up (docs/control_derivation.md).

Per channel c in (phi, theta, psi, z) with gains (pa, pb) of Table 6.2:

    e_a = c_r - c                       (Eq 4.12, 4.26)
    e_b = c' - c_r' - pa e_a            (Eq 4.16, 4.30)
    c''_design = c_r'' + pa e_a' + e_a - pb e_b

which gives V = (e_a^2 + e_b^2)/2 and V' = -pa e_a^2 - pb e_b^2 (Eq 4.18,
4.22). The input is then solved from the model so that the channel's
acceleration equals c''_design: Eq 4.24, 4.38-4.40 for Plant A, Eq 4.59-4.62
for Plant B with known disturbances (drag, G, z_G, m-bar, wind). The
position loop (Eq 4.44-4.45) turns the x/y errors into the roll/pitch
set-points.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector_, LeafSystem_, SystemScalarConverter, ValueProducer)
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.control.gains import BacksteppingGains, check_period
from drake_quad.control.model import ControllerModel
from drake_quad.control.position_loop import position_loop
from drake_quad.control.reference import REFERENCE_SIZE
from drake_quad.plants import scalar_math as sm
from drake_quad.plants.quadrotor import PlantConfig, ground_effect
from drake_quad.plants.width import check_width, flat, rows

# Sampled inputs of the discrete controller: state (12), reference (18),
# wind (6), Omega_r (1), payload flag (1).
_N_SAMPLED = 12 + REFERENCE_SIZE + 6 + 1 + 1

# (state index, reference index, gain names) of the four actuated channels.
_CHANNEL_ROWS = {"phi": (0, 0, ("p1", "p2")), "theta": (2, 3, ("p3", "p4")),
                 "psi": (4, 6, ("p5", "p6")), "z": (6, 9, ("p7", "p8"))}


def _design_acceleration(x, ref, i, j, pa, pb):
    """c''_design of one channel (see the module docstring)."""
    e_a = ref[j] - x[i]
    de_a = ref[j + 1] - x[i + 1]
    e_b = x[i + 1] - ref[j + 1] - pa * e_a
    return ref[j + 2] + pa * de_a + e_a - pb * e_b


def attitude_setpoints(x, ref, a_T, gains: BacksteppingGains):
    """Eq 4.44-4.45: (phi_r, theta_r) for thrust acceleration a_T = U1/m."""
    return position_loop(x, ref, a_T, kpx=gains.kpx, kdx=gains.kdx,
                         kpy=gains.kpy, kdy=gains.kdy,
                         max_tilt=gains.max_tilt)


def backstepping_law(x, ref, model: ControllerModel, gains: BacksteppingGains,
                     *, use_position_loop: bool, wind=None, Omega_r=0.0):
    """U = [U1, U2, U3, U4] and the attitude set-points (phi_r, theta_r).

    Any scalar type (float, AutoDiffXd, Expression). ``wind``: the six
    wind accelerations known to the controller (Plant B; None = zero).
    ``Omega_r``: the relative rotor speed of the gyroscopic terms.
    """
    ref = list(ref)
    phi, dphi, th, dth, psi, dpsi, z, dz, px, dx, py, dy = x
    m, g, l = model.m, model.g, model.l
    Ixx, Iyy, Izz, Jr = model.Ixx, model.Iyy, model.Izz, model.Jr
    kt, kr, zG = model.kt, model.kr, model.zG
    w = [0.0] * 6 if wind is None else list(wind)
    cphi, sphi = sm.cos(phi), sm.sin(phi)
    cth, sth = sm.cos(th), sm.sin(th)

    # Altitude first: U1 does not depend on U2..U4 (Eq 4.38 / 4.62, z-up).
    v_z = _design_acceleration(x, ref, 6, 9, gains.p7, gains.p8)
    if model.model_b:
        G = ground_effect(z, model.rho, model.r, model.G_max)
        # Eq 4.62, z-up: the origin's z'' = G U1/m cphi cth - g - kt z' + w_z
        # - [R_WB v]_z, v the CoM-offset term of plants.quadrotor_dynamics;
        # first without its angular-acceleration part (second order).
        v2 = zG * (dphi * dphi + dth * dth)
        U1 = m * (v_z + g + kt * dz - w[3] + cth * cphi * v2) \
            / (G * cphi * cth)
    else:
        U1 = m * (v_z + g) / (cphi * cth)  # Eq 4.38, z-up
    a_T = U1 / m
    if use_position_loop:
        phi_r, th_r = attitude_setpoints(x, ref, a_T, gains)
        # Set-points of Eq 4.44: their rates/accelerations are taken as zero.
        ref[0:6] = [phi_r, 0.0 * phi_r, 0.0 * phi_r,
                    th_r, 0.0 * th_r, 0.0 * th_r]
    else:
        phi_r, th_r = ref[0], ref[3]
    v_phi = _design_acceleration(x, ref, 0, 0, gains.p1, gains.p2)
    v_th = _design_acceleration(x, ref, 2, 3, gains.p3, gains.p4)
    v_psi = _design_acceleration(x, ref, 4, 6, gains.p5, gains.p6)

    # Rotational drift terms of Eq 3.12 (+ Plant B's drag and wind). About
    # the CoM the thrust has no moment, so Plant B's rotational rows carry
    # no CoM coupling (plants.quadrotor_dynamics, README item Eq 4.4).
    r_phi = -(Jr / Ixx) * dth * Omega_r + ((Iyy - Izz) / Ixx) * dth * dpsi
    r_th = (Jr / Iyy) * dphi * Omega_r + ((Izz - Ixx) / Iyy) * dphi * dpsi
    r_psi = ((Ixx - Iyy) / Izz) * dphi * dth
    if model.model_b:
        r_phi = r_phi - kr * dphi + w[0]
        r_th = r_th - kr * dth + w[1]
        r_psi = r_psi - kr * dpsi + w[2]
        # Second pass on U1 with the angular accelerations the attitude laws
        # below realise exactly (v_phi, v_th): the altitude inversion is exact.
        v0 = -zG * (v_th + dphi * dpsi)
        v1 = zG * (v_phi - dth * dpsi)
        U1 = m * (v_z + g + kt * dz - w[3]
                  + (-sth * v0 + cth * sphi * v1 + cth * cphi * v2)) \
            / (G * cphi * cth)
    U2 = (Ixx / l) * (v_phi - r_phi)     # Eq 4.24 / 4.59
    U3 = (Iyy / l) * (v_th - r_th)       # Eq 4.39 / 4.60
    U4 = Izz * (v_psi - r_psi)           # Eq 4.40 / 4.61
    return [U1, U2, U3, U4], (phi_r, th_r)


def lyapunov(x, ref, gains: BacksteppingGains, channels=("phi", "theta",
                                                        "psi", "z")):
    """(V, W) of the backstepping design summed over ``channels``:
    V = sum (e_a^2 + e_b^2)/2 (Eq 4.18, 4.32), W = sum pa e_a^2 + pb e_b^2
    (Eq 4.21, 4.35); the design makes V' = -W."""
    V = W = 0.0
    for ch in channels:
        i, j, (na, nb) = _CHANNEL_ROWS[ch]
        pa, pb = getattr(gains, na), getattr(gains, nb)
        e_a = ref[j] - x[i]
        e_b = x[i + 1] - ref[j + 1] - pa * e_a
        V += 0.5 * (e_a * e_a + e_b * e_b)
        W += pa * e_a * e_a + pb * e_b * e_b
    return V, W


def _constant_row(value: float, n: int) -> np.ndarray:
    """A read-only (n,) row of ``value``."""
    row = np.full(n, value)
    row.setflags(write=False)
    return row


@TemplateSystem.define("BacksteppingController_")
def BacksteppingController_(T):

    class Impl(LeafSystem_[T]):
        """Backstepping controller of Section 4.2 (Plant A: Eq 4.24,
        4.38-4.40; Plant B with known disturbances: Eq 4.59-4.62), z-up,
        with the position loop of Eq 4.44-4.45, for ``n`` samples side by
        side.

        .. pydrake_system::

            name: BacksteppingController
            input_ports:
            - state
            - reference
            - wind (optional, Plant B)
            - Omega_r (optional)
            - payload_attached (optional, Plant B)
            output_ports:
            - U_command
            - attitude_setpoint

        - ``state`` (12 n): measured state, thesis order.
        - ``reference`` (18 n): (phi, theta, psi, z, x, y) x (value, rate,
          acceleration), channel-major. With the position loop on, the phi
          and theta entries are ignored (replaced by Eq 4.44's set-points).
        - ``wind`` (6 n): the wind accelerations, known to the controller
          (Section 4.2.5). Disconnected: taken as zero (unknown wind).
        - ``Omega_r`` (n) [rad/s]: relative rotor speed for the gyroscopic
          terms. Disconnected: zero (Omega_r = 0 at hover).
        - ``payload_attached`` (n, Plant B): 1 when the controller is told
          the capsule is on (m-bar 2.0 kg), 0 when not (1.8 kg), e.g. by
          the mission supervisor; each sample follows its own flag.
          Disconnected: the payload fixed at construction, which is why
          backstepping keeps an altitude offset after an unannounced drop
          (Section 6.3.3).
        - ``U_command`` (4 n): U1..U4 (feed a RotorMixer or the plant).
        - ``attitude_setpoint`` (2 n) [rad]: (phi_r, theta_r) in use.

        Ports are component-major (entry i of sample j at i n + j,
        drake_quad.plants.width). ``period`` None: continuous (direct
        feedthrough). ``period`` > 0: the law is sampled every ``period``
        seconds and held (zero-order hold, no direct feedthrough): the
        discrete state holds, per sample, the inputs sampled at the last
        tick (state, reference, wind, Omega_r, payload flag) and a flag
        (0 before the first tick: the hover thrust of the construction-
        time model is held), updated at every tick and at initialisation.
        Scalar types: float, AutoDiffXd, Expression at n = 1 (so the
        closed loop can be linearised); float only at n > 1.
        """

        def _construct(self, *, plant_config: PlantConfig | None = None,
                       gains: BacksteppingGains | None = None,
                       use_position_loop: bool = True,
                       period: float | None = 0.001,
                       payload_attached: bool | None = None,
                       n: int = 1, converter=None):
            n = check_width(n, "BacksteppingController")
            # A width above 1 is float only: no scalar converter.
            LeafSystem_[T].__init__(
                self, converter if n == 1 else SystemScalarConverter())
            plant_config = PlantConfig() if plant_config is None \
                else plant_config
            gains = BacksteppingGains() if gains is None else gains
            if not isinstance(gains, BacksteppingGains):
                raise ValueError(
                    f"gains must be BacksteppingGains, got "
                    f"{type(gains).__name__}")
            check_period(period)
            self._kwargs = dict(
                plant_config=plant_config, gains=gains,
                use_position_loop=use_position_loop, period=period,
                payload_attached=payload_attached, n=n)
            self.n = n
            self._float_one = T is float and n == 1
            self.plant_config = plant_config
            self.gains = gains
            self.model = ControllerModel.from_plant_config(
                plant_config, payload_attached)
            # The model of each payload flag (0: without, 1: with the
            # capsule) and, of the fields in which the two differ, the
            # (without, with) values.
            self._flag_models = tuple(ControllerModel.from_plant_config(
                plant_config, on) for on in (False, True))
            self._flag_values = {
                f.name: np.array([getattr(m, f.name)
                                  for m in self._flag_models])
                for f in dataclasses.fields(ControllerModel)
                if getattr(self._flag_models[0], f.name)
                != getattr(self._flag_models[1], f.name)}
            self._model_fields = dataclasses.asdict(self._flag_models[0])
            self.use_position_loop = bool(use_position_loop)
            self.period = period
            # Rows of "nothing sampled": 0.0 at n = 1, (n,) zeros above.
            self._zero = 0.0 if n == 1 else _constant_row(0.0, n)
            self._one = 1.0 if n == 1 else _constant_row(1.0, n)
            self._state = self.DeclareVectorInputPort("state", 12 * n)
            self._ref = self.DeclareVectorInputPort("reference",
                                                    REFERENCE_SIZE * n)
            self._wind = (self.DeclareVectorInputPort("wind", 6 * n)
                          if self.model.model_b else None)
            self._Omega_r = self.DeclareVectorInputPort("Omega_r", n)
            # Plant B: what the controller is told about the payload.
            self._payload = (self.DeclareVectorInputPort("payload_attached",
                                                         n)
                             if self.model.model_b else None)
            if period is None:
                self.DeclareVectorOutputPort("U_command", 4 * n,
                                             self._calc_U)
                self.DeclareVectorOutputPort("attitude_setpoint", 2 * n,
                                             self._calc_att)
            else:
                # Discrete state: per sample, the inputs sampled at the
                # last tick and the tick flag. The law of those samples is
                # computed when an output is evaluated, once per tick
                # (cache entry): a controller that does not fly (the
                # selector passes another one) costs no law.
                self._held = self.DeclareDiscreteState(BasicVector_[T](
                    np.zeros((_N_SAMPLED + 1) * n)))
                self.DeclarePeriodicDiscreteUpdateEvent(
                    period_sec=period, offset_sec=0.0, update=self._update)
                self.DeclareInitializationDiscreteUpdateEvent(
                    update=self._update)
                held = {self.discrete_state_ticket(self._held)}
                self._held_law = self.DeclareCacheEntry(
                    description="backstepping law of the sampled inputs",
                    value_producer=ValueProducer(
                        allocate=AbstractValue.Make(()).Clone,
                        calc=self._calc_held_law),
                    prerequisites_of_calc=held)
                law = {self._held_law.ticket()}
                self.DeclareVectorOutputPort(
                    "U_command", 4 * n, lambda c, o: o.SetFromVector(
                        self._held_law.Eval(c)[0]),
                    prerequisites_of_calc=law)
                self.DeclareVectorOutputPort(
                    "attitude_setpoint", 2 * n, lambda c, o: o.SetFromVector(
                        self._held_law.Eval(c)[1]),
                    prerequisites_of_calc=law)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, **other._kwargs, converter=converter)

        def _inputs(self, context, rows_of=True):
            """(x, ref, wind or None, Omega_r, payload flag or None): rows
            (drake_quad.plants.width.rows: floats at n = 1, (n,) arrays
            above), or the vectors of a non-float scalar type (or, n > 1
            and not ``rows_of``, the port values)."""
            n = self.n
            x = self._state.Eval(context)
            ref = self._ref.Eval(context)
            wind = None
            if self._wind is not None and self._wind.HasValue(context):
                wind = self._wind.Eval(context)
            Omega_r = (self._Omega_r.Eval(context)
                       if self._Omega_r.HasValue(context) else None)
            payload = None
            if self._payload is not None and self._payload.HasValue(context):
                payload = self._payload.Eval(context)
            # One-entry ports: the entry at n = 1, the (n,) row above.
            if self._float_one:   # the float fast path: .tolist()
                return (x.tolist(), ref.tolist(),
                        None if wind is None else wind.tolist(),
                        0.0 if Omega_r is None else Omega_r[0],
                        None if payload is None else payload[0])
            if n > 1 and not rows_of:
                return (x, ref, wind,
                        self._zero if Omega_r is None else Omega_r, payload)
            if n > 1:
                return (rows(x, 12, n), rows(ref, REFERENCE_SIZE, n),
                        None if wind is None else rows(wind, 6, n),
                        self._zero if Omega_r is None else Omega_r, payload)
            return (x, ref, wind, 0.0 if Omega_r is None else Omega_r[0],
                    None if payload is None else payload[0])

        def _model_for(self, s):
            """The ControllerModel of payload flag ``s`` (None: the
            construction-time model): with the capsule when s rounds to
            1 or more. At n > 1, ``s`` is the (n,) row and the model's
            fields that differ between the two are (n,) rows."""
            if s is None:
                return self.model
            if self._float_one:
                return self._flag_models[round(s) >= 1]
            if self.n > 1:
                on = s > 0.5                    # round(s) >= 1
                if on.all() or not on.any():
                    return self._flag_models[int(on[0])]
                pick = on.view(np.int8)
                return ControllerModel(**{
                    **self._model_fields,
                    **{f: v[pick] for f, v in self._flag_values.items()}})
            k = None
            if T is float:
                k = round(s)
            elif hasattr(s, "value"):       # AutoDiffXd
                k = round(s.value())
            elif not s.GetVariables().size():  # constant Expression
                k = round(s.Evaluate())
            # A symbolic (free) flag keeps the construction-time model.
            if k is None:
                return self.model
            return self._flag_models[int(k >= 1)]

        def _law_of(self, x, ref, wind, Omega_r, payload):
            """(U, set-points) as output vectors: the law's own sequences
            at n = 1 (floats), lists (other scalar types), the
            component-major arrays at n > 1."""
            U, att = backstepping_law(
                x, ref, self._model_for(payload), self.gains,
                use_position_loop=self.use_position_loop, wind=wind,
                Omega_r=Omega_r)
            if self._float_one:
                return U, att
            if self.n == 1:
                return U, list(att)
            return flat(U), flat(att)

        def _law(self, context):
            if self.n == 1:
                return self._law_of(*self._inputs(context))
            with np.errstate(all="ignore"):  # a diverged sample stays its own
                return self._law_of(*self._inputs(context))

        def _calc_U(self, context, output):
            output.SetFromVector(self._law(context)[0])

        def _calc_att(self, context, output):
            output.SetFromVector(self._law(context)[1])

        def _update(self, context, discrete_state):
            out = discrete_state.get_mutable_vector(0)
            if self.n > 1:
                # The component-major (39, n) layout is the inputs' vectors
                # one after the other.
                out.SetFromVector(np.concatenate(self._sampled_vectors(
                    context)))
                return
            x, ref, wind, Omega_r, payload = self._inputs(context)
            if T is float:  # one list, no numpy slicing (per tick)
                out.SetFromVector([*x, *ref, *(wind if wind is not None
                                               else (0.0,) * 6), Omega_r,
                                   0.0 if payload is None else payload, 1.0])
                return
            v = np.zeros(_N_SAMPLED + 1, dtype=object)
            v[:12], v[12:30] = x, ref
            if wind is not None:
                v[30:36] = wind
            v[36] = Omega_r
            v[37] = 0.0 if payload is None else payload
            v[_N_SAMPLED] = 1.0
            out.SetFromVector(v)

        def _sampled_vectors(self, context) -> list:
            """The sampled inputs' port values at n > 1 (zeros for a
            disconnected one) and the tick flags."""
            x, ref, wind, Omega_r, payload = self._inputs(context,
                                                          rows_of=False)
            return [x, ref, np.zeros(6 * self.n) if wind is None else wind,
                    Omega_r, self._zero if payload is None else payload,
                    self._one]

        def _calc_held_law(self, context, value):
            v = context.get_discrete_state(0)
            if T is not float:
                v = v.CopyToVector()
            else:   # rows (floats at n = 1, the fast path: .tolist())
                v = v.value().tolist() if self.n == 1 else \
                    rows(v.value(), _N_SAMPLED + 1, self.n)
            wind = v[30:36] if self._wind is not None and \
                self._wind.HasValue(context) else None
            payload = v[37] if self._payload is not None and \
                self._payload.HasValue(context) else None
            if self.n == 1:
                if not (v[_N_SAMPLED] > 0.5):   # no tick yet: hover thrust
                    zero = v[0] * 0.0
                    value.set_value(([self.model.m * self.model.g + zero,
                                      zero, zero, zero], [zero, zero]))
                    return
                value.set_value(self._law_of(v[:12], v[12:30], wind, v[36],
                                             payload))
                return
            with np.errstate(all="ignore"):  # a diverged sample stays its own
                U, att = self._law_of(v[:12], v[12:30], wind, v[36],
                                      payload)
            ticked = v[_N_SAMPLED] > 0.5
            if not ticked.all():
                # No tick yet: hover thrust of the construction-time model.
                zero = self._zero
                hover = flat([self.model.m * self.model.g + zero, zero, zero,
                              zero])
                U = np.where(np.tile(ticked, 4), U, hover)
                att = np.where(np.tile(ticked, 2), att, 0.0)
            value.set_value((U, att))

    return Impl


BacksteppingController = BacksteppingController_[None]
