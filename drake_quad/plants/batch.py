"""The plant side of a batch of N samples in one Drake diagram.

Every signal of a batch is laid out component-major: entry i of sample j
at i N + j (a (size, N) array flattened in C order), so a row of the
array is one state entry (or input) of every sample. The systems here run
the very functions of the single-sample systems on those rows:

- :class:`BatchQuadrotorPlant`: :func:`~drake_quad.plants.quadrotor.
  quadrotor_dynamics` (Eq 4.2, 3.24/3.25, 3.26, 4.4) with each scalar an
  (N,) array (drake_quad.plants.scalar_math dispatches to numpy), one
  parameter vector per sample (mass, inertia factors);
- :class:`BatchRotorMixer`: Eq 3.8/3.7 by :func:`~drake_quad.plants.mixer.
  squared_speed_parts` / :func:`~drake_quad.plants.mixer.achieved_U` on
  arrays, the saturated samples through the scalar
  :func:`~drake_quad.plants.mixer.rotor_speeds_from_U` (attitude priority),
  one set of rotor limits per sample;
- :class:`BatchWind`: Eq 3.26 plus each sample's Dryden filters
  (:func:`~drake_quad.plants.turbulence.dryden_state_space`) driven by its
  own seeded white noise, mapped by its own heading;
- :class:`BatchPrismaticArm`: :func:`~drake_quad.plants.arm.arm_dynamics`
  (Eq 3.29 with its end stops) on (N,) arrays, one ArmParams per sample;
- :func:`MakeBatchSensorNoise`, :func:`MakeBatchAccelerometer`: the
  single-sample diagrams' Drake primitives around N seeded streams
  (drake_quad.plants.noise), the same stream per sample as a single run.

The plant's and the mixer's optional ``frozen`` input (drake_quad.plants.
width: one flag per sample, from the diagram's ``sample_frozen`` source)
stops a finished or diverged sample: its derivatives are zero, so it holds
its state and cannot spoil the others (every operation is per column
anyway).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector, Diagram, DiagramBuilder, LeafSystem, NumericParameterIndex,
    ValueProducer)
from pydrake.systems.primitives import Adder, ConstantVectorSource, Gain

from drake_quad.plants.arm import arm_dynamics
from drake_quad.plants.disturbances import NoiseParams, WindParams
from drake_quad.plants.imu import DeltaVelocity, ImuParams
from drake_quad.plants.mixer import (
    achieved_U, rotor_limits_squared, rotor_speeds_from_U,
    squared_speed_parts)
from drake_quad.plants.noise import STREAMS, SeededGaussianNoise
from drake_quad.plants.parameters import ArmParams
from drake_quad.plants.quadrotor import PlantConfig, quadrotor_dynamics
from drake_quad.plants.turbulence import (
    WHITE_NOISE_INTENSITY, DrydenParams, dryden_state_space,
    gust_to_wind_matrix, stationary_state)
from drake_quad.plants.width import FROZEN_PORT, frozen_mask


def _param_rows(P: np.ndarray) -> list:
    """Rows of the (n_p, N) parameter array: a float where every sample has
    the same value (numpy then broadcasts a scalar), else the (N,) row."""
    return [float(r[0]) if np.all(r == r[0]) else r.copy() for r in P]


class BatchQuadrotorPlant(LeafSystem):
    """Plant B (Eq 4.2) of N samples: quadrotor_dynamics on (N,) arrays.

    .. pydrake_system::

        name: BatchQuadrotorPlant
        input_ports:
        - U
        - Omega_r
        - wind (optional)
        - payload_attached (optional)
        - external_force (optional)
        - frozen (optional)
        output_ports:
        - state

    ``U`` (4 N), ``Omega_r`` (N), ``wind`` (6 N; disconnected: zero),
    ``payload_attached`` (N; disconnected: ``config.payload_attached``
    for every sample), ``external_force`` (3 N, world frame [N];
    disconnected: none), ``state`` (12 N), all component-major (module
    doc), each used as QuadrotorPlant uses its port of the same name
    (the same ``quadrotor_dynamics`` arguments, one column per sample);
    ``frozen`` (N, > 0.5: that sample's derivatives are zero;
    disconnected: none frozen).
    The numeric parameter holds one parameter vector per sample ((31, N)
    flattened).
    """

    def __init__(self, config: PlantConfig, n: int):
        super().__init__()
        if not isinstance(config, PlantConfig) or config.model != "B":
            raise ValueError("BatchQuadrotorPlant: config must be a Plant B "
                             "PlantConfig (model='B')")
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)) \
                or n < 1:
            raise ValueError(f"BatchQuadrotorPlant: n = {n!r}; allowed: an "
                             "integer >= 1")
        self._config = config
        self.n = n = int(n)
        self._U = self.DeclareVectorInputPort("U", 4 * n)
        self._Omega_r = self.DeclareVectorInputPort("Omega_r", n)
        self._wind = self.DeclareVectorInputPort("wind", 6 * n)
        self._payload = self.DeclareVectorInputPort("payload_attached", n)
        self._f_ext = self.DeclareVectorInputPort("external_force", 3 * n)
        self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
        # QuadrotorPlant's payload when its port is disconnected.
        self._default_payload = 1.0 if config.payload_attached else 0.0
        p0 = np.repeat(config.parameter_vector()[:, None], n, axis=1)
        self._n_p = p0.shape[0]
        self.DeclareNumericParameter(BasicVector(p0.ravel()))
        self._p_rows = self.DeclareCacheEntry(
            description="parameter rows",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make([]).Clone,
                calc=lambda c, v: v.set_value(_param_rows(
                    c.get_numeric_parameter(0).value().reshape(
                        self._n_p, self.n)))),
            prerequisites_of_calc={self.numeric_parameter_ticket(
                NumericParameterIndex(0))})
        x0 = np.zeros((12, n))
        x0[6] = config.quad.skid_height
        self._x = self.DeclareContinuousState(BasicVector(x0.ravel()))
        self.DeclareStateOutputPort("state", self._x)

    def config(self) -> PlantConfig:
        return self._config

    def SetParameters(self, context, P) -> None:
        """Sets the (31, N) per-sample parameter vectors in this plant's
        ``context``."""
        context.get_mutable_numeric_parameter(0).SetFromVector(
            np.asarray(P, float).reshape(self._n_p, self.n).ravel())

    def DoCalcTimeDerivatives(self, context, derivatives):
        n = self.n
        x = context.get_continuous_state_vector().value().reshape(12, n)
        U = self._U.Eval(context).reshape(4, n)
        wind = (list(self._wind.Eval(context).reshape(6, n))
                if self._wind.HasValue(context) else None)
        payload = (self._payload.Eval(context).copy()
                   if self._payload.HasValue(context)
                   else self._default_payload)
        f_ext = (list(self._f_ext.Eval(context).reshape(3, n))
                 if self._f_ext.HasValue(context) else None)
        with np.errstate(all="ignore"):  # a diverged sample stays its own
            xdot = np.array(quadrotor_dynamics(
                list(x), list(U), self._p_rows.Eval(context), model_b=True,
                ground_contact=self._config.ground_contact,
                Omega_r=self._Omega_r.Eval(context), wind=wind,
                payload=payload, f_ext=f_ext))
        frozen = frozen_mask(self._frozen, context, n)
        if frozen.any():
            xdot[:, frozen] = 0.0
        derivatives.SetFromVector(xdot.ravel())


class BatchRotorMixer(LeafSystem):
    """Eq 3.8 then Eq 3.7 of N samples, attitude priority (RotorMixer's).

    .. pydrake_system::

        name: BatchRotorMixer
        input_ports:
        - U_command
        - frozen (optional)
        output_ports:
        - U
        - Omega_r

    ``U_command`` and ``U`` (4 N), ``Omega_r`` (N), component-major.
    ``limits``: (N, 4) rotor speed limits [rad/s], one row per sample.
    Samples whose squared speeds leave [0, w_max_i^2] go through the
    single-sample :func:`rotor_speeds_from_U`; the others through the same
    Eq 3.8/3.7 helpers on arrays (a sample flagged in ``frozen``, N;
    disconnected: none, skips the saturated path: its U drives nothing).
    One cache entry feeds both outputs.
    """

    def __init__(self, *, params, limits, n: int):
        super().__init__()
        self._params = params
        self.n = int(n)
        self.limits = np.asarray(limits, float).reshape(self.n, 4)
        self._hi = np.array([rotor_limits_squared(params, row)
                             for row in self.limits]).T  # (4, N)
        self._U_cmd = self.DeclareVectorInputPort("U_command", 4 * n)
        self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
        self._cache = self.DeclareCacheEntry(
            description="mix", value_producer=ValueProducer(
                allocate=AbstractValue.Make((np.zeros(4 * n),
                                             np.zeros(n))).Clone,
                calc=self._calc_mix),
            prerequisites_of_calc={self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort(
            "U", 4 * n, lambda c, o: o.SetFromVector(self._cache.Eval(c)[0]),
            prerequisites_of_calc={self._cache.ticket()})
        self.DeclareVectorOutputPort(
            "Omega_r", n,
            lambda c, o: o.SetFromVector(self._cache.Eval(c)[1]),
            prerequisites_of_calc={self._cache.ticket()})

    def _calc_mix(self, context, value):
        kf, km = self._params.k_f, self._params.k_m
        Uc = self._U_cmd.Eval(context).reshape(4, self.n)
        _, _, _, sq = squared_speed_parts(*Uc, kf, km)
        sq = np.array(sq)
        with np.errstate(invalid="ignore"):
            sat = np.flatnonzero(((sq < 0.0) | (sq > self._hi)).any(axis=0))
            w = np.sqrt(sq)
        U = np.array(achieved_U(sq, kf, km))
        frozen = frozen_mask(self._frozen, context, self.n)
        for j in sat:
            if frozen[j]:
                continue  # a stopped sample: its U drives nothing
            speeds, U_j, _ = rotor_speeds_from_U(
                Uc[:, j].tolist(), self._params, "attitude_priority",
                self.limits[j])
            w[:, j], U[:, j] = speeds, U_j
        value.set_value((U.ravel(), -w[0] + w[1] - w[2] + w[3]))


class BatchWind(LeafSystem):
    """Eq 3.26's sinusoid plus each sample's Dryden turbulence, the
    plant's ``wind`` rows of N samples.

    .. pydrake_system::

        name: BatchWind
        input_ports:
        - white_noise (with dryden)
        output_ports:
        - wind

    ``white_noise`` (3 N): unit Gaussian samples (the ``"dryden"`` streams,
    drake_quad.plants.noise), scaled by sqrt(pi / dt) as in
    DrydenTurbulence; the state holds each sample's shaping filters
    ((5, N), the ``dryden_state_space`` matrices); ``wind`` (6 N) =
    alpha + beta sin(n t) + drag v_gust rotated by each sample's heading
    (``gust_to_wind_matrix``). ``sinusoid`` None: no Eq 3.26 part;
    ``dryden`` None: no turbulence (``headings`` unused).
    """

    def __init__(self, *, n: int, sinusoid: WindParams | None,
                 dryden: DrydenParams | None, headings=None):
        super().__init__()
        self.n = int(n)
        self._sine = sinusoid
        if sinusoid is not None:  # Eq 3.26's rows, as (6, 1) columns
            self._alpha = np.asarray(sinusoid.alpha)[:, None]
            self._beta = np.asarray(sinusoid.beta)[:, None]
        self._dryden = dryden
        if dryden is not None:
            self._A, self._B, self._C = dryden_state_space(dryden.scales())
            self._gain = math.sqrt(WHITE_NOISE_INTENSITY
                                   / dryden.noise_interval)
            self._M = np.stack([gust_to_wind_matrix(
                drag=dryden.drag, heading=float(h)) for h in headings])
            self._noise = self.DeclareVectorInputPort("white_noise", 3 * n)
            self.DeclareContinuousState(self._A.shape[0] * n)
        self.DeclareVectorOutputPort("wind", 6 * n, self._calc)

    def SetStationaryState(self, context, rngs) -> None:
        """Each sample's filters from the stationary distribution, drawn
        with its generator of ``rngs`` (DrydenTurbulence's draw)."""
        X = np.stack([stationary_state(self._A, self._B, r) for r in rngs],
                     axis=1)
        context.SetContinuousState(X.ravel())

    def _filters(self, context):
        return context.get_continuous_state_vector().value().reshape(
            self._A.shape[0], self.n)

    def DoCalcTimeDerivatives(self, context, derivatives):
        if self._dryden is None:
            return
        W = self._gain * self._noise.Eval(context).reshape(3, self.n)
        derivatives.SetFromVector(
            (self._A @ self._filters(context) + self._B @ W).ravel())

    def _calc(self, context, output):
        if self._dryden is not None:
            gust = self._C @ self._filters(context)   # (3, N)
            w = np.einsum("jrc,cj->rj", self._M, gust)
        else:
            w = np.zeros((6, self.n))
        if self._sine is not None:
            t = context.get_time()
            w = w + (self._alpha + self._beta
                     * np.sin(self._sine.frequency * t))
        output.SetFromVector(w.ravel())


class BatchPrismaticArm(LeafSystem):
    """The prismatic joint of Section 3.5.5 (Eq 3.29) of N samples.

    .. pydrake_system::

        name: BatchPrismaticArm
        input_ports:
        - U_tau
        output_ports:
        - arm_state

    ``U_tau`` (N) [N], ``arm_state`` (2 N) [m, m/s]: the strokes q of every
    sample, then their rates (component-major, module doc), as
    PrismaticArm's ports; each sample starts at rest at its
    ``stroke_min``. ``arms``: one ArmParams per sample (N = its length);
    ``gravity`` [m/s^2] shared. Not direct feedthrough.
    """

    def __init__(self, arms, gravity: float = 9.81):
        super().__init__()
        arms = list(arms)
        if not arms or not all(isinstance(a, ArmParams) for a in arms):
            raise ValueError("BatchPrismaticArm: arms must be a non-empty "
                             "sequence of ArmParams (one per sample)")
        if not (isinstance(gravity, (int, float)) and math.isfinite(gravity)
                and 0.0 <= gravity <= 100.0):
            raise ValueError(f"BatchPrismaticArm: gravity = {gravity!r}; "
                             "allowed: a number in [0, 100] m/s^2")
        self.arms = arms
        self.n = n = len(arms)
        self._gravity = float(gravity)
        self._mass = np.array([a.mass for a in arms])
        self._lo = np.array([a.stroke_min for a in arms])
        self._hi = np.array([a.stroke_max for a in arms])
        self._U = self.DeclareVectorInputPort("U_tau", n)
        x0 = np.concatenate([self._lo, np.zeros(n)])
        index = self.DeclareContinuousState(BasicVector(x0), n, n, 0)
        self.DeclareStateOutputPort("arm_state", index)

    def DoCalcTimeDerivatives(self, context, derivatives):
        x = context.get_continuous_state_vector().value().reshape(2, self.n)
        derivatives.SetFromVector(np.concatenate(arm_dynamics(
            [x[0].copy(), x[1].copy()], self._U.Eval(context).copy(),
            mass=self._mass, gravity=self._gravity, stroke_min=self._lo,
            stroke_max=self._hi)))


def MakeBatchSensorNoise(params: NoiseParams, seeds) -> Diagram:
    """SensorNoise of N samples (state 12 N -> measured_state 12 N), each
    with the ``"sensor"`` stream of its seed."""
    n = len(seeds)
    b = DiagramBuilder()
    src = b.AddNamedSystem("gaussian", SeededGaussianNoise(
        size=12, interval=params.sampling_interval, seeds=seeds,
        stream=STREAMS["sensor"]))
    gain = b.AddNamedSystem("sigma", Gain(np.repeat(
        np.asarray(params.sigma, float), n)))
    add = b.AddNamedSystem("sum", Adder(2, 12 * n))
    b.Connect(src.get_output_port(), gain.get_input_port())
    b.Connect(gain.get_output_port(), add.get_input_port(1))
    b.ExportInput(add.get_input_port(0), "state")
    b.ExportOutput(add.get_output_port(), "measured_state")
    d = b.Build()
    d.set_name("batch_sensor_noise")
    return d


def MakeBatchAccelerometer(params: ImuParams, seeds, biases) -> Diagram:
    """Accelerometer of N samples (state 12 N -> acceleration 3 N): the
    same DeltaVelocity + sigma n + bias, ``biases`` (N, 3) per sample, each
    with the ``"imu"`` stream of its seed."""
    n = len(seeds)
    b = DiagramBuilder()
    dv = b.AddNamedSystem("delta_velocity", DeltaVelocity(
        period=params.period, samples=n))
    src = b.AddNamedSystem("gaussian", SeededGaussianNoise(
        size=3, interval=params.period, seeds=seeds, stream=STREAMS["imu"]))
    sigma = b.AddNamedSystem("sigma", Gain(np.repeat(
        np.asarray(params.sigma, float), n)))
    bias = b.AddNamedSystem("bias", ConstantVectorSource(
        np.asarray(biases, float).reshape(n, 3).T.ravel()))
    add = b.AddNamedSystem("sum", Adder(3, 3 * n))
    b.Connect(src.get_output_port(), sigma.get_input_port())
    b.Connect(dv.GetOutputPort("acceleration"), add.get_input_port(0))
    b.Connect(sigma.get_output_port(), add.get_input_port(1))
    b.Connect(bias.get_output_port(), add.get_input_port(2))
    b.ExportInput(dv.GetInputPort("state"), "state")
    b.ExportOutput(add.get_output_port(), "acceleration")
    d = b.Build()
    d.set_name("batch_accelerometer")
    return d


__all__ = ["BatchPrismaticArm", "BatchQuadrotorPlant", "BatchRotorMixer",
           "BatchWind", "MakeBatchAccelerometer", "MakeBatchSensorNoise"]
