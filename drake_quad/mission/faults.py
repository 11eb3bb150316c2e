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

Each has a batch width ``n`` (drake_quad.plants.width): the faults are
then one section per sample (or one shared), and every sample gets its own
rotor limits, parameters, Dryden heading, noise stream and initial state,
gust and camera blackout, keyed to its own supervisor mode.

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

from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.scenario import (
    CameraBlackoutSection, FaultSection, GustSection, ModeTrigger)
from drake_quad.plants import QuadrotorParams, SinusoidalWind, WindParams
from drake_quad.plants.quadrotor import P
from drake_quad.plants.turbulence import DrydenParams, DrydenTurbulence
from drake_quad.plants.width import check_width, flat, rows
from drake_quad.scenario.sections import DrydenSection

_NOT_YET = math.inf


def fault_sections(f, n: int, what: str = "faults") -> list:
    """``n`` per-sample sections of ``f``: one section shared (any n) or a
    sequence of n (one per sample), else ValueError naming ``what``."""
    if isinstance(f, (list, tuple)):
        if len(f) != n:
            raise ValueError(f"{what}: {len(f)} sections for {n} samples; "
                             "allowed: one shared or one per sample")
        return list(f)
    return [f] * n


def _pick(cond, a, b):
    """``a`` where ``cond`` else ``b``, on Python bools (floats) or
    boolean arrays (rows)."""
    if isinstance(cond, np.ndarray):
        return np.where(cond, a, b)
    return a if cond else b


def _row(values: list, n: int):
    """One float (n = 1) or an (n,) array of per-sample ``values``."""
    return float(values[0]) if n == 1 else np.asarray(values, dtype=float)


class _ModeTriggered(LeafSystem):
    """Base of the mode-keyed faults.

    .. pydrake_system::

        name: _ModeTriggered
        input_ports:
        - mode

    Remembers when the supervisor entered ``trigger.start_mode`` for the
    ``trigger.occurrence``-th time (``mode`` sampled every ``period``) and
    gives the time since the fault started, ``elapsed(context)`` (negative
    before); subclasses declare the outputs.

    Width ``n`` (drake_quad.plants.width): ``mode`` (n), one trigger per
    sample (``triggers`` a sequence of n; None: that sample's fault never
    starts), the state (3 n) component-major; ``elapsed`` gives (n,)
    rows."""

    def __init__(self, triggers: ModeTrigger | list, period: float,
                 n: int = 1):
        super().__init__()
        self.n = n = check_width(n, type(self).__name__)
        triggers = fault_sections(triggers, n, f"{type(self).__name__}")
        # A sample without the fault waits for a mode that never comes.
        self._target = _row([math.nan if t is None else float(int(
            Mode[t.start_mode])) for t in triggers], n)
        self._occurrence = _row([1 if t is None else int(t.occurrence)
                                 for t in triggers], n)
        self._delay = _row([0.0 if t is None else float(t.delay)
                            for t in triggers], n)
        self._mode = self.DeclareVectorInputPort("mode", n)
        # [previous mode, entries so far, start time of the fault]
        self._xd = self.DeclareDiscreteState(BasicVector(np.repeat(
            [-1.0, 0.0, _NOT_YET], n)))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._update)

    def _update(self, context, state):
        n = self.n
        prev, entries, start = rows(
            context.get_discrete_state(self._xd).get_value(), 3, n)
        mode = rows(self._mode.Eval(context), 1, n)[0]
        target = self._target
        entered = (mode == target) & (prev != target)
        entries = entries + entered
        start = _pick(entered & (entries == self._occurrence)
                      & (start == _NOT_YET),
                      context.get_time() + self._delay, start)
        state.get_mutable_vector(self._xd).SetFromVector(
            flat([mode, entries, start]))

    def start_time(self, context):
        """[s] when the fault starts (inf: not triggered yet); (n,) rows
        at n > 1."""
        return rows(context.get_discrete_state(self._xd).get_value(), 3,
                    self.n)[2]

    def elapsed(self, context):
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

    Width ``n``: ``mode``, ``enabled_in`` and ``enabled`` n entries;
    ``sections`` one per sample (None: that sample's camera is never
    blinded, ``enabled`` = ``enabled_in``).
    """

    def __init__(self, sections: CameraBlackoutSection | list,
                 period: float, n: int = 1):
        super().__init__(sections, period, n)
        self.length = _row([
            math.inf if s is None or s.length is None else float(s.length)
            for s in fault_sections(sections, self.n, "CameraBlackout")],
            self.n)
        self._in = self.DeclareVectorInputPort("enabled_in", self.n)
        self.DeclareVectorOutputPort("enabled", self.n, self._calc)

    def _calc(self, context, out):
        tau = self.elapsed(context)
        blind = (0.0 <= tau) & (tau < self.length)
        enabled = self._in.Eval(context)
        if self.n == 1:
            out.SetAtIndex(0, 0.0 if blind else enabled[0])
        else:
            out.SetFromVector(np.where(blind, 0.0, enabled))


def gust_speed(tau, length, peak):
    """[m/s] the 1-cosine gust speed tau seconds after its start: floats,
    or (n,) rows (one gust per sample)."""
    if isinstance(tau, float):
        if not 0.0 <= tau <= length:
            return 0.0
        return 0.5 * peak * (1.0 - math.cos(2.0 * math.pi * tau / length))
    inside = (tau >= 0.0) & (tau <= length)
    tau = np.where(inside, tau, 0.0)
    return np.where(inside, 0.5 * peak * (1.0 - np.cos(
        2.0 * math.pi * tau / length)), 0.0)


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

    Width ``n``: ``mode`` (n) and ``wind`` (6 n, component-major);
    ``sections`` one per sample (None: that sample has no gust); ``drag``
    shared.
    """

    def __init__(self, sections: GustSection | list, period: float, *,
                 drag: float, n: int = 1):
        super().__init__(sections, period, n)
        sections = fault_sections(sections, self.n, "ModeTriggeredGust")
        d = [np.asarray([1.0, 0.0, 0.0] if g is None else g.direction, float)
             for g in sections]
        d = np.stack([v / np.linalg.norm(v) for v in d], axis=1)  # (3, n)
        self.direction = d[:, 0] if self.n == 1 else d
        self.length = _row([1.0 if g is None else float(g.length)
                            for g in sections], self.n)
        self.peak_speed = _row([0.0 if g is None else float(g.peak_speed)
                                for g in sections], self.n)
        self.drag = float(drag)
        self.DeclareVectorOutputPort("wind", 6 * self.n, self._calc)

    def speed(self, tau):
        """[m/s] gust speed tau seconds after its start ((n,) rows at
        n > 1)."""
        return gust_speed(tau, self.length, self.peak_speed)

    def _calc(self, context, out):
        a = self.drag * self.speed(self.elapsed(context)) * self.direction
        zero = 0.0 * a[0]
        out.SetFromVector(flat([zero, zero, zero, a[2], a[0], a[1]]))


