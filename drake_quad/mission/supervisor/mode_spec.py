"""The mission automaton of thesis Figs 5.2 (deployment) and 5.3 (retrieval)
as one table: :data:`MODE_SPEC` gives every :class:`Mode` its controller,
camera, arm, gripper, thrust ceiling, on-ground flag and guards.

A :class:`Guard` is a condition on (abstract state, inputs, parameters, t)
that must hold for its own dwell (a ``SupervisorParams`` field; the dwell
time of the switched-system argument of 5.2: a switch happens only once the
transients of the previous mode have died out), and its exits: branches on
the discrete state, each with a target mode and a reset map that also
writes the logged reason. Timeouts are guards of kind ``"timeout"``; the
first guard (in table order) that fires switches. Every output of the
set-point generator and every mode set used elsewhere is read from here.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable

from drake_quad.mission.supervisor import guards as g
from drake_quad.mission.supervisor import resets as r
from drake_quad.mission.supervisor.modes import ControllerMode, Mode
from drake_quad.mission.supervisor.params import SupervisorParams

FL, ADRC, OFF = (ControllerMode.FLIGHT, ControllerMode.LANDING_ADRC,
                 ControllerMode.MOTORS_OFF)


@dataclass(frozen=True)
class Exit:
    """One edge: taken when the guard fires and ``when`` (discrete state
    only; None = otherwise) holds."""
    target: Mode
    reset: Callable
    when: Callable | None = None
    label: str = ""                     # the branch, for the drawing
    aborts: bool = False                # this exit starts an abort


@dataclass(frozen=True)
class Guard:
    name: str                           # unique in the mode: keys its timer
    condition: Callable
    exits: tuple
    dwell: str | None = None            # SupervisorParams field [s]
    kind: str = "guard"                 # "guard" | "timeout"
    # Applied when the guard fires, before the exits are chosen (a check
    # whose result is logged as an event, e.g. the ZOR check).
    record: Callable | None = None


@dataclass(frozen=True)
class ModeSpec:
    controller: ControllerMode
    guards: tuple = ()
    camera: bool = False                # camera renders (5.2.2)
    arm_extended: bool = False          # arm at arm_extend_stroke
    gripper_open: bool = False
    release: bool = False               # release output high (5.2.1)
    on_ground: bool = False             # resting on the skids: motors off
    # The flare's thrust ceiling applies (end of a descent).
    flare: bool = False
    # Final approach: fixes below refine_min_altitude are ignored (the cap
    # fills the near field, where cm of altitude error scale the fix).
    final_approach: bool = False
    # Resting at base between or after sorties (reload / unload served).
    at_base: bool = False
    frame: bool = False                 # a camera frame is saved on entry
    # In-mode update, every step before the guards (the set-point
    # refinement from fresh vision fixes).
    during: Callable | None = None
    # A transit leg: with the mission's ``transit`` enabled the supervisor
    # selects TRANSIT_LQR (TV-LQR along the optimised leg) instead.
    transit: bool = False

    @property
    def terminal(self) -> bool:
        return not self.guards


def _exit(target, reset, when=None, label="", aborts=False):
    return Exit(target=target, reset=reset, when=when, label=label,
                aborts=aborts)


def _arrival_timeout(mode: Mode, what: str) -> Guard:
    """Segment timeout of a transfer: hold and retry (bounded), then abort."""
    return Guard("timeout", g.segment_timed_out, kind="timeout", exits=(
        _exit(mode, r.hold_and_retry, g.arrival_retries_left,
              "hold, retry"),
        _exit(Mode.RETURN_TO_BASE, r.abort_in_flight(f"{what} timeout"),
              label="abort", aborts=True)))


def _retry_or_abort(name, condition, reason, then_target, then, *,
                    on_ground=False, kind="timeout"):
    abort_to = Mode.RETRACT if on_ground else Mode.RETURN_TO_BASE
    return Guard(name, condition, kind=kind, exits=(
        _exit(then_target, r.retry(reason, then), g.retries_left, "retry"),
        _exit(abort_to, r.retries_used_up(reason, on_ground=on_ground),
              label="retries used up: abort", aborts=True)))


def _landed_exits(word):
    return (_exit(Mode.ABORTED, r.landed(word), g.aborting, "aborting"),
            _exit(Mode.ON_GROUND, r.landed(word), g.more_sorties,
                  "more sorties"),
            _exit(Mode.DONE, r.landed(word), label="mission complete"))


_FOUND = g.fresh_fix
_ARRIVED = g.arrived()
_ARRIVED_Z = g.arrived(xy=False)

MODE_SPEC: dict[Mode, ModeSpec] = {
    Mode.IDLE: ModeSpec(OFF, on_ground=True, guards=(
        Guard("start", g.elapsed("start_delay"), exits=(
            _exit(Mode.TAKEOFF, r.takeoff("start")),)),)),
    Mode.TAKEOFF: ModeSpec(FL, guards=(
        Guard("arrived", _ARRIVED_Z, dwell="arrive_dwell", exits=(
            _exit(Mode.RETURN_TO_BASE,
                  r.return_to_base("climbed; aborting to base"), g.aborting,
                  "aborting"),
            _exit(Mode.FLY_TO_SURVEY, r.fly_to_survey(
                "cruise altitude reached"), g.deploying, "deploy"),
            _exit(Mode.FLY_TO_STORED, r.fly_to_stored(
                "cruise altitude reached"), label="retrieve"))),
        _arrival_timeout(Mode.TAKEOFF, "take-off"))),
    Mode.FLY_TO_SURVEY: ModeSpec(FL, transit=True, guards=(
        Guard("arrived", g.arrived(xy_tolerance="survey_xy_tolerance"),
              dwell="arrive_dwell", exits=(
            _exit(Mode.ALTITUDE_ADJUST, r.to_release_height),)),
        _arrival_timeout(Mode.FLY_TO_SURVEY, "fly-to-survey"))),
    Mode.ALTITUDE_ADJUST: ModeSpec(FL, guards=(
        Guard("arrived", g.arrived(
            xy_tolerance="release_height_xy_tolerance"),
            dwell="arrive_dwell", exits=(
                _exit(Mode.HOVER_RELEASE, r.at_release_height),)),
        _arrival_timeout(Mode.ALTITUDE_ADJUST, "altitude-adjust"))),
    Mode.HOVER_RELEASE: ModeSpec(ADRC, guards=(
        Guard("release window", g.release_window, exits=(
            _exit(Mode.RELEASE, r.release),)),
        Guard("no release window", g.no_release_window, kind="timeout",
              exits=(_exit(Mode.RETURN_TO_BASE,
                           r.abort_in_flight(r.no_release_reason),
                           label="abort", aborts=True),)))),
    Mode.RELEASE: ModeSpec(ADRC, gripper_open=True, release=True, guards=(
        Guard("released", g.elapsed("release_dwell"), exits=(
            _exit(Mode.CLIMB, r.climb("capsule released")),)),)),
    Mode.CLIMB: ModeSpec(FL, guards=(
        Guard("arrived", _ARRIVED_Z, dwell="arrive_dwell", exits=(
            _exit(Mode.RETURN_TO_BASE,
                  r.return_to_base("climbed; aborting to base"), g.aborting,
                  "aborting"),
            _exit(Mode.RETURN_TO_BASE, r.sortie_done, label="sortie done"))),
        _arrival_timeout(Mode.CLIMB, "climb"))),
    Mode.RETURN_TO_BASE: ModeSpec(FL, transit=True, guards=(
        Guard("arrived", _ARRIVED, dwell="arrive_dwell", exits=(
            _exit(Mode.LAND, r.land("at base; landing along Eq 4.85")),)),
        # Nothing safer to do than land where it is.
        Guard("timeout", g.segment_timed_out, kind="timeout", exits=(
            _exit(Mode.LAND, r.land("return timeout; landing in place"),
                  label="land in place"),)))),
    Mode.LAND: ModeSpec(ADRC, flare=True, guards=(
        Guard("touchdown", g.touchdown, dwell="touchdown_dwell",
              exits=_landed_exits("touchdown")),
        Guard("landing timeout", g.landing_timed_out, kind="timeout",
              exits=_landed_exits("landing timeout")))),
    Mode.ON_GROUND: ModeSpec(OFF, on_ground=True, at_base=True, guards=(
        Guard("rested", g.elapsed("ground_dwell"), exits=(
            _exit(Mode.TAKEOFF, r.next_sortie),)),)),
    Mode.FLY_TO_STORED: ModeSpec(FL, transit=True, guards=(
        Guard("arrived", g.arrived(xy_tolerance="stored_xy_tolerance"),
              dwell="arrive_dwell", exits=(
            _exit(Mode.HOVER_CAMERA, r.at_stored_point),)),
        _arrival_timeout(Mode.FLY_TO_STORED, "fly-to-stored"))),
    Mode.HOVER_CAMERA: ModeSpec(ADRC, camera=True, frame=True, guards=(
        Guard("found", _FOUND, dwell="detection_dwell", exits=(
            _exit(Mode.ALIGN, r.start_align("capsule detected")),)),
        Guard("not in view", g.elapsed("camera_timeout"), kind="timeout",
              exits=(_exit(Mode.SEARCH_CLIMB, r.search_climb(
                  "capsule not in view; climbing to widen the view")),)))),
    Mode.ALIGN: ModeSpec(ADRC, camera=True, frame=True,
                        during=r.refine_alignment, guards=(
        _retry_or_abort("lost", g.target_lost, "target lost while aligning",
                        Mode.SEARCH_CLIMB,
                        r.search_climb("target lost while aligning")),
        _retry_or_abort("align timeout", g.exceeded("align_timeout"),
                        "alignment timeout", Mode.SEARCH_CLIMB,
                        r.search_climb("alignment timeout")),
        Guard("aligned", g.aligned, dwell="align_dwell", exits=(
            _exit(Mode.ATTITUDE_LOCK, r.lock),)))),
    Mode.ATTITUDE_LOCK: ModeSpec(ADRC, camera=True, frame=True, guards=(
        Guard("locked", g.elapsed("lock_dwell"), exits=(
            _exit(Mode.DESCEND, r.descend),)),)),
    Mode.DESCEND: ModeSpec(ADRC, camera=True, flare=True,
                           final_approach=True, during=r.refine_descent,
                           guards=(
        Guard("touchdown", g.touchdown, dwell="touchdown_dwell", exits=(
            _exit(Mode.TOUCHDOWN, r.touched_down),)),
        Guard("landing timeout", g.landing_timed_out, kind="timeout",
              exits=(_exit(Mode.RETURN_TO_BASE, r.abort_in_flight(
                  "no touchdown over the capsule"), label="abort", aborts=True),)))),
    Mode.TOUCHDOWN: ModeSpec(OFF, on_ground=True, final_approach=True,
                             guards=(
        Guard("settled", g.elapsed("settle_time"), exits=(
            _exit(Mode.EXTEND_ARM, lambda s, i, c, t: (
                s, "settled; extending the arm")),)),)),
    Mode.EXTEND_ARM: ModeSpec(OFF, on_ground=True, final_approach=True,
                              arm_extended=True, gripper_open=True, guards=(
        Guard("arm out", g.arm_extended, dwell="arm_dwell",
              record=r.check_zor, exits=(
                  _exit(Mode.GRASP, r.grasp, g.zor_ok, "in the ZOR"),
                  _exit(Mode.RETRACT, r.refuse_grasp_and_retry,
                        g.retries_left, "refused: retry"),
                  _exit(Mode.RETRACT, r.refuse_grasp_and_abort,
                        label="refused: abort", aborts=True))),
        Guard("arm timeout", g.exceeded("arm_timeout"), kind="timeout",
              exits=(_exit(Mode.RETRACT, r.abort_on_ground(
                  "arm did not reach its stroke"), label="abort", aborts=True),)))),
    Mode.GRASP: ModeSpec(OFF, on_ground=True, final_approach=True,
                         arm_extended=True, guards=(
        Guard("closed", g.elapsed("grasp_dwell"), record=r.record_grasp,
              exits=(
                  _exit(Mode.LIFT_OFF, r.lift_off, g.holding_or_unknown,
                        "holding"),
                  _exit(Mode.RETRACT, r.retry(
                      "grasp failed (hand empty)", lambda s, i, c, t: (
                          s, "grasp failed; retrying")), g.retries_left,
                      "hand empty: retry"),
                  _exit(Mode.RETRACT, r.retries_used_up(
                      "grasp failed (hand empty)", on_ground=True),
                      label="hand empty: abort", aborts=True))),)),
    Mode.LIFT_OFF: ModeSpec(ADRC, arm_extended=True, guards=(
        Guard("capsule lost", g.capsule_lost, exits=(
            _exit(Mode.RETURN_TO_BASE, r.lost_in_lift, label="abort", aborts=True),)),
        Guard("lifted", g.lifted, dwell="liftoff_dwell", exits=(
            _exit(Mode.CLIMB, r.lifted_reset),)),
        Guard("lift-off timeout", g.exceeded("liftoff_timeout"),
              kind="timeout", exits=(_exit(
                  Mode.RETURN_TO_BASE, r.abort_in_flight(
                      "lift-off timeout (ground coupling not broken)"),
                  label="abort", aborts=True),)))),
    Mode.SEARCH_CLIMB: ModeSpec(ADRC, camera=True, frame=True, guards=(
        Guard("found", _FOUND, dwell="detection_dwell", exits=(
            _exit(Mode.ALIGN, r.start_align(
                "capsule detected while climbing")),)),
        Guard("looked", g.look_done, kind="timeout", exits=(
            _exit(Mode.SEARCH_PATTERN, r.search_waypoint(
                "not found after the climb; searching around the stored "
                "point", first=True)),)))),
    Mode.SEARCH_PATTERN: ModeSpec(ADRC, camera=True, guards=(
        Guard("found", _FOUND, dwell="detection_dwell", exits=(
            _exit(Mode.ALIGN, r.start_align(
                "capsule detected in the search pattern")),)),
        Guard("looked", g.look_done, kind="timeout", exits=(
            _exit(Mode.SEARCH_PATTERN, r.search_waypoint(
                "next search waypoint", first=False), r.more_waypoints,
                "next waypoint"),
            _exit(Mode.SEARCH_CLIMB, r.retry(
                "capsule not found", r.search_climb(
                    "search round done; climbing again",
                    over_stored_point=True)), g.retries_left, "retry"),
            _exit(Mode.RETURN_TO_BASE, r.retries_used_up(
                "capsule not found"), label="retries used up: abort", aborts=True))),)),
    Mode.RETRACT: ModeSpec(OFF, on_ground=True, gripper_open=True, guards=(
        Guard("arm back", g.arm_retracted, dwell="arm_dwell", exits=(
            _exit(Mode.TAKEOFF, r.takeoff_after_retract),)),
        Guard("arm timeout", g.exceeded("arm_timeout"), kind="timeout",
              exits=(_exit(Mode.TAKEOFF, r.takeoff_after_retract),)))),
    Mode.DONE: ModeSpec(OFF, on_ground=True, at_base=True),
    Mode.ABORTED: ModeSpec(OFF, on_ground=True, at_base=True),
}


def _modes(predicate) -> frozenset:
    return frozenset(m for m, spec in MODE_SPEC.items() if predicate(spec))


# Mode sets read elsewhere, all derived from the table.
CONTROLLER_OF_MODE = {m: spec.controller for m, spec in MODE_SPEC.items()}
CAMERA_MODES = _modes(lambda s: s.camera)
TERMINAL_MODES = _modes(lambda s: s.terminal)
ON_GROUND_MODES = _modes(lambda s: s.on_ground)
FLARE_MODES = _modes(lambda s: s.flare)
FRAME_MODES = _modes(lambda s: s.frame)
DESCENT_MODES = _modes(lambda s: s.final_approach and not s.on_ground)
TRANSIT_MODES = _modes(lambda s: s.transit)


def controller_of(spec: ModeSpec, transit: bool) -> ControllerMode:
    """The controller the supervisor selects in a mode: TRANSIT_LQR in a
    transit mode when the mission flies optimised legs (``transit``), else
    the table's."""
    return ControllerMode.TRANSIT_LQR if transit and spec.transit \
        else spec.controller


