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
    with :func:`run_guarded`.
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

    def Attach(self, simulator, on_step: Callable | None = None) -> None:
        """Installs the monitor. ``on_step(root_context) -> str | None``
        (optional) runs after the numerical check at every step; a string
        stops the run there as a normal end (e.g. ``"DONE"``)."""
        from pydrake.systems.framework import EventStatus
        diagram = simulator.get_system()
        self.stop_reason = None
        ok = EventStatus.Succeeded()  # one object for every clean step

        def monitor(root_context):
            x = self._state_of(root_context)
            cause = self.check(x.tolist() if hasattr(x, "tolist") else x)
            if cause is not None:
                self.cause, self.fault_time = cause, root_context.get_time()
                return EventStatus.ReachedTermination(diagram, cause)
            if on_step is not None:
                reason = on_step(root_context)
                if reason is not None:
                    self.stop_reason = reason
                    return EventStatus.ReachedTermination(diagram, reason)
            return ok

        simulator.set_monitor(monitor)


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


def run_guarded(simulator, t_final: float, guard: SimulationGuard, *,
                on_step: Callable | None = None) -> GuardResult:
    """The one guarded simulation loop (simulate, mission, campaigns):
    ``AdvanceTo(t_final)`` with ``guard``'s
    monitor (and ``on_step``, see :meth:`SimulationGuard.Attach`). An
    integrator that throws is recorded as ``simulator_error: <first line>``
    rather than raised; a non-finite final state is a fault too."""
    guard.Attach(simulator, on_step)
    context = simulator.get_context()
    try:
        simulator.AdvanceTo(t_final)  # initializes a fresh simulator
    except RuntimeError as e:
        msg = str(e).splitlines()[0][:200]
        guard.cause = guard.cause or f"simulator_error: {msg}"
        guard.fault_time = context.get_time()
    x = np.asarray(guard._state_of(context))
    if guard.cause is None and not np.all(np.isfinite(x)):
        guard.cause, guard.fault_time = "non_finite_state", context.get_time()
    return GuardResult(cause=guard.cause, fault_time=guard.fault_time,
                       stop_reason=guard.stop_reason,
                       final_time=context.get_time())


def advance_guarded(simulator, guard: SimulationGuard, t_final: float) -> str | None:
    """:func:`run_guarded` returning only the named cause (None: clean)."""
    return run_guarded(simulator, t_final, guard).cause