def rotor_limits(faults: FaultSection | list,
                 quad: QuadrotorParams) -> tuple:
    """[rad/s] maximum speed of each rotor (RotorMixer ``limits``): 4
    speeds of one FaultSection, or for a sequence of sections one such
    tuple per sample."""
    if isinstance(faults, (list, tuple)):
        return tuple(rotor_limits(f, quad) for f in faults)
    return tuple(quad.max_rotor_speed * float(f)
                 for f in faults.rotor_limit_factors)


def dryden_params(section: DrydenSection) -> DrydenParams:
    return DrydenParams(wind_speed_20ft=section.wind_speed_20ft,
                        altitude=section.altitude,
                        min_advection_speed=section.min_advection_speed,
                        heading=section.heading)


def _shared_turbulence(sections: list):
    """The turbulence sections of the samples (all None, or all set and
    :func:`turbulence_shared`), else ValueError."""
    turb = [f.turbulence for f in sections]
    if any(not turbulence_shared(t, turb[0]) for t in turb):
        raise ValueError("faults.turbulence: every sample of a batch needs "
                         "turbulence with the same wind speed, altitude and "
                         "advection (or none); the heading and state_seed "
                         "are each sample's own")
    return turb


def AddWind(builder, wind: WindParams | None, f: FaultSection | list, *,
            mode_port, period: float, drag: float, seed=0, n: int = 1):
    """Adds the wind (Eq 3.26 ``wind`` params, None: no sinusoid) with the
    turbulence and gust of ``f``; returns its output port (6 n), or None
    for no wind. Only the sinusoid: one ``SinusoidalWind`` named ``wind``;
    with turbulence or a gust, ``wind_sinusoid``, ``wind_dryden``,
    ``wind_gust`` summed by the Adder ``wind``. ``seed``: the Dryden white
    noise's seeded numpy stream (drake_quad.plants.noise).

    Width ``n``: ``f`` one FaultSection shared or one per sample, ``seed``
    one int per sample, ``mode_port`` (n) the supervisor's modes; each
    sample has its own Dryden heading, noise stream and gust (a sample
    without a gust gets none); the sinusoid and the Dryden scales are
    shared (:func:`turbulence_shared`)."""
    n = check_width(n, "AddWind")
    sections = fault_sections(f, n)
    turb = _shared_turbulence(sections)
    gusts = [s.gust for s in sections]
    has_turb = turb[0] is not None
    has_gust = any(g is not None for g in gusts)
    ports = []
    if wind is not None:
        params = wind
        if not has_turb and not has_gust:
            wind = builder.AddNamedSystem("wind", SinusoidalWind(
                params=params, n=n))
            return wind.GetOutputPort("wind")
        sine = builder.AddNamedSystem("wind_sinusoid", SinusoidalWind(
            params=params, n=n))
        ports.append(sine.GetOutputPort("wind"))
    if has_turb:
        dryden = builder.AddNamedSystem("wind_dryden", DrydenTurbulence(
            params=dryden_params(turb[0]), seed=seed, n=n,
            headings=[t.heading for t in turb]))
        ports.append(dryden.GetOutputPort("wind"))
    if has_gust:
        gust = builder.AddNamedSystem("wind_gust", ModeTriggeredGust(
            gusts if n > 1 else gusts[0], period, drag=drag, n=n))
        builder.Connect(mode_port, gust.GetInputPort("mode"))
        ports.append(gust.GetOutputPort("wind"))
    if not ports:
        return None
    adder = builder.AddNamedSystem("wind", Adder(len(ports), 6 * n))
    for i, port in enumerate(ports):
        builder.Connect(port, adder.get_input_port(i))
    return adder.get_output_port()


