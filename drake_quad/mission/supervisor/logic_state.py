"""The mission logic's abstract state, its inputs and the pure helpers its
guards and reset maps share (thesis Fig 5.1: the decision block's memory).

Everything here is a frozen dataclass or a pure function of them, so the
logic can be tested and read without Drake plumbing; Drake only stores a
:class:`MissionState` (one sample) or the :class:`SampleStates` (a batch of
n samples) in the logic system's abstract state.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from drake_quad.control.landing_profile import LandingProfileParams
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.supervisor.params import (
    MissionPlan, SupervisorParams, landing_gamma, quintic)
from drake_quad.plants.parameters import QuadrotorParams

GRAVITY = QuadrotorParams().gravity  # [m/s^2]

# Indices of the 12-state (thesis order) the logic reads.
_Z, _ZD, _X, _XD, _Y, _YD = 6, 7, 8, 9, 10, 11


@dataclass(frozen=True, kw_only=True)
class MissionState:
    """The abstract state of the mission logic (small; never mutated)."""
    mode: Mode = Mode.IDLE
    t_enter: float = 0.0                # [s] when the current mode began
    # Dwell timers of the current mode's guards: ((guard name, since), ...).
    timers: tuple = ()
    phase: str = "deploy"               # "deploy" | "retrieve"
    index: int = 0                      # point index in the phase
    retries: int = 0                    # bounded retries at this point
    arrival_retries: int = 0            # holds of the current transfer
    search_index: int = 0
    aborting: bool = False
    approach_start: float = math.inf    # [s] when the current alignment began
    abort_reason: str = ""
    # Segment: p0 -> p1 (x, y, z) [m] from t0 over T [s]; landing: Eq 4.85.
    p0: tuple = (0.0, 0.0, 0.15)
    p1: tuple = (0.0, 0.0, 0.15)
    t0: float = 0.0
    T: float = 0.0
    landing: LandingProfileParams | None = None
    # Latest fresh capsule fix: (x, y, t_detection) or None.
    cap: tuple | None = None
    # Flare: (start time, U1 at the start) or None.
    flare: tuple | None = None
    log: tuple = ()                     # (Transition, ...)
    events: tuple = ()                  # ((t, kind, dict), ...)

    def __post_init__(self):
        if not isinstance(self.mode, Mode):
            object.__setattr__(self, "mode", Mode(self.mode))

    def __deepcopy__(self, memo):
        # Frozen and built from immutable parts (event payload dicts are
        # never changed after creation): Drake's copies may share it.
        return self


class SampleStates(tuple):
    """The n :class:`MissionState` of a batch, in sample order. Immutable
    (as each MissionState), so Drake's copies of the abstract state share
    it instead of walking the n states."""
    __slots__ = ()

    def __deepcopy__(self, memo):
        return self


@dataclass(frozen=True, kw_only=True)
class LogicInputs:
    """What the logic reads at one update: the state monitor's filtered
    state and the optional sensor inputs (None / invalid = disconnected)."""
    xf: tuple                           # filtered 12-state (thesis order)
    U1: float | None = None             # [N] applied collective thrust
    cap_valid: bool = False
    cap_age: float = math.inf           # [s]
    cap_p: tuple | None = None          # [m] capsule position (x, y, z) in W
    arm: tuple | None = None            # (stroke [m], rate [m/s])
    holding: bool | None = None

    @property
    def position(self) -> tuple:
        """(x, y, z) [m] filtered."""
        return self.xf[_X], self.xf[_Y], self.xf[_Z]

    @property
    def velocity(self) -> tuple:
        """(x', y', z') [m/s] filtered."""
        return self.xf[_XD], self.xf[_YD], self.xf[_ZD]


@dataclass(frozen=True)
class Transition:
    """One logged switch of the automaton."""
    t: float
    source: Mode
    target: Mode
    guard: str
    reason: str

    def as_dict(self) -> dict:
        return {"t": self.t, "from": self.source.name, "to": self.target.name,
                "guard": self.guard, "reason": self.reason}


@dataclass(frozen=True)
class Context:
    """The constant part of a guard's arguments: parameters and plan."""
    params: SupervisorParams
    plan: MissionPlan


def initial_state(plan: MissionPlan, params: SupervisorParams) -> MissionState:
    xyz = (*plan.base_xy, params.skid_height)
    return MissionState(p0=xyz, p1=xyz,
                        phase="deploy" if plan.deploy_points else "retrieve")


_FIELDS = {}


def replace(s, **kw):
    """``dataclasses.replace`` for MissionState and LogicInputs (frozen,
    no validation beyond MissionState's Mode coercion), without its
    per-call field walk: a copy of the fields with ``kw`` set. An unknown
    field is a TypeError, as there."""
    cls = type(s)
    names = _FIELDS.get(cls)
    if names is None:
        if cls not in (MissionState, LogicInputs):
            return dataclasses.replace(s, **kw)
        names = _FIELDS[cls] = frozenset(
            f.name for f in dataclasses.fields(cls))
    if not names.issuperset(kw):
        return dataclasses.replace(s, **kw)  # raises the TypeError
    new = object.__new__(cls)
    d = new.__dict__
    d.update(s.__dict__)
    d.update(kw)
    if cls is MissionState and not isinstance(d["mode"], Mode):
        d["mode"] = Mode(d["mode"])
    return new


def event(s: MissionState, t: float, kind: str, **data) -> MissionState:
    return replace(s, events=s.events + ((t, kind, data),))


def points(s: MissionState, plan: MissionPlan) -> tuple:
    return plan.deploy_points if s.phase == "deploy" else plan.retrieve_points


def setpoint_now(s: MissionState, t: float) -> tuple:
    """(x, y, z) [m] of the segment's value at ``t``."""
    val, _, _ = quintic(s.p0, s.p1, t - s.t0, s.T)
    return tuple(float(v) for v in val)


def segment(s: MissionState, inp: LogicInputs, p: SupervisorParams, t: float,
            target, *, from_current: bool = False) -> MissionState:
    """A quintic transfer from the current set-point (or the filtered
    position) to ``target`` (x, y, z); its time keeps the peak speeds and
    accelerations within the parameters (quintic peak speed 1.875 d / T,
    peak acceleration 5.77 d / T^2)."""
    if s.landing is not None or from_current:
        x, y, z = inp.position
        start = (x, y, z) if from_current else (s.p1[0], s.p1[1], z)
    else:
        start = setpoint_now(s, t)
    dh = math.hypot(target[0] - start[0], target[1] - start[1])
    dz = abs(target[2] - start[2])
    T = max(p.min_segment_time, 1.875 * dh / p.cruise_speed,
            1.875 * dz / p.climb_speed,
            math.sqrt(5.7735 * dh / p.max_acceleration),
            math.sqrt(5.7735 * dz / p.max_acceleration))
    return replace(s, landing=None, p0=tuple(start), p1=tuple(target), t0=t,
                   T=T)


def start_landing(s: MissionState, p: SupervisorParams, t: float,
                  offset=(0.0, 0.0)) -> MissionState:
    """Eq 4.85 from the set-point's altitude down to the final height."""
    x, y, alpha = setpoint_now(s, t)
    hold = (x + offset[0], y + offset[1], p.landing_final_height)
    return replace(s, p0=hold, p1=hold, t0=t, T=0.0,
                   landing=LandingProfileParams(
                       alpha=alpha, beta=p.landing_beta, c=p.landing_c,
                       gamma=landing_gamma(alpha, p.landing_final_height),
                       start_time=t))


def predicted_impact(inp: LogicInputs) -> tuple:
    """(x, y) where a capsule released now would land (drag-free fall from
    the filtered position with the filtered velocity)."""
    x, y, z = inp.position
    vx, vy, _ = inp.velocity
    t_fall = math.sqrt(2.0 * max(z, 0.0) / GRAVITY)
    return x + vx * t_fall, y + vy * t_fall


def thrust_ceiling(s: MissionState, p: SupervisorParams, t: float) -> float:
    """[N] The flare's ceiling on U1 at ``t``: linear from the U1 at the
    start down to ``flare_floor`` over ``flare_time`` (inf without a flare)."""
    if s.flare is None:
        return math.inf
    t0, u0 = s.flare
    a = min(1.0, max(0.0, (t - t0) / p.flare_time))
    return max(p.flare_floor, u0 + a * (p.flare_floor - u0))


def transition_dicts(s: MissionState) -> list[dict]:
    """The transition log of ``s`` as {"t", "from", "to", "guard",
    "reason"} dicts (mode and guard names)."""
    return [tr.as_dict() for tr in s.log]


def event_dicts(s: MissionState) -> list[dict]:
    """The recorded events of ``s`` (releases, ZOR checks, grasps) as
    {"t", "kind", ...} dicts."""
    return [dict(t=t, kind=k, **d) for (t, k, d) in s.events]


def held_at(s: MissionState, xyz) -> MissionState:
    """``s`` with its segment (the hold point) at ``xyz`` (m)."""
    xyz = tuple(float(v) for v in xyz)
    return replace(s, p0=xyz, p1=xyz)


__all__ = ["Context", "LogicInputs", "MissionState", "SampleStates",
           "Transition", "event_dicts", "held_at", "initial_state",
           "predicted_impact", "segment", "start_landing", "thrust_ceiling",
           "transition_dicts"]
