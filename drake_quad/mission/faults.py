"""The mission's faults and true-vehicle perturbations (``mission.faults``,
:class:`~drake_quad.mission.scenario.FaultSection`) wired into
MakeMissionDiagram. Faults are data; the systems here read the supervisor's
``mode`` port, so a fault keyed to a mode (``start_mode: DESCEND, delay:
1.0``) starts in the run itself, with no nominal pre-run:

- :func:`rotor_limits`: per-rotor speed limits for the one RotorMixer;
- :func:`AddWind`: Eq 3.26 sinusoid + Dryden turbulence + a 1-cosine gust
  (:class:`ModeTriggeredGust`), summed on one ``wind`` signal;
- :func:`GateCamera`: the camera's ``enabled`` held off
  (:class:`CameraBlackout`);
- :func:`SetFaultInitialState`: the plant's true mass, inertia and capsule
  mass (numeric parameters; the controllers keep the nominal model) and the
  Dryden filters' stationary initial state.

Caveat (as before the redesign): MakeMissionDiagram wires the wind to the
backstepping flight controller too (Section 4.2.5: known wind), so it knows
the Dryden and gust accelerations as it knows the sinusoid; the landing
ADRC does not.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem
from pydrake.systems.primitives import Adder

from drake_quad.mission.modes import Mode
from drake_quad.mission.scenario import (
    CameraBlackoutSection, FaultSection, GustSection, ModeTrigger)
from drake_quad.plants import QuadrotorParams, SinusoidalWind, WindParams
from drake_quad.plants.quadrotor import P
from drake_quad.plants.turbulence import DrydenParams, DrydenTurbulence
from drake_quad.scenario.sections import DrydenSection

_NOT_YET = math.inf


class _ModeTriggered(LeafSystem):
    """Base of the mode-keyed faults.

    .. pydrake_system::

        name: _ModeTriggered
        input_ports:
        - mode

    Remembers when the supervisor entered ``trigger.start_mode`` for the
    ``trigger.occurrence``-th time (``mode`` sampled every ``period``) and
    gives the time since the fault started, ``elapsed(context)`` (negative
    before); subclasses declare the outputs."""

    def __init__(self, trigger: ModeTrigger, period: float):
        super().__init__()
        self._target = float(int(Mode[trigger.start_mode]))
        self._occurrence = int(trigger.occurrence)
        self._delay = float(trigger.delay)
        self._mode = self.DeclareVectorInputPort("mode", 1)
        # [previous mode, entries so far, start time of the fault]
        self._xd = self.DeclareDiscreteState(
            BasicVector([-1.0, 0.0, _NOT_YET]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, state):
        prev, entries, start = context.get_discrete_state(self._xd) \
            .CopyToVector()
        mode = float(self._mode.Eval(context)[0])
        if mode == self._target and prev != self._target:
            entries += 1.0
            if entries == self._occurrence and start == _NOT_YET:
                start = context.get_time() + self._delay
        state.get_mutable_vector(self._xd).SetFromVector(
            [mode, entries, start])

    def start_time(self, context) -> float:
        """[s] when the fault starts (inf: not triggered yet)."""
        return float(context.get_discrete_state(self._xd).GetAtIndex(2))

    def elapsed(self, context) -> float:
        return context.get_time() - self.start_time(context)


class CameraBlackout(_ModeTriggered):
    """Holds the camera's ``enabled`` signal off for ``length`` seconds (None:
    to the end) from a supervisor mode on.

    .. pydrake_system::

        name: CameraBlackout
        input_ports:
        - mode
        - enabled_in
        output_ports:
        - enabled
    """

    def __init__(self, section: CameraBlackoutSection, period: float):
        super().__init__(section, period)
        self.length = (math.inf if section.length is None
                       else float(section.length))
        self._in = self.DeclareVectorInputPort("enabled_in", 1)
        self.DeclareVectorOutputPort("enabled", 1, self._calc)

    def _calc(self, context, out):
        tau = self.elapsed(context)
        blind = 0.0 <= tau < self.length
        out.SetAtIndex(0, 0.0 if blind else self._in.Eval(context)[0])


class ModeTriggeredGust(_ModeTriggered):
    """MIL-F-8785C 1-cosine discrete gust from a supervisor mode on, as the
    plant's wind accelerations: v(tau) = (V_m / 2)(1 - cos(2 pi tau / T)) for
    0 <= tau <= T, acceleration = drag * v along the unit ``direction``
    (Eq 3.18: the drag acts on the air-relative velocity).

    .. pydrake_system::

        name: ModeTriggeredGust
        input_ports:
        - mode
        output_ports:
        - wind

    ``wind`` (6): rows (phi, theta, psi, z, x, y); rotational rows zero.
    """

    def __init__(self, section: GustSection, period: float, *,
                 drag: float):
        super().__init__(section, period)
        d = np.asarray(section.direction, float)
        self.direction = d / np.linalg.norm(d)
        self.length, self.peak_speed = float(section.length), \
            float(section.peak_speed)
        self.drag = float(drag)
        self.DeclareVectorOutputPort("wind", 6, self._calc)

    def speed(self, tau: float) -> float:
        """[m/s] gust speed tau seconds after its start."""
        if not 0.0 <= tau <= self.length:
            return 0.0
        return 0.5 * self.peak_speed * (1.0 - math.cos(
            2.0 * math.pi * tau / self.length))

    def _calc(self, context, out):
        a = self.drag * self.speed(self.elapsed(context)) * self.direction
        out.SetFromVector([0.0, 0.0, 0.0, a[2], a[0], a[1]])


def rotor_limits(faults: FaultSection, quad: QuadrotorParams) -> tuple:
    """[rad/s] maximum speed of each rotor (RotorMixer ``limits``)."""
    return tuple(quad.max_rotor_speed * float(f)
                 for f in faults.rotor_limit_factors)


def dryden_params(section: DrydenSection) -> DrydenParams:
    return DrydenParams(wind_speed_20ft=section.wind_speed_20ft,
                        altitude=section.altitude,
                        min_advection_speed=section.min_advection_speed,
                        heading=section.heading)


def AddWind(builder, wind: WindParams | None, f: FaultSection, *, mode_port,
            period: float, drag: float, seed: int | None = None):
    """Adds the wind (Eq 3.26 ``wind`` params, None: no sinusoid) with the
    turbulence and gust of ``f``; returns its output port (6), or None for
    no wind. Only the sinusoid: one ``SinusoidalWind`` named ``wind``; with
    turbulence or a gust, ``wind_sinusoid``, ``wind_dryden``, ``wind_gust``
    summed by the Adder ``wind``. ``seed``: the Dryden white noise's
    seeded numpy stream (drake_quad.plants.noise); None: Drake's
    RandomSource."""
    ports = []
    if wind is not None:
        params = wind
        if f.turbulence is None and f.gust is None:
            wind = builder.AddNamedSystem("wind",
                                          SinusoidalWind(params=params))
            return wind.GetOutputPort("wind")
        sine = builder.AddNamedSystem("wind_sinusoid",
                                      SinusoidalWind(params=params))
        ports.append(sine.GetOutputPort("wind"))
    if f.turbulence is not None:
        dryden = builder.AddNamedSystem("wind_dryden", DrydenTurbulence(
            params=dryden_params(f.turbulence), seed=seed))
        ports.append(dryden.GetOutputPort("wind"))
    if f.gust is not None:
        gust = builder.AddNamedSystem("wind_gust", ModeTriggeredGust(
            f.gust, period, drag=drag))
        builder.Connect(mode_port, gust.GetInputPort("mode"))
        ports.append(gust.GetOutputPort("wind"))
    if not ports:
        return None
    adder = builder.AddNamedSystem("wind", Adder(len(ports), 6))
    for i, port in enumerate(ports):
        builder.Connect(port, adder.get_input_port(i))
    return adder.get_output_port()


def GateCamera(builder, faults: FaultSection, *, enabled_port, mode_port,
               period: float):
    """The camera's ``enabled`` port after the blackout fault (unchanged
    without one)."""
    if faults.camera_blackout is None:
        return enabled_port
    gate = builder.AddNamedSystem("camera_blackout", CameraBlackout(
        faults.camera_blackout, period))
    builder.Connect(mode_port, gate.GetInputPort("mode"))
    builder.Connect(enabled_port, gate.GetInputPort("enabled_in"))
    return gate.GetOutputPort("enabled")


def turbulence_shared(a, b) -> bool:
    """Whether two turbulence sections (or None) can fly one batch's Dryden
    filters: both off, or the same wind speed, altitude and advection speed
    (the heading and the initial state are each sample's own)."""
    if a is None or b is None:
        return a is None and b is None
    return (a.wind_speed_20ft, a.altitude, a.min_advection_speed) == (
        b.wind_speed_20ft, b.altitude, b.min_advection_speed)


def true_parameters(nominal: np.ndarray, faults: FaultSection,
                    capsule_mass: float) -> np.ndarray:
    """The plant's numeric parameters of the true vehicle: masses m0, m1 and
    inertias scaled, the capsule ``capsule_mass_factor`` times its declared
    mass (added to m1, the with-capsule mass)."""
    p = np.array(nominal, float)
    for s in ("0", "1"):
        p[P["m" + s]] *= faults.mass_factor
        for axis, k in zip("xyz", faults.inertia_factors):
            p[P[f"I{axis}{axis}" + s]] *= k
    p[P["m1"]] += (faults.capsule_mass_factor - 1.0) * capsule_mass
    return p


def SetFaultInitialState(diagram, context, f: FaultSection) -> None:
    """True plant parameters and the Dryden filters' stationary state (from
    ``f.turbulence.state_seed``) in ``context``."""
    plant = diagram.GetSubsystemByName("plant")
    cfg = plant.config()
    plant.GetMyMutableContextFromRoot(context).get_mutable_numeric_parameter(
        0).SetFromVector(true_parameters(cfg.parameter_vector(), f,
                                         cfg.capsule.mass))
    t = f.turbulence
    if t is not None and diagram.HasSubsystemNamed("wind_dryden"):
        dryden = diagram.GetSubsystemByName("wind_dryden")
        dryden.SetStationaryState(dryden.GetMyMutableContextFromRoot(context),
                                  np.random.default_rng(t.state_seed))


__all__ = ["AddWind", "CameraBlackout", "GateCamera", "ModeTriggeredGust",
           "SetFaultInitialState", "dryden_params", "rotor_limits",
           "true_parameters", "turbulence_shared"]