def GateCamera(builder, faults: FaultSection | list, *, enabled_port,
               mode_port, period: float, n: int = 1):
    """The camera's ``enabled`` port after the blackout fault (unchanged
    without one). Width ``n``: ``faults`` one FaultSection shared or one
    per sample (a sample without a blackout passes ``enabled`` through),
    the ports n entries."""
    n = check_width(n, "GateCamera")
    blackouts = [f.camera_blackout for f in fault_sections(faults, n)]
    if all(b is None for b in blackouts):
        return enabled_port
    gate = builder.AddNamedSystem("camera_blackout", CameraBlackout(
        blackouts if n > 1 else blackouts[0], period, n=n))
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


def check_turbulence_shared(a, b, where: str) -> None:
    """ValueError naming ``where`` unless turbulence sections ``a`` (a
    sample's) and ``b`` (the batch's first) can fly one batch
    (:func:`turbulence_shared`)."""
    if not turbulence_shared(a, b):
        raise ValueError(f"{where}.faults.turbulence (speed, altitude, "
                         "advection) differs from the batch's first sample's; "
                         "a batch shares it")


def true_parameters(nominal: np.ndarray, faults: FaultSection | list,
                    capsule_mass: float) -> np.ndarray:
    """The plant's numeric parameters of the true vehicle: masses m0, m1 and
    inertias scaled, the capsule ``capsule_mass_factor`` times its declared
    mass (added to m1, the with-capsule mass). For a sequence of n
    FaultSections: (31, n), one column per sample (the plant's
    ``SetParameters`` at width n)."""
    if isinstance(faults, (list, tuple)):
        return np.stack([true_parameters(nominal, f, capsule_mass)
                         for f in faults], axis=1)
    p = np.array(nominal, float)
    for s in ("0", "1"):
        p[P["m" + s]] *= faults.mass_factor
        for axis, k in zip("xyz", faults.inertia_factors):
            p[P[f"I{axis}{axis}" + s]] *= k
    p[P["m1"]] += (faults.capsule_mass_factor - 1.0) * capsule_mass
    return p


def SetFaultInitialState(diagram, context,
                         f: FaultSection | list) -> None:
    """True plant parameters and the Dryden filters' stationary state (from
    ``state_seed``) in ``context``. Width n (the plant's): ``f`` one
    FaultSection shared or one per sample, each sample's parameters and
    filter state its own."""
    plant = diagram.GetSubsystemByName("plant")
    n = plant.n
    sections = fault_sections(f, n)
    cfg = plant.config()
    plant.SetParameters(
        plant.GetMyMutableContextFromRoot(context),
        true_parameters(cfg.parameter_vector(),
                        sections if n > 1 else sections[0],
                        cfg.capsule.mass))
    turb = [s.turbulence for s in sections]
    if turb[0] is not None and diagram.HasSubsystemNamed("wind_dryden"):
        dryden = diagram.GetSubsystemByName("wind_dryden")
        rngs = [np.random.default_rng(t.state_seed) for t in turb]
        dryden.SetStationaryState(dryden.GetMyMutableContextFromRoot(context),
                                  rngs[0] if n == 1 else rngs)


__all__ = ["AddWind", "CameraBlackout", "GateCamera", "ModeTriggeredGust",
           "SetFaultInitialState", "check_turbulence_shared", "dryden_params",
           "fault_sections",
           "gust_speed", "rotor_limits", "true_parameters",
           "turbulence_shared"]