def exits_of(mode: Mode):
    """(guard, exit) pairs of ``mode`` in table order."""
    return [(gd, ex) for gd in MODE_SPEC[mode].guards for ex in gd.exits]


def check_table(table: dict | None = None,
                params: SupervisorParams = SupervisorParams()) -> None:
    """Raises ValueError naming the entry if the table is inconsistent:
    a mode without a spec, a dwell that is no parameter, a guard whose last
    exit is conditional (a fired guard must always switch somewhere), two
    guards of a mode with one name (they would share a timer), a mode on
    the ground with its motors on."""
    table = MODE_SPEC if table is None else table
    names = {f.name for f in dataclasses.fields(params)}
    for m in Mode:
        if m not in table:
            raise ValueError(f"MODE_SPEC[{m.name}]: missing")
    for m, spec in table.items():
        if spec.on_ground and spec.controller != ControllerMode.MOTORS_OFF:
            raise ValueError(f"MODE_SPEC[{m.name}]: on_ground needs "
                             "controller MOTORS_OFF")
        seen = set()
        for gd in spec.guards:
            where = f"MODE_SPEC[{m.name}].guards[{gd.name!r}]"
            if gd.name in seen:
                raise ValueError(f"{where}: duplicate guard name")
            seen.add(gd.name)
            if gd.dwell is not None and gd.dwell not in names:
                raise ValueError(f"{where}.dwell = {gd.dwell!r}: not a "
                                 "SupervisorParams field")
            if not gd.exits or gd.exits[-1].when is not None:
                raise ValueError(f"{where}: the last exit must be "
                                 "unconditional")
            for ex in gd.exits:
                if ex.target not in table:
                    raise ValueError(f"{where}: target {ex.target!r} has "
                                     "no spec")
            if gd.kind not in ("guard", "timeout"):
                raise ValueError(f"{where}.kind = {gd.kind!r}; allowed: "
                                 "'guard', 'timeout'")


check_table()

__all__ = ["CAMERA_MODES", "CONTROLLER_OF_MODE", "DESCENT_MODES", "Exit",
           "FLARE_MODES", "FRAME_MODES", "Guard", "MODE_SPEC", "ModeSpec",
           "ON_GROUND_MODES", "TERMINAL_MODES", "TRANSIT_MODES", "check_table",
           "controller_of", "exits_of"]
