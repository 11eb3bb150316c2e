"""The numerical-fault guard of every simulation (simulate, mission,
campaigns): a Simulator monitor that stops a run whose state goes non-finite
or leaves a plausible envelope, with a named cause, instead of integrating
garbage."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable

import numpy as np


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
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                raise ValueError(f"GuardLimits.{name} = {v!r}; allowed range: "
                                 "(0, inf)")


class SimulationGuard:
    """A Simulator monitor that stops the run with a named numerical cause.

    ``state_of(root_context) -> 12-vector`` reads the plant state (thesis
    order). After ``simulator.AdvanceTo``, ``cause`` is None (no fault) or
    one of ``non_finite_state``, ``diverged_position``, ``diverged_velocity``,
    ``diverged_attitude``, ``below_ground``, with ``fault_time`` [s].
    """

    def __init__(self, *, state_of: Callable, limits: GuardLimits | None = None):
        self._state_of = state_of
        self.limits = GuardLimits() if limits is None else limits
        self.cause: str | None = None
        self.fault_time: float | None = None

    def check(self, x) -> str | None:
        lim = self.limits
        if not all(math.isfinite(v) for v in x):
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

    def Attach(self, simulator) -> None:
        from pydrake.systems.framework import EventStatus
        diagram = simulator.get_system()

        def monitor(root_context):
            x = self._state_of(root_context)
            cause = self.check(x.tolist() if hasattr(x, "tolist") else x)
            if cause is None:
                return EventStatus.Succeeded()
            self.cause, self.fault_time = cause, root_context.get_time()
            return EventStatus.ReachedTermination(diagram, cause)

        simulator.set_monitor(monitor)


def advance_guarded(simulator, guard: SimulationGuard, t_final: float) -> str | None:
    """``AdvanceTo(t_final)`` under ``guard``; returns the named cause of an
    early stop (guard fault, or ``simulator_error: ...`` when the integrator
    throws) or None when the run reached ``t_final`` cleanly."""
    guard.Attach(simulator)
    try:
        simulator.AdvanceTo(t_final)
    except RuntimeError as e:
        msg = str(e).splitlines()[0][:200]
        guard.cause = guard.cause or f"simulator_error: {msg}"
        guard.fault_time = simulator.get_context().get_time()
    x = np.asarray(guard._state_of(simulator.get_context()))
    if guard.cause is None and not np.all(np.isfinite(x)):
        guard.cause = "non_finite_state"
    return guard.cause
