"""The numerical-fault guard of every simulation (simulate, mission,
campaigns): a Simulator monitor that stops a run whose state goes non-finite
or leaves a plausible envelope, with a named cause, instead of integrating
garbage."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np

from drake_quad.checks.ranges import check_range


@dataclass(frozen=True, kw_only=True)
class GuardLimits:
    """Envelope outside which a run is declared diverged."""
    # [m] |x|, |y| and z beyond this are a fly-away.
    position: float = 50.0
    # [m/s] any translational speed beyond this.
    velocity: float = 30.0
    # [rad] |phi| or |theta| beyond this (the vehicle has flipped).
    attitude: float = 1.2
    # [m] below this altitude the vehicle has gone through the ground.
    min_altitude: float = -0.5

    def __post_init__(self):
        for name in ("position", "velocity", "attitude"):
            check_range(f"GuardLimits.{name}", getattr(self, name), 0.0,
                        math.inf, lo_open=True)


class SimulationGuard:
    """A Simulator monitor that stops the run with a named numerical cause.

    ``state_of(root_context) -> 12-vector`` reads the plant state (thesis
    order). After ``simulator.AdvanceTo``, ``cause`` is None (no fault) or
    one of ``non_finite_state``, ``diverged_position``, ``diverged_velocity``,
    ``diverged_attitude``, ``below_ground``, with ``fault_time`` [s]. Run it
    with :func:`run_guarded` (:func:`run_samples` for several samples).
    """

    def __init__(self, *, state_of: Callable, limits: GuardLimits | None = None):
        self._state_of = state_of
        self.limits = GuardLimits() if limits is None else limits
        self.cause: str | None = None
        self.fault_time: float | None = None
        self.stop_reason: str | None = None

    def check(self, x) -> str | None:
        lim = self.limits
        # One sum is finite when every entry is (the common case, one C
        # call); an inf or nan entry, or finite ones whose sum overflows,
        # take the entry-wise test.
        if not math.isfinite(sum(x)) and \
                not all(math.isfinite(v) for v in x):
            return "non_finite_state"
        if max(abs(x[8]), abs(x[10]), abs(x[6])) > lim.position:
            return "diverged_position"
        if x[6] < lim.min_altitude:
            return "below_ground"
        if max(abs(x[7]), abs(x[9]), abs(x[11])) > lim.velocity:
            return "diverged_velocity"
        if max(abs(x[0]), abs(x[2])) > lim.attitude:
            return "diverged_attitude"
        return None


@dataclass(frozen=True)
class GuardResult:
    """How a guarded run ended."""
    # Named numerical fault (``SimulationGuard`` causes or
    # ``simulator_error: ...``), None for a clean run.
    cause: str | None
    # [s] time of the fault (None without one).
    fault_time: float | None
    # The ``on_step`` reason that ended the run early (None: it ran to
    # t_final or stopped on a fault).
    stop_reason: str | None
    # [s] simulated time reached.
    final_time: float


def flagged_samples(limits: GuardLimits, X) -> np.ndarray:
    """The samples (columns of the (12, N) states ``X``) that
    :meth:`SimulationGuard.check` may reject: its envelope, vectorised (the
    named cause comes from ``check`` itself); the batches' guard."""
    with np.errstate(invalid="ignore"):
        A = np.abs(X)
        ok = (np.isfinite(X).all(axis=0)
              & (np.maximum(np.maximum(A[8], A[10]), A[6]) <= limits.position)
              & (X[6] >= limits.min_altitude)
              & (np.maximum(np.maximum(A[7], A[9]), A[11]) <= limits.velocity)
              & (np.maximum(A[0], A[2]) <= limits.attitude))
    return ~ok


