"""Active disturbance rejection control, Section 4.3, z-up (docs/control_derivation.md).

The controller :class:`AdrcController` (a Drake TemplateSystem): one
extended state observer (ESO) per actuated channel (phi, theta, psi, z),
told nothing of the disturbances (Eq 4.63-4.66, 4.75/4.76, 4.80/4.81:
drake_quad.control.eso), and the law of Eq 4.67 with the PD of Eq 4.83
(drake_quad.control.adrc_law). The names of both modules are re-exported
here.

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

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector_, LeafSystem_, ValueProducer
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.control.adrc_law import (
    adrc_law, applied_virtual_controls, horizontal_thrust_acceleration,
    input_gains, true_total_disturbance)
from drake_quad.control.eso import (
    EsoLayout, MakeEsoLinearSystem, NoiseModifiedEsoGains, discretize_eso,
    eso_matrices, estimated_state_and_disturbance, initial_eso_state)
from drake_quad.control.gains import (
    AdrcGains, ImuAltitudeGains, LandingAdrcGains, PositionEsoGains,
    check_period)
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import REFERENCE_SIZE
from drake_quad.plants.quadrotor import PlantConfig


def _checked_options(*, plant_config, gains, landing, position_eso,
                     altitude_imu, roll_eso, use_position_loop, period,
                     initial_state):
    """AdrcController's options checked (ValueError naming the option),
    with the defaults filled in: (plant_config, gains, initial_state)."""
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
    return plant_config, gains, initial_state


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
            plant_config, gains, initial_state = _checked_options(
                plant_config=plant_config, gains=gains, landing=landing,
                position_eso=position_eso, altitude_imu=altitude_imu,
                roll_eso=roll_eso, use_position_loop=use_position_loop,
                period=period, initial_state=initial_state)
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
                # Discrete state: ESO (n), held U (4), held set-points (2),
                # and the law's inputs sampled at the last tick (state 12,
                # reference 18, ESO n) with a flag: 1 when the held U and
                # set-points are the law of those samples, computed when an
                # output is evaluated (once per tick, cache entry), so a
                # controller that does not fly costs only its ESO (its
                # ESO is driven by U_applied then, the law is not needed).
                self._lazy = 6 + 12 + REFERENCE_SIZE + n
                x0 = np.concatenate([eso0, [self.model.m * self.model.g,
                                            0.0, 0.0, 0.0, 0.0, 0.0],
                                     np.zeros(12 + REFERENCE_SIZE + n + 1)])
                self._eso_index = self.DeclareDiscreteState(
                    BasicVector_[T](x0))
                self.DeclarePeriodicDiscreteUpdateEvent(
                    period_sec=period, offset_sec=0.0, update=self._update)
                ticket = {self.discrete_state_ticket(self._eso_index)}
                self._held_law = self.DeclareCacheEntry(
                    description="adrc law of the sampled inputs",
                    value_producer=ValueProducer(
                        allocate=AbstractValue.Make(()).Clone,
                        calc=self._calc_held_law),
                    prerequisites_of_calc=ticket)
                # The held law is a function of the discrete state only.
                self.DeclareVectorOutputPort(
                    "U_command", 4, lambda c, o: o.SetFromVector(
                        self._held(c, 0, 4)), prerequisites_of_calc=ticket)
                self.DeclareVectorOutputPort(
                    "estimated_state", 12, self._calc_est,
                    prerequisites_of_calc=ticket | {self._state.ticket()})
                self.DeclareVectorOutputPort(
                    "total_disturbance", 6, self._calc_dist,
                    prerequisites_of_calc=ticket)
                self.DeclareVectorOutputPort(
                    "attitude_setpoint", 2, lambda c, o: o.SetFromVector(
                        self._held(c, 4, 6)), prerequisites_of_calc=ticket)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, **other._kwargs, converter=converter)

        def initial_eso_state(self, state, total_disturbance=None):
            """ESO state vector estimating ``state`` (12) and
            ``total_disturbance`` (4 or 6, default zero)."""
            return initial_eso_state(self.layout, state, total_disturbance)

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
            return applied_virtual_controls(
                x, self._U_applied.Eval(context), eso, self.layout,
                self.model, landing=self.landing is not None)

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
            eso_list = eso.tolist() if T is float else eso
            applied = self._U_applied.HasValue(context)
            if applied:
                # The ESO is driven by the applied U: the law waits until an
                # output asks for it (_calc_held_law), from these samples.
                x, ref = self._inputs(context)
                U_applied = self._U_applied.Eval(context)
                v = applied_virtual_controls(
                    x, U_applied, eso, self.layout, self.model,
                    landing=self.landing is not None)
            else:
                x, (U, v, att) = self._law(context, eso_list)
            v_last = None
            if self.layout.imu_altitude:
                # b0 U1 of the held command (the interval the IMU averaged).
                U_last = U_applied[0] if applied else vec[n]
                v_last = input_gains(x, self.model, landing=False)[3] * U_last
            yv = np.array(self._y(x, context, v_last) + list(v))
            with np.errstate(invalid="ignore"):  # object arrays (non-float T)
                eso_next = self._Ad.dot(eso) + self._Bd.dot(yv)
            out = discrete_state.get_mutable_vector(0)
            # On entry ``out`` holds the current values: only what changes
            # is written (float), or the whole vector (other scalar types).
            w = out.get_mutable_value() if T is float else vec.copy()
            w[:n] = eso_next
            if applied:
                s = n + 6
                w[s:s + 12] = x
                w[s + 12:s + 12 + REFERENCE_SIZE] = ref
                w[s + 12 + REFERENCE_SIZE:s + 12 + REFERENCE_SIZE + n] = eso
                w[n + self._lazy] = 1.0
            else:
                w[n:n + 4] = list(U)
                w[n + 4:n + 6] = list(att)
                w[n + self._lazy] = 0.0
            if T is not float:
                out.SetFromVector(w)

        def _held(self, context, a, b):
            """Entries a:b of (U1..U4, phi_r, theta_r) held since the last
            tick: from the state, or the law of the sampled inputs."""
            n = self.layout.size
            vec = self._vec(context)
            if not (vec[n + self._lazy] > 0.5):
                return vec[n + a:n + b]
            U, att = self._held_law.Eval(context)
            return U[a:b] if b <= 4 else att[a - 4:b - 4]

        def _calc_held_law(self, context, value):
            """(U, set-points): the law of the inputs sampled at the last
            tick (lazy state only, see _held)."""
            n = self.layout.size
            s = self._vec(context)[n + 6:n + self._lazy]
            s = s.tolist() if T is float else s
            x, ref = s[:12], s[12:12 + REFERENCE_SIZE]
            U, _, att = adrc_law(
                x, ref, s[12 + REFERENCE_SIZE:], self.layout, self.model,
                self.gains, landing=self.landing,
                use_position_loop=self.use_position_loop,
                acceleration_feedforward=self.acceleration_feedforward)
            value.set_value((np.array(list(U)), np.array(list(att))))

    return Impl


AdrcController = AdrcController_[None]


__all__ = ["AdrcController", "AdrcController_"]
# Re-exported from drake_quad.control.adrc_law and drake_quad.control.eso
# (their homes since the split).
__all__ += ["adrc_law", "applied_virtual_controls",
            "horizontal_thrust_acceleration", "input_gains",
            "true_total_disturbance"]
__all__ += ["EsoLayout", "MakeEsoLinearSystem", "NoiseModifiedEsoGains",
            "discretize_eso", "eso_matrices",
            "estimated_state_and_disturbance", "initial_eso_state"]
