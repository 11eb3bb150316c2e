"""Dryden turbulence, MIL-F-8785C low altitude (h < 1000 ft), as Drake systems.

The spectra (MIL-F-8785C, Section 3.7.2.2; temporal frequency omega [rad/s],
one-sided, integral over omega in [0, inf) equal to sigma^2):

    Phi_u(w) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u w / V)^2)
    Phi_v(w) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2
    Phi_w(w) = sigma_w^2 (L_w / (pi V)) (1 + 3 (L_w w / V)^2) / (1 + (L_w w / V)^2)^2

and the shaping filters whose squared gain they are (driven by white noise of
one-sided unit spectrum, i.e. intensity q = pi, see below):

    H_u(s) = sigma_u sqrt(2 L_u / (pi V)) / (1 + (L_u / V) s)
    H_v(s) = sigma_v sqrt(L_v / (pi V)) (1 + sqrt(3) (L_v / V) s) / (1 + (L_v / V) s)^2
    H_w(s) = same form as H_v with L_w, sigma_w.

Low altitude scales and intensities (h in feet, 10 ft <= h <= 1000 ft):

    L_w = h,   L_u = L_v = h / (0.177 + 0.000823 h)^1.2
    sigma_w = 0.1 W20,  sigma_u / sigma_w = sigma_v / sigma_w = 1 / (0.177 + 0.000823 h)^0.4

W20 is the wind speed at 20 ft: light 15 kt, moderate 30 kt, severe 45 kt.

Project choices (documented here and in the README):

- **Advection speed V.** Dryden is a frozen field advected past the vehicle at
  its airspeed; at hover V -> 0 and the spectra collapse (no gusts). The
  filters use ``V = max(airspeed, V_min)``, with ``V_min`` by default the mean
  wind at the reference altitude from the MIL-HDBK-1797 logarithmic profile
  ``W(h) = W20 ln(h / z0) / ln(20 / z0)``, z0 = 0.15 ft (terminal flight
  phases): a hovering vehicle sees the frozen field drift past with the mean
  wind (7.4 m/s at 5 m for light turbulence). V is constant in a run (a
  LinearSystem), taken at the campaign's nominal airspeed.
- **Altitude.** The scales use a fixed reference altitude (the mission
  altitude, 5 m by default), clipped to the spec's lower limit of 10 ft.
- **Gust -> plant input.** Plant B's drag is -k v (Eq 3.18, k = 0.3729 1/s per
  unit mass). In moving air the drag acts on the air-relative velocity,
  -k (v - v_gust), so the gust adds the acceleration ``k v_gust`` to the
  translational rows of the plant's ``wind`` input; the rotational rows get
  no Dryden contribution (the spec's rotary gusts p, q, r are omitted: the
  vehicle is much smaller than the scales, span / L < 0.03). The mean wind
  itself is not applied (the thesis sinusoid, Eq 3.26, carries the steady
  part); u is along the mean-wind heading ``chi`` in the x-y plane, v at
  +90 deg, w up.
- **White noise.** A Gaussian source (the ``"dryden"`` stream of the
  run's seed, drake_quad.plants.noise) holds unit Gaussian samples for
  ``dt``; a held sequence of variance s^2 has autocorrelation area s^2 dt, so
  white noise of intensity q = pi (one-sided unit spectrum in omega) is
  ``sqrt(pi / dt)`` times the source. dt must be small against the fastest
  filter time constant (checked: dt <= L/(10 V) per channel).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg
import scipy.sparse
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import (
    Gain, Integrator, LinearSystem, MatrixGain, Multiplexer, SparseMatrixGain)

from drake_quad.checks.ranges import check_range, check_vector, outside
from drake_quad.plants.noise import STREAMS, SeededGaussianNoise, check_seeds
from drake_quad.plants.width import check_width

FT = 0.3048            # [m] per foot
KNOT = 0.514444        # [m/s] per knot
DRAG_K = 0.3729        # [1/s] Table 6.1 row 4 (translational drag)
W20_LIGHT = 15.0 * KNOT
_Z0_FT = 0.15          # [ft] MIL-HDBK-1797 roughness, terminal flight phase
WHITE_NOISE_INTENSITY = math.pi  # q of the driving noise (see module doc)


@dataclass(frozen=True, kw_only=True)
class DrydenParams:
    """Inputs of the MIL-F-8785C low-altitude Dryden model."""
    # [m/s] wind speed at 20 ft; light turbulence 15 kt (MIL-F-8785C Fig 10).
    wind_speed_20ft: float = W20_LIGHT
    # [m] reference altitude for the scale lengths (mission altitude, Sec 6.2).
    altitude: float = 5.0
    # [m/s] nominal airspeed of the vehicle during the run.
    airspeed: float = 0.0
    # [m/s] minimum advection speed V_min; None: mean wind at `altitude`
    # from the logarithmic profile (see module doc).
    min_advection_speed: float | None = None
    # [rad] heading of the mean wind (direction of the u gust) in x-y.
    heading: float = 0.0
    # [1/s] drag per unit mass turning gust velocity into acceleration
    # (Table 6.1 row 4, Eq 3.18).
    drag: float = DRAG_K
    # [s] hold time of the driving Gaussian samples.
    noise_interval: float = 0.01

    def __post_init__(self):
        o = "DrydenParams"
        check_range(f"{o}.wind_speed_20ft", self.wind_speed_20ft, 0.0, 60.0,
                    unit="m/s")
        check_range(f"{o}.altitude", self.altitude, 0.0, 1000.0 * FT,
                    lo_open=True, unit="m")
        check_range(f"{o}.airspeed", self.airspeed, 0.0, 100.0, unit="m/s")
        if self.min_advection_speed is not None:
            check_range(f"{o}.min_advection_speed", self.min_advection_speed,
                        0.0, 100.0, lo_open=True, unit="m/s")
        check_range(f"{o}.heading", self.heading, -10.0, 10.0, unit="rad")
        check_range(f"{o}.drag", self.drag, 0.0, 100.0, unit="1/s")
        check_range(f"{o}.noise_interval", self.noise_interval, 1e-4, 1.0,
                    unit="s")
        s = self.scales()
        fastest = min(s.L_u, s.L_w) / s.V
        if self.noise_interval > fastest / 10.0:
            raise outside(
                f"{o}.noise_interval", self.noise_interval, 1e-4,
                float(f"{fastest / 10:.4g}"), unit="s",
                note=f"a tenth of the fastest filter time constant L/V = "
                f"{fastest:.4g} s")

    def scales(self) -> "DrydenScales":
        return dryden_low_altitude(
            altitude=self.altitude, wind_speed_20ft=self.wind_speed_20ft,
            advection_speed=self.advection_speed())

    def advection_speed(self) -> float:
        """[m/s] V = max(airspeed, V_min)."""
        v_min = (mean_wind_log_profile(self.altitude, self.wind_speed_20ft)
                 if self.min_advection_speed is None
                 else self.min_advection_speed)
        # A zero W20 with the default V_min would give V = 0: keep a floor
        # of 0.1 m/s (the filters are then irrelevant, sigma = 0).
        return max(self.airspeed, v_min, 0.1)


@dataclass(frozen=True)
class DrydenScales:
    """Scale lengths [m], intensities [m/s] and advection speed [m/s]."""
    L_u: float
    L_v: float
    L_w: float
    sigma_u: float
    sigma_v: float
    sigma_w: float
    V: float


def mean_wind_log_profile(altitude: float, wind_speed_20ft: float) -> float:
    """[m/s] MIL-HDBK-1797 mean wind W(h) = W20 ln(h/z0)/ln(20/z0), h >= 10 ft."""
    h_ft = max(altitude / FT, 10.0)
    return wind_speed_20ft * math.log(h_ft / _Z0_FT) / math.log(20.0 / _Z0_FT)


def dryden_low_altitude(*, altitude: float, wind_speed_20ft: float,
                        advection_speed: float) -> DrydenScales:
    """MIL-F-8785C low-altitude scales and intensities (h clipped to 10 ft)."""
    h = min(max(altitude / FT, 10.0), 1000.0)  # [ft]
    den = 0.177 + 0.000823 * h
    L_w = h * FT
    L_u = h / den ** 1.2 * FT
    sigma_w = 0.1 * wind_speed_20ft
    sigma_u = sigma_w / den ** 0.4
    return DrydenScales(L_u=L_u, L_v=L_u, L_w=L_w, sigma_u=sigma_u,
                        sigma_v=sigma_u, sigma_w=sigma_w, V=advection_speed)


def dryden_psd(omega, *, sigma: float, L: float, V: float,
               component: str) -> np.ndarray:
    """One-sided Dryden spectrum [(m/s)^2 / (rad/s)] at omega [rad/s]."""
    w = np.asarray(omega, dtype=float)
    a = (L * w / V) ** 2
    if component == "u":
        return sigma ** 2 * (2.0 * L / (math.pi * V)) / (1.0 + a)
    if component in ("v", "w"):
        return sigma ** 2 * (L / (math.pi * V)) * (1.0 + 3.0 * a) / (1 + a) ** 2
    raise ValueError(f"component = {component!r}; allowed values: 'u', 'v', 'w'")


def dryden_state_space(scales: DrydenScales):
    """(A, B, C) of the three shaping filters, block-diagonal, input = the
    three white noises (intensity pi), output = gust velocity [u, v, w]."""
    V = scales.V
    blocks_A, blocks_B, blocks_C = [], [], []
    # H_u = K / (1 + T s): x' = (-x + n) / T, u = K x.
    T = scales.L_u / V
    K = scales.sigma_u * math.sqrt(2.0 * scales.L_u / (math.pi * V))
    blocks_A.append(np.array([[-1.0 / T]]))
    blocks_B.append(np.array([[1.0 / T]]))
    blocks_C.append(np.array([[K]]))
    for L, sigma in ((scales.L_v, scales.sigma_v), (scales.L_w, scales.sigma_w)):
        # H = K (1 + a s) / (1 + T s)^2, controllable canonical form.
        T = L / V
        a = math.sqrt(3.0) * T
        K = sigma * math.sqrt(L / (math.pi * V))
        blocks_A.append(np.array([[0.0, 1.0], [-1.0 / T**2, -2.0 / T]]))
        blocks_B.append(np.array([[0.0], [1.0]]))
        blocks_C.append(np.array([[K / T**2, K * a / T**2]]))
    return (scipy.linalg.block_diag(*blocks_A),
            scipy.linalg.block_diag(*blocks_B),
            scipy.linalg.block_diag(*blocks_C))


def gust_to_wind_matrix(*, drag: float, heading: float) -> np.ndarray:
    """6x3 map from gust velocity [u, v, w] to the plant's `wind` rows
    (phi, theta, psi, z, x, y) as accelerations k v_gust."""
    c, s = math.cos(heading), math.sin(heading)
    M = np.zeros((6, 3))
    M[3, 2] = drag                     # z <- w (up)
    M[4, 0], M[4, 1] = drag * c, -drag * s   # x
    M[5, 0], M[5, 1] = drag * s, drag * c    # y
    return M


class DrydenTurbulence(Diagram):
    """MIL-F-8785C low-altitude Dryden turbulence for Plant B's ``wind`` port.

    .. pydrake_system::

        name: DrydenTurbulence
        output_ports:
        - wind
        - gust_velocity

    - ``wind`` [m/s^2]: 6 accelerations in the plant's wind-row order
      (phi, theta, psi, z, x, y); rotational rows zero, translational rows
      ``drag * v_gust`` (see module doc).
    - ``gust_velocity`` [m/s]: [u, v, w] gusts (u along ``heading``, w up).

    The white noise (the ``"dryden"`` stream of ``seed``, one draw per
    ``noise_interval``) drives Drake C++ systems (Gain -> LinearSystem ->
    MatrixGain). The filters start at rest unless
    :meth:`SetStationaryState` draws their state from the stationary
    distribution.

    Width ``n``: ``wind`` (6 n) and ``gust_velocity`` (3 n),
    component-major; ``seed`` one int per sample, ``headings`` [rad] one
    per sample (None: ``params.heading`` for every sample); the scales,
    drag and noise interval are shared. The filters of n > 1 samples are
    the same equations on the (5, n) filter state, as C++ sparse products
    (an Integrator fed by ``[A B] [x; w]``) rather than a dense
    LinearSystem of 5 n states.
    """

    def __init__(self, *, params: DrydenParams | None = None, seed=0,
                 n: int = 1, headings=None):
        super().__init__()
        n = check_width(n, "DrydenTurbulence")
        seed = check_seeds(seed, n, "DrydenTurbulence")
        params = DrydenParams() if params is None else params
        if headings is None:
            headings = [params.heading] * n
        check_vector("DrydenTurbulence.headings", list(headings), n, -10.0,
                     10.0, names=("one per sample",), unit="rad")
        headings = [float(h) for h in headings]
        self.params = params
        self.n = n
        self.scales = params.scales()
        A, B, C = dryden_state_space(self.scales)
        self._A, self._B = A, B
        b = DiagramBuilder()
        noise = b.AddNamedSystem("white_noise", SeededGaussianNoise(
            size=3, interval=params.noise_interval, seed=seed,
            stream=STREAMS["dryden"], n=n))
        scale = b.AddNamedSystem("noise_intensity", Gain(
            math.sqrt(WHITE_NOISE_INTENSITY / params.noise_interval), 3 * n))
        winds = [gust_to_wind_matrix(drag=params.drag, heading=h)
                 for h in headings]
        if n == 1:
            self._filters = b.AddNamedSystem(
                "dryden_filters", LinearSystem(A, B, C, np.zeros((3, 3))))
            filter_in = self._filters.get_input_port()
            gust = self._filters.get_output_port()
            to_wind = b.AddNamedSystem("gust_to_wind", MatrixGain(winds[0]))
        else:
            gust, filter_in = self._sparse_filters(b, A, B, C, n)
            # Each sample's 6x3 map, on component-major rows and columns.
            M = np.zeros((6 * n, 3 * n))
            for j, Mj in enumerate(winds):
                M[j::n, j::n] = Mj
            to_wind = b.AddNamedSystem("gust_to_wind", SparseMatrixGain(
                scipy.sparse.csc_matrix(M)))
        b.Connect(noise.get_output_port(), scale.get_input_port())
        b.Connect(scale.get_output_port(), filter_in)
        b.Connect(gust, to_wind.get_input_port())
        b.ExportOutput(to_wind.get_output_port(), "wind")
        b.ExportOutput(gust, "gust_velocity")
        b.BuildInto(self)

    def _sparse_filters(self, b, A, B, C, n):
        """The n samples' filters: x' = (A (x) I) x + (B (x) I) w, gust =
        (C (x) I) x on component-major rows; returns (gust port, the
        scaled-noise input port)."""
        eye = scipy.sparse.identity(n, format="csc")
        ns = A.shape[0]
        self._filters = b.AddNamedSystem("dryden_filters", Integrator(ns * n))
        mux = b.AddNamedSystem("dryden_filter_inputs",
                               Multiplexer([ns * n, 3 * n]))
        rates = b.AddNamedSystem("dryden_filter_rates", SparseMatrixGain(
            scipy.sparse.hstack([scipy.sparse.kron(A, eye),
                                 scipy.sparse.kron(B, eye)]).tocsc()))
        out = b.AddNamedSystem("dryden_gust", SparseMatrixGain(
            scipy.sparse.kron(C, eye).tocsc()))
        b.Connect(self._filters.get_output_port(), mux.get_input_port(0))
        b.Connect(mux.get_output_port(), rates.get_input_port())
        b.Connect(rates.get_output_port(), self._filters.get_input_port())
        b.Connect(self._filters.get_output_port(), out.get_input_port())
        return out.get_output_port(), mux.get_input_port(1)

    def stationary_covariance(self) -> np.ndarray:
        """Filter-state covariance P of A P + P A' + q B B' = 0."""
        return stationary_covariance(self._A, self._B)

    def SetStationaryState(self, context, rng) -> None:
        """Draws the filter state from its stationary distribution, in this
        diagram's ``context`` (a subsystem context of an enclosing
        diagram): ``rng`` a numpy Generator, at width n > 1 one per
        sample (each sample's draw is its Generator's, as alone)."""
        rngs = [rng] if self.n == 1 else list(rng)
        if len(rngs) != self.n:
            raise ValueError(f"DrydenTurbulence.SetStationaryState: "
                             f"{len(rngs)} generators for {self.n} samples")
        X = np.stack([stationary_state(self._A, self._B, r) for r in rngs],
                     axis=1)
        self.GetMutableSubsystemContext(self._filters, context) \
            .SetContinuousState(X.ravel())


def stationary_covariance(A, B) -> np.ndarray:
    """Filter-state covariance P of A P + P A' + q B B' = 0 (q = pi)."""
    return scipy.linalg.solve_continuous_lyapunov(
        A, -WHITE_NOISE_INTENSITY * B @ B.T)


def stationary_state(A, B, rng: np.random.Generator) -> np.ndarray:
    """A filter state drawn from the stationary distribution (one draw of
    ``rng`` per state)."""
    P = stationary_covariance(A, B)
    return np.linalg.cholesky(P + 1e-15 * np.eye(len(P))) @ \
        rng.standard_normal(len(P))