def run_samples(simulator, t_final: float, *, state_of: Callable,
                n: int = 1, on_step: Callable | None = None,
                freeze: Callable | None = None,
                limits: GuardLimits | None = None) -> list:
    """The one guarded run loop of every simulation (simulate, mission, the
    landing loop, every campaign kind), for a diagram of ``n`` samples
    (drake_quad.plants.width; n = 1: one simulation).

    ``AdvanceTo(t_final)`` under a monitor that, at every step and for
    every sample still running, applies the numerical guard
    (:meth:`SimulationGuard.check`: a fault ends the sample with its named
    cause) and then ``on_step(root_context, running) -> {j: reason}``
    (optional; ``running``: the (n,) flags of the samples still running):
    each sample it names ends there as a normal stop (e.g. ``"DONE"``).
    A sample that ends while others run is passed to ``freeze(j)`` (the
    diagram's ``sample_frozen`` flags); the run ends when every sample has.

    ``state_of(root_context)`` -> the plants' states, (12 n) component-major
    (the 12 states at n = 1). An integrator that throws ends every running
    sample with ``simulator_error: <first line>`` rather than raising; a
    non-finite final state is a fault too. Returns one :class:`GuardResult`
    per sample.
    """
    from pydrake.systems.framework import EventStatus
    limits = GuardLimits() if limits is None else limits
    guard = SimulationGuard(state_of=state_of, limits=limits)
    diagram = simulator.get_system()
    running = np.ones(n, dtype=bool)
    left = [n]
    cause, fault_time = [None] * n, [None] * n
    reason, final = [None] * n, [None] * n
    ok = EventStatus.Succeeded()  # one object for every clean step

    def end(j, t, *, why=None, fault=None):
        running[j] = False
        left[0] -= 1
        final[j], reason[j] = t, why
        if fault is not None:
            cause[j], fault_time[j] = fault, t
        if freeze is not None and left[0] > 0:
            freeze(j)

    def monitor(root_context):
        t = root_context.get_time()
        x = state_of(root_context)
        if n == 1:  # the single simulation's hot path: plain floats
            fault = guard.check(x.tolist() if hasattr(x, "tolist") else x)
            if fault is not None:
                end(0, t, fault=fault)
        else:
            X = np.asarray(x).reshape(12, n)
            for j in np.flatnonzero(flagged_samples(limits, X) & running):
                fault = guard.check(X[:, j].tolist())
                if fault is not None:
                    end(int(j), t, fault=fault)
        if on_step is not None and left[0] > 0:
            for j, why in (on_step(root_context, running) or {}).items():
                if running[j]:
                    end(int(j), t, why=why)
        if left[0] == 0:
            last = cause[0] or reason[0] if n == 1 else "all_samples_ended"
            return EventStatus.ReachedTermination(diagram, last)
        return ok

    simulator.set_monitor(monitor)
    context = simulator.get_context()
    try:
        simulator.AdvanceTo(t_final)  # initializes a fresh simulator
    except RuntimeError as e:
        msg = str(e).splitlines()[0][:200]
        for j in np.flatnonzero(running):
            end(int(j), context.get_time(), fault=f"simulator_error: {msg}")
    t = context.get_time()
    X = np.asarray(state_of(context), dtype=float).reshape(12, n)
    for j in np.flatnonzero(running):
        running[j] = False
        final[j] = t
        if not np.all(np.isfinite(X[:, j])):
            cause[j], fault_time[j] = "non_finite_state", t
    return [GuardResult(cause=cause[j], fault_time=fault_time[j],
                        stop_reason=reason[j], final_time=final[j])
            for j in range(n)]


def run_guarded(simulator, t_final: float, guard: SimulationGuard, *,
                on_step: Callable | None = None) -> GuardResult:
    """:func:`run_samples` of one simulation with ``guard``'s state and
    limits; ``on_step(root_context) -> str | None`` (a string stops the
    run there as a normal end). The outcome is also left on ``guard``
    (``cause``, ``fault_time``, ``stop_reason``)."""
    step = None
    if on_step is not None:
        def step(root_context, running):
            why = on_step(root_context)
            return None if why is None else {0: why}
    result, = run_samples(simulator, t_final, state_of=guard._state_of,
                          on_step=step, limits=guard.limits)
    guard.cause, guard.fault_time = result.cause, result.fault_time
    guard.stop_reason = result.stop_reason
    return result


def advance_guarded(simulator, guard: SimulationGuard, t_final: float) -> str | None:
    """:func:`run_guarded` returning only the named cause (None: clean)."""
    return run_guarded(simulator, t_final, guard).cause
