"""Disturbances and faults that the mission diagram has no parameter for.

``MakeMissionDiagram(scenario)`` (drake_quad.mission.diagram) builds its wind
(Eq 3.26 only), its rotor mixer (one speed limit for all rotors) and its
CapsuleVision (enabled by the supervisor) through three factory hooks. The
campaigns need Dryden turbulence, a discrete gust, per-rotor limits and a
blind camera in that same diagram: :func:`mission_variant` returns the
hooks' keyword arguments for MakeMissionDiagram, in the worker process that
builds the diagram:

- ``SinusoidalWind(params=...)`` -> the same sinusoid plus Dryden turbulence
  and/or a 1-cosine gust, summed, on the same ``wind`` output;
- ``RotorMixer(params=...)`` -> :class:`PerRotorLimitMixer` (same ports);
- ``CapsuleVision.AddToBuilder(...)`` -> the same, with its ``enabled``
  input gated off during a time window (:class:`CameraBlackout`).

A test checks that the built diagram holds the substituted systems, so a
change of MakeMissionDiagram that bypasses the hooks fails loudly rather
than silently running without the fault. Caveat: MakeMissionDiagram wires the wind output to the backstepping
flight controller too (Section 4.2.5: known wind), so the flight controller
knows the Dryden and gust accelerations as it knows the sinusoid; the landing
ADRC does not.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder, LeafSystem
from pydrake.systems.primitives import Adder, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.plants.parameters import QuadrotorParams


@dataclass(frozen=True, kw_only=True)
class DiscreteGust:
    """MIL-F-8785C discrete gust, 1-cosine shape, as plant wind accelerations:
    v(t) = (V_m / 2) (1 - cos(2 pi (t - t0) / T)) for t0 <= t <= t0 + T,
    acceleration = drag * v along ``direction`` (unit x-y-z, world)."""
    # [s] start time; [s] length T; [m/s] peak gust speed V_m.
    start: float
    length: float = 2.0
    peak_speed: float = 3.0
    # [-] gust direction in the world frame (x, y, z).
    direction: tuple = (0.0, 1.0, 0.0)
    # [1/s] drag per unit mass (Table 6.1, Eq 3.18).
    drag: float = 0.3729

    def __post_init__(self):
        for name, lo in (("start", 0.0), ("length", 1e-3), ("peak_speed", 0.0),
                         ("drag", 0.0)):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v)
                    and v >= lo):
                raise ValueError(f"DiscreteGust.{name} = {v!r}; allowed "
                                 f"range: >= {lo}")
        if len(self.direction) != 3 or np.linalg.norm(self.direction) == 0:
            raise ValueError("DiscreteGust.direction must be a non-zero "
                             "3-vector")

    def wind(self, t) -> np.ndarray:
        """6 wind rows (phi, theta, psi, z, x, y) at time(s) t."""
        t = np.atleast_1d(np.asarray(t, float))
        tau = (t - self.start) / self.length
        v = np.where((tau >= 0) & (tau <= 1),
                     0.5 * self.peak_speed * (1 - np.cos(2 * np.pi * tau)),
                     0.0)
        d = np.asarray(self.direction, float) / np.linalg.norm(self.direction)
        out = np.zeros((6, t.size))
        out[3], out[4], out[5] = (self.drag * v * d[2], self.drag * v * d[0],
                                  self.drag * v * d[1])
        return out

    def trajectory(self) -> PiecewisePolynomial:
        ts = np.concatenate([[0.0], self.start + self.length
                             * np.linspace(0, 1, 41),
                             [self.start + self.length + 1.0]])
        ts = np.unique(np.maximum(ts, 0.0))
        return PiecewisePolynomial.FirstOrderHold(ts, self.wind(ts))


class CompositeWind(Diagram):
    """Eq 3.26 sinusoid + optional Dryden turbulence + optional 1-cosine gust.

    .. pydrake_system::

        name: CompositeWind
        output_ports:
        - wind

    ``wind`` (6): the sum, in the plant's wind-row order.
    """

    def __init__(self, *, params=None, dryden=None, gust: DiscreteGust | None = None):
        super().__init__()
        from drake_quad.campaigns.turbulence import DrydenTurbulence
        from drake_quad.plants.disturbances import SinusoidalWind
        b = DiagramBuilder()
        sine = b.AddNamedSystem("sinusoid", SinusoidalWind(params=params))
        ports = [sine.GetOutputPort("wind")]
        self.dryden = None
        if dryden is not None:
            self.dryden = b.AddNamedSystem("dryden",
                                           DrydenTurbulence(params=dryden))
            ports.append(self.dryden.GetOutputPort("wind"))
        if gust is not None:
            src = b.AddNamedSystem("gust", TrajectorySource(gust.trajectory()))
            ports.append(src.get_output_port(0))
        adder = b.AddNamedSystem("sum", Adder(len(ports), 6))
        for i, port in enumerate(ports):
            b.Connect(port, adder.get_input_port(i))
        b.ExportOutput(adder.get_output_port(), "wind")
        b.BuildInto(self)


class PerRotorLimitMixer(LeafSystem):
    """Eq 3.8 then Eq 3.7 with one speed limit per rotor.

    .. pydrake_system::

        name: PerRotorLimitMixer
        input_ports:
        - U_command
        output_ports:
        - U
        - rotor_speeds
        - Omega_r
        - saturated

    Same ports and meaning as :class:`drake_quad.plants.RotorMixer`; each
    squared speed is clipped to [0, limit_i^2] (plain clipping, no
    desaturation priority), ``limits`` [rad/s] per rotor.
    """

    def __init__(self, *, params: QuadrotorParams, limits):
        super().__init__()
        self._p = params
        self.limits = tuple(float(v) for v in limits)
        if len(self.limits) != 4 or min(self.limits) <= 0:
            raise ValueError(f"PerRotorLimitMixer.limits = {limits!r}; need 4 "
                             "positive speeds [rad/s]")
        self._U_cmd = self.DeclareVectorInputPort("U_command", 4)
        self.DeclareVectorOutputPort("U", 4, lambda c, o: o.SetFromVector(
            self._mix(c)[1]))
        self.DeclareVectorOutputPort("rotor_speeds", 4, lambda c, o:
                                     o.SetFromVector(self._mix(c)[0]))
        self.DeclareVectorOutputPort("Omega_r", 1, lambda c, o: o.SetAtIndex(
            0, self._mix(c)[2]))
        self.DeclareVectorOutputPort("saturated", 1, lambda c, o: o.SetAtIndex(
            0, self._mix(c)[3]))

    def _mix(self, context):
        U1, U2, U3, U4 = self._U_cmd.Eval(context).tolist()
        kf, km = self._p.k_f, self._p.k_m
        a, b, c = U1 / (4 * kf), 1 / (2 * kf), U4 / (4 * km)
        sq = [a + b * U3 + c, a - b * U2 - c, a - b * U3 + c, a + b * U2 - c]
        sat = 0.0
        for i, s in enumerate(sq):
            hi = self.limits[i] ** 2
            if s < 0 or s > hi:
                sat = 1.0
            sq[i] = min(max(s, 0.0), hi)
        w = [math.sqrt(s) for s in sq]
        U = [kf * sum(sq), kf * (sq[3] - sq[1]), kf * (sq[0] - sq[2]),
             km * (sq[0] - sq[1] + sq[2] - sq[3])]
        return w, U, -w[0] + w[1] - w[2] + w[3], sat


class CameraBlackout(LeafSystem):
    """Gates the camera's ``enabled`` signal off during [start, end).

    .. pydrake_system::

        name: CameraBlackout
        input_ports:
        - enabled_in
        output_ports:
        - enabled
    """

    def __init__(self, *, start: float, end: float):
        super().__init__()
        if not (math.isfinite(start) and end > start):
            raise ValueError(f"CameraBlackout: need start < end, got "
                             f"[{start!r}, {end!r})")
        self.start, self.end = float(start), float(end)
        self._in = self.DeclareVectorInputPort("enabled_in", 1)
        self.DeclareVectorOutputPort(
            "enabled", 1, lambda c, o: o.SetAtIndex(0, 0.0 if self.start
                                                   <= c.get_time() < self.end
                                                   else self._in.Eval(c)[0]),
            prerequisites_of_calc={self.time_ticket(),
                                   self._in.ticket()})


def mission_variant(*, dryden=None, gust: DiscreteGust | None = None,
                    rotor_limits=None, camera_blackout=None) -> dict:
    """Keyword arguments of MakeMissionDiagram that build the variant (see
    the module doc). ``rotor_limits``: 4 speeds [rad/s] or None;
    ``camera_blackout``: (start, end) [s] or None. Empty for the nominal
    mission."""
    from drake_quad.vision.capsule_vision import CapsuleVision
    hooks = {}
    if dryden is not None or gust is not None:
        hooks["wind_factory"] = lambda *, params=None: CompositeWind(
            params=params, dryden=dryden, gust=gust)
    if rotor_limits is not None:
        hooks["mixer_factory"] = lambda *, params=None, **kw: \
            PerRotorLimitMixer(params=params, limits=rotor_limits)
    if camera_blackout is not None:
        def vision_factory(builder, *, enabled_port=None, **kw):
            if enabled_port is not None:
                gate = builder.AddNamedSystem("camera_blackout", CameraBlackout(
                    start=camera_blackout[0], end=camera_blackout[1]))
                builder.Connect(enabled_port, gate.GetInputPort("enabled_in"))
                enabled_port = gate.GetOutputPort("enabled")
            return CapsuleVision.AddToBuilder(
                builder, enabled_port=enabled_port, **kw)
        hooks["vision_factory"] = vision_factory
    return hooks
