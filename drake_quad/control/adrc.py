"""Active disturbance rejection control, Section 4.3, z-up (docs/control_derivation.md).

The controller :class:`AdrcController` (a Drake TemplateSystem): one
extended state observer (ESO) per actuated channel (phi, theta, psi, z),
told nothing of the disturbances (Eq 4.63-4.66, 4.75/4.76, 4.80/4.81:
drake_quad.control.eso), and the law of Eq 4.67 with the PD of Eq 4.83
(drake_quad.control.adrc_law). Here: the options, ports and the helpers
both forms share; the continuous ESO (no ``period``) is
drake_quad.control.adrc_continuous, the sampled one
drake_quad.control.adrc_sampled.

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
from pydrake.systems.framework import LeafSystem_, SystemScalarConverter
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.control.adrc_continuous import ContinuousAdrc
from drake_quad.control.adrc_law import adrc_law, applied_virtual_controls
from drake_quad.control.adrc_sampled import SampledAdrc
from drake_quad.control.eso import (
    NoiseModifiedEsoGains, eso_matrices, estimated_state_and_disturbance,
    initial_eso_state)
from drake_quad.control.gains import (
    AdrcGains, ImuAltitudeGains, LandingAdrcGains, PositionEsoGains,
    check_period)
from drake_quad.control.model import ControllerModel
from drake_quad.control.reference import REFERENCE_SIZE
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.plants.width import check_width, flat, rows


def _checked_options(*, plant_config, gains, landing, position_eso,
                     altitude_imu, roll_eso, use_position_loop, period,
                     initial_state, n):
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
    if altitude_imu is not None and period is None:
        raise ValueError("altitude_imu needs a sampled controller "
                         "(period > 0): the IMU reports per tick")
    if position_eso is not None and not use_position_loop:
        raise ValueError("position_eso needs use_position_loop=True")
    check_period(period)
    if initial_state is None:
        initial_state = np.zeros(12)
        initial_state[6] = plant_config.quad.skid_height
    initial_state = np.asarray(initial_state, dtype=float)
    if initial_state.shape not in ((12,), (n, 12)) or not np.all(
            np.isfinite(initial_state)):
        raise ValueError(
            "initial_state must be 12 finite numbers (thesis order)"
            + (f" or ({n}, 12) of them (one row per sample)" if n > 1
               else ""))
    return plant_config, gains, initial_state


@TemplateSystem.define("AdrcController_")
def AdrcController_(T):

    class Impl(SampledAdrc, ContinuousAdrc, LeafSystem_[T]):
        """ADRC of Section 4.3 (ESO Eq 4.66 or 4.76, law Eq 4.67 + PD Eq
        4.83) on phi, theta, psi, z, with the position loop of Eq 4.44-4.45,
        for ``n`` samples side by side.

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

        - ``state`` (12 n): the *measured* state (noise allowed), thesis
          order. The ESO uses the phi, theta, psi, z entries; the position
          loop the measured x, x', y, y'; b0 the measured phi, theta (and z
          when landing).
        - ``reference`` (18 n): the contract's layout; with the position
          loop on, the phi/theta entries are replaced by Eq 4.44's
          set-points.
        - ``U_applied`` (4 n): the U the plant really receives (e.g. the
          mixer's achieved ``U``, or the output of a controller selector).
          The ESO is driven by b0 times it, so the estimates stay right
          while another controller flies or the rotors saturate (bumpless
          switching). Disconnected: the ESO uses this controller's own
          command. No direct feedthrough to ``U_command``.
        - ``acceleration`` (3 n) [m/s^2], only with ``altitude_imu``: the
          IMU's world-frame acceleration (plants.imu.Accelerometer); the
          z entry drives the IMU-aided altitude observer.
        - ``U_command`` (4 n): U1..U4.
        - ``estimated_state`` (12 n): ESO estimates of phi, phi', theta,
          theta', psi, psi', z, z'; x, x', y, y' passed through.
        - ``total_disturbance`` (6 n): F^ of (phi, theta, psi, z, x, y); the
          x and y entries are 0 without ``position_eso``.
        - ``attitude_setpoint`` (2 n) [rad]: (phi_r, theta_r) in use.

        Ports are component-major (entry i of sample j at i n + j,
        drake_quad.plants.width); every sample runs the same gains.
        ``landing``: LandingAdrcGains switches the altitude to the
        noise-modified ESO (Eq 4.76) with Table 6.4's gains and b0 = G(z)
        cos(phi)cos(theta)/m (Section 4.3.3, z the ESO's estimate).
        ``position_eso``: PositionEsoGains adds ESOs on x and y (module
        doc); the ``estimated_state`` then carries their x, x', y, y'.
        ``altitude_imu``: ImuAltitudeGains (needs ``landing``, whose k1, k2
        stay, and a ``period``) observes the altitude from the 0.14
        m-noise measurement and the ``acceleration`` input instead of Eq
        4.76, b0 = cos(phi) cos(theta)/m without G (module doc).
        ``roll_eso``: NoiseModifiedEsoGains runs the roll channel on the
        noise-modified ESO of Eq 4.80/4.81 (Section 4.3.2).

        ``period`` None: continuous ESO (state: the ESO of every sample),
        direct-feedthrough law. ``period`` > 0: the law is sampled and
        held and the ESO advanced by its exact ZOH discretisation (no
        direct feedthrough) at one periodic discrete update (offset 0);
        the discrete state holds per sample the ESO, the held U and
        set-points, the law's inputs sampled at the last tick (state,
        reference, ESO) and a flag: 1 when the held U and set-points are
        the law of those samples, computed when an output is evaluated
        (once per tick, cache entry), so a controller that does not fly
        costs only its ESO (driven by ``U_applied`` then). Both work at
        every width. The ESO starts at ``initial_state`` (12, or (n, 12)
        per sample; default: at rest on the skids) with zero disturbance
        estimates; :meth:`SetInitialEstimate` changes it in a context.
        Scalar types: float, AutoDiffXd, Expression at n = 1; float only
        at n > 1.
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
                       initial_state=None, n: int = 1, converter=None):
            n = check_width(n, "AdrcController")
            # A width above 1 is float only: no scalar converter.
            LeafSystem_[T].__init__(
                self, converter if n == 1 else SystemScalarConverter())
            self._T, self._float = T, T is float
            plant_config, gains, initial_state = _checked_options(
                plant_config=plant_config, gains=gains, landing=landing,
                position_eso=position_eso, altitude_imu=altitude_imu,
                roll_eso=roll_eso, use_position_loop=use_position_loop,
                period=period, initial_state=initial_state, n=n)
            self._kwargs = dict(
                plant_config=plant_config, gains=gains, landing=landing,
                position_eso=position_eso, altitude_imu=altitude_imu,
                roll_eso=roll_eso,
                use_position_loop=use_position_loop, period=period,
                acceleration_feedforward=acceleration_feedforward,
                initial_state=initial_state, n=n)
            self.n = n
            self._float_one = T is float and n == 1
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
            starts = (initial_state[None] if initial_state.ndim == 1
                      else initial_state) * np.ones((n, 1))
            eso0 = np.stack([self.initial_eso_state(x) for x in starts],
                            axis=1)
            self._state = self.DeclareVectorInputPort("state", 12 * n)
            self._ref = self.DeclareVectorInputPort("reference",
                                                    REFERENCE_SIZE * n)
            self._U_applied = self.DeclareVectorInputPort("U_applied", 4 * n)
            self._accel = (self.DeclareVectorInputPort("acceleration", 3 * n)
                           if altitude_imu is not None else None)
            if period is None:
                self._declare_continuous(eso0.ravel())
            else:
                self._declare_sampled(eso0)

        def _declare_estimates(self, ticket):
            self.DeclareVectorOutputPort(
                "estimated_state", 12 * self.n, self._calc_est,
                prerequisites_of_calc=ticket | {self._state.ticket()})
            self.DeclareVectorOutputPort(
                "total_disturbance", 6 * self.n, self._calc_dist,
                prerequisites_of_calc=ticket)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, **other._kwargs, converter=converter)

        def initial_eso_state(self, state, total_disturbance=None):
            """One sample's ESO state vector estimating ``state`` (12) and
            ``total_disturbance`` (4 or 6, default zero)."""
            return initial_eso_state(self.layout, state, total_disturbance)

        def SetInitialEstimate(self, root_context, state,
                               total_disturbance=None):
            """Sets the ESOs (in the diagram's ``root_context``, or this
            system's own context when it is the root): sample j estimates
            ``state[j]`` (12) and ``total_disturbance[j]`` (4 or 6; None:
            zero). At n = 1 ``state`` may be one 12-vector and
            ``total_disturbance`` one 4- or 6-vector."""
            n, ne = self.n, self.layout.size
            states, dists = _per_sample_estimates(state, total_disturbance,
                                                  n)
            context = self.GetMyMutableContextFromRoot(root_context)
            eso = np.stack([self.initial_eso_state(
                states[j], None if dists is None else dists[j])
                for j in range(n)], axis=1)
            if self.period is None:
                context.SetContinuousState(eso.ravel())
                return
            v = context.get_discrete_state(0).CopyToVector().reshape(-1, n)
            v[:ne] = eso
            context.SetDiscreteState(0, v.ravel())

        # -- helpers ---------------------------------------------------
        def _rows_of(self, context):
            """The state as rows: the vector at n = 1 (a view for float),
            its (size, n) view at n > 1."""
            if self.period is None:
                v = context.get_continuous_state_vector()
            else:
                v = context.get_discrete_state(0)
            if self._float_one:
                return v.value()
            if T is not float:
                return v.CopyToVector()
            return v.value().reshape(-1, self.n)

        def _list(self, a):
            """Rows of an (size,) or (size, n) array as the law takes
            them: floats (n = 1), (n,) arrays, or the non-float array."""
            if self._float_one:
                return a.tolist()
            return a if T is not float else list(a)

        def _out(self, values):
            """An output vector of the law's rows."""
            return values if self.n == 1 else flat(values)

        def _rows(self, port, size, context):
            """A port's rows (drake_quad.plants.width.rows), or its
            vector for a non-float scalar type."""
            if self._float_one:
                return port.Eval(context).tolist()
            if T is not float:
                return port.Eval(context)
            return rows(port.Eval(context), size, self.n)

        def _inputs(self, context):
            x, ref = self._state.Eval(context), self._ref.Eval(context)
            if self._float_one:   # the float fast path (rows at n = 1)
                return x.tolist(), ref.tolist()
            if T is not float:
                return x, ref
            return rows(x, 12, self.n), rows(ref, REFERENCE_SIZE, self.n)

        def _law_of(self, x, ref, eso):
            """(U, v, set-points) of Eq 4.67 + 4.83 on rows."""
            return adrc_law(
                x, ref, eso, self.layout, self.model, self.gains,
                landing=self.landing,
                use_position_loop=self.use_position_loop,
                acceleration_feedforward=self.acceleration_feedforward)

        def _law(self, context, eso):
            """(state rows, law) of the inputs and ``eso`` rows."""
            x, ref = self._inputs(context)
            return x, self._law_of(x, ref, eso)

        def _y(self, x, context=None, v_last=None):
            """The ESO's measurement rows (EsoLayout.measurement_size);
            with the IMU also (a_m, a_m - v_last), v_last = b0 U1 of the
            interval the accelerometer has just averaged over."""
            y = ([x[0], x[2], x[4], x[6], x[8], x[10]]
                 if self.layout.position else [x[0], x[2], x[4], x[6]])
            if self.layout.imu_altitude:
                a_m = self._rows(self._accel, 3, context)[2]
                y.extend([a_m, a_m - v_last])
            return y

        def _v_driving_eso(self, context, x, v, eso):
            """The ESO's input b0 U: of the U really applied when the
            ``U_applied`` port is connected (another controller flying, a
            saturated mixer), else of this controller's own command."""
            if not self._U_applied.HasValue(context):
                return v
            return applied_virtual_controls(
                x, self._rows(self._U_applied, 4, context), eso,
                self.layout, self.model, landing=self.landing is not None)

        # -- outputs ---------------------------------------------------
        def _calc_est(self, context, output):
            x = self._rows(self._state, 12, context)
            est, _ = estimated_state_and_disturbance(
                x, self._rows_of(context), self.layout)
            output.SetFromVector(self._out(est))

        def _calc_dist(self, context, output):
            eso = self._rows_of(context)
            x0 = eso[0] * 0.0
            _, dist = estimated_state_and_disturbance([x0] * 12, eso,
                                                      self.layout)
            output.SetFromVector(self._out(dist))

    return Impl


def _per_sample_estimates(state, total_disturbance, n: int):
    """(states (n, 12), disturbances (n, 4 or 6) or None) of
    SetInitialEstimate's arguments, else ValueError naming the argument."""
    states = np.asarray(state, float)
    if n == 1 and states.shape == (12,):
        states = states[None]
    if states.shape != (n, 12):
        raise ValueError(
            f"AdrcController.SetInitialEstimate: state has shape "
            f"{states.shape}; needs ({n}, 12)"
            + (" or (12,)" if n == 1 else " (one row per sample)"))
    if total_disturbance is None:
        return states, None
    dists = np.asarray(total_disturbance, float)
    if n == 1 and dists.ndim == 1:
        dists = dists[None]
    if dists.ndim != 2 or dists.shape[0] != n or dists.shape[1] not in (4, 6):
        raise ValueError(
            f"AdrcController.SetInitialEstimate: total_disturbance has "
            f"shape {dists.shape}; needs ({n}, 4) or ({n}, 6)"
            + (" or (4,) or (6,)" if n == 1 else " (one row per sample)"))
    return states, dists


AdrcController = AdrcController_[None]


__all__ = ["AdrcController", "AdrcController_"]
