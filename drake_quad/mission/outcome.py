"""What a flown mission ended with, as plain data.

:class:`MissionOutcome` holds the end of one mission: the decision block's
final abstract state (mode, transition log, events), the capsules' records,
the camera's processed-frame count and the transit controller's events and
planned legs. The report (drake_quad.mission.run.mission_report), the
campaign rows and the figures read it instead of the diagram, so a mission
flown alone and a mission flown as one sample of a batch (both
:func:`outcome_of` their diagram, the second for its sample) are reported
by the same code.
"""

from __future__ import annotations

import dataclasses

from drake_quad.mission.supervisor.logic_state import (
    MissionState, event_dicts, transition_dicts)
from drake_quad.mission.supervisor.modes import Mode


@dataclasses.dataclass(frozen=True, kw_only=True)
class MissionOutcome:
    """The end of one flown mission (see the module doc)."""
    # The mission logic's abstract state at the end of the run.
    state: MissionState
    # SensorCapsules.records (of its sample): one dict per capsule.
    capsule_records: list
    # Frames the capsule vision processed (rendered and searched).
    frames_rendered: int
    # TransitController.events and .legs (empty without transit).
    transit_events: list = dataclasses.field(default_factory=list)
    transit_legs: tuple = ()

    @property
    def mode(self) -> Mode:
        return Mode(self.state.mode)

    def transition_log(self) -> list[dict]:
        """Every transition: {"t", "from", "to", "guard", "reason"}
        (Supervisor.transition_log)."""
        return transition_dicts(self.state)

    def events(self) -> list[dict]:
        """Recorded events: {"t", "kind", ...} (Supervisor.events)."""
        return event_dicts(self.state)


def outcome_of(diagram, context, sample: int = 0) -> MissionOutcome:
    """The outcome of sample ``sample`` of a mission diagram
    (MakeMissionDiagram, of any width) in its root ``context`` at the end
    of a run."""
    supervisor = diagram.GetSubsystemByName("supervisor")
    capsules = diagram.GetSubsystemByName("capsules")
    vision = diagram.GetSubsystemByName("capsule_vision")
    events, legs = [], ()
    if diagram.HasSubsystemNamed("transit_controller"):
        ctrl = diagram.GetSubsystemByName("transit_controller")
        events = ctrl.events(ctrl.GetMyContextFromRoot(context), sample)
        legs = tuple(ctrl.planned_legs(sample))
    return MissionOutcome(
        state=supervisor.supervisor_state(
            supervisor.GetMyContextFromRoot(context), sample),
        capsule_records=capsules.records(
            capsules.GetMyContextFromRoot(context), sample),
        frames_rendered=int(vision.frames_processed(
            vision.GetMyContextFromRoot(context), sample)),
        transit_events=events, transit_legs=legs)


__all__ = ["MissionOutcome", "outcome_of"]
