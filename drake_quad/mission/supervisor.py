"""The hybrid supervisor of thesis Chapter 5 (Figs 5.1-5.3) as a Drake
diagram of Fig 5.1's own boxes:

- :class:`~drake_quad.mission.monitor.StateMonitor` -- the *state monitor*,
  a low-pass filter of the measured state (guards do not chatter on the
  sigma_z = 0.14 m altitude noise);
- :class:`~drake_quad.mission.logic.MissionLogic` -- the *decision block*,
  the finite-state automaton of Figs 5.2/5.3 in the table
  :data:`~drake_quad.mission.mode_spec.MODE_SPEC`: a periodic unrestricted
  update calls the pure :func:`~drake_quad.mission.logic.transition`, which
  checks the guards of the current mode, each with its own dwell timer and
  timeout (the switched-system dwell-time argument of 5.2);
- :class:`~drake_quad.mission.setpoints.SetpointGenerator` -- the commands
  to the control system, capsules and arm, read from the table:

  - position transfers are quintic (minimum-jerk) segments with value, rate
    and acceleration, so the 18-entry reference the controllers take is
    smooth;
  - descents (landing at base and over the capsule) follow Eq 4.85 under
    the landing ADRC (b0 = G, Section 4.3.3);
  - alignment over the capsule uses the vision set-points (5.4.5);
  - if the capsule is not found, the vehicle climbs to widen the view,
    flies a search pattern around the stored point, retries a bounded
    number of times and then aborts to base (5.4.5: climb and loiter).

Several survey points (beyond the thesis: 1.4 lists "multiple sensor
deployments at single mission") are flown as one sortie per capsule, because
the hand holds one capsule: deployment sorties for every point in the planned
order, then retrieval sorties in the same order. Between sorties the vehicle
rests at base (ON_GROUND) while ``reload`` / ``unload`` are high.

Every transition is logged with its time, guard and reason
(:meth:`Supervisor.transition_log`).
"""

from __future__ import annotations

from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_quad.mission.logic import MissionLogic, transition
from drake_quad.mission.logic_state import (
    LogicInputs, MissionState, predicted_impact, replace)
from drake_quad.mission.modes import Mode
from drake_quad.mission.monitor import StateMonitor
from drake_quad.mission.params import (
    MissionPlan, SupervisorParams, landing_gamma, quintic)
from drake_quad.mission.setpoints import SetpointGenerator, thrust_limit

# The inputs of the mission logic and the outputs of the set-point
# generator, exported under their own names (in this order).
LOGIC_INPUTS = ("U", "capsule_position_W", "capsule_valid", "capsule_age",
                "arm_state", "holding")
SETPOINT_OUTPUTS = ("reference", "controller_mode", "camera_enabled",
                    "arm_command", "gripper_command", "release",
                    "thrust_limit", "reload", "unload", "segment")


def transition_dicts(s: MissionState) -> list[dict]:
    """The transition log of ``s`` as {"t", "from", "to", "guard",
    "reason"} dicts (mode and guard names)."""
    return [tr.as_dict() for tr in s.log]


def event_dicts(s: MissionState) -> list[dict]:
    """The recorded events of ``s`` as {"t", "kind", ...} dicts."""
    return [dict(t=t, kind=k, **d) for (t, k, d) in s.events]


def held_at(s: MissionState, xyz) -> MissionState:
    """``s`` with its segment (the hold point) at ``xyz`` (m)."""
    xyz = tuple(float(v) for v in xyz)
    return replace(s, p0=xyz, p1=xyz)


class Supervisor(Diagram):
    """The state monitor, decision block and set-point generator of Fig 5.1.

    .. pydrake_system::

        name: Supervisor
        input_ports:
        - state
        - U (optional)
        - capsule_position_W (optional)
        - capsule_valid (optional)
        - capsule_age (optional)
        - arm_state (optional)
        - holding (optional)
        output_ports:
        - reference
        - controller_mode
        - camera_enabled
        - arm_command
        - gripper_command
        - release
        - thrust_limit
        - reload
        - unload
        - segment
        - mode

    ``state`` (12, thesis order): the measured or estimated vehicle state,
    filtered by the state monitor; every guard reads the filter. The other
    inputs and the outputs are those of :class:`MissionLogic` and
    :class:`SetpointGenerator` (a disconnected optional input is documented
    there). No output is direct feedthrough of an input.

    Subsystems: ``state_monitor``, ``mission_logic``, ``setpoint_generator``.
    """

    def __init__(self, *, plan: MissionPlan = MissionPlan(),
                 params: SupervisorParams = SupervisorParams()):
        super().__init__()
        if not isinstance(plan, MissionPlan):
            raise ValueError("Supervisor: plan must be a MissionPlan")
        if not isinstance(params, SupervisorParams):
            raise ValueError("Supervisor: params must be SupervisorParams")
        self.plan, self.params = plan, params
        b = DiagramBuilder()
        monitor = b.AddNamedSystem("state_monitor", StateMonitor(
            rate_hz=params.rate_hz,
            time_constant=params.monitor_time_constant))
        self._logic = b.AddNamedSystem("mission_logic", MissionLogic(
            plan=plan, params=params))
        setpoints = b.AddNamedSystem("setpoint_generator", SetpointGenerator(
            plan=plan, params=params))
        b.ExportInput(monitor.GetInputPort("state"), "state")
        b.Connect(monitor.GetOutputPort("filtered_state"),
                  self._logic.GetInputPort("filtered_state"))
        for name in LOGIC_INPUTS:
            b.ExportInput(self._logic.GetInputPort(name), name)
        b.Connect(self._logic.GetOutputPort("mission_state"),
                  setpoints.GetInputPort("mission_state"))
        for name in SETPOINT_OUTPUTS:
            b.ExportOutput(setpoints.GetOutputPort(name), name)
        b.ExportOutput(self._logic.GetOutputPort("mode"), "mode")
        b.BuildInto(self)
        self.set_name("supervisor")

    # ------------------------------------------------------------ accessors
    def _logic_context(self, context):
        return self.GetSubsystemContext(self._logic, context)

    def supervisor_state(self, context) -> MissionState:
        """The mission logic's abstract state (``context``: this diagram's)."""
        return self._logic.mission_state(self._logic_context(context))

    def set_supervisor_state(self, context, state: MissionState) -> None:
        self._logic.set_mission_state(
            self.GetMutableSubsystemContext(self._logic, context), state)

    def get_mode(self, context) -> Mode:
        return self.supervisor_state(context).mode

    def transition_log(self, context) -> list[dict]:
        """Every transition: {"t", "from", "to", "guard", "reason"} (mode
        and guard names)."""
        return transition_dicts(self.supervisor_state(context))

    def events(self, context) -> list[dict]:
        """Recorded events (releases, ZOR checks, grasps): {"t", "kind", ...}."""
        return event_dicts(self.supervisor_state(context))

    def set_initial_position(self, context, xyz) -> None:
        """Puts the supervisor's segment (its hold point) at ``xyz`` (m)."""
        self.set_supervisor_state(context, held_at(
            self.supervisor_state(context), xyz))

    def thrust_limit(self, s: MissionState, t: float) -> float:
        """[N] Ceiling on the applied U1 in state ``s`` at ``t``."""
        return thrust_limit(s, self.params, t)


__all__ = ["LOGIC_INPUTS", "LogicInputs", "MissionPlan", "MissionState",
           "SETPOINT_OUTPUTS", "Supervisor",
           "SupervisorParams", "event_dicts", "held_at", "landing_gamma",
           "predicted_impact", "quintic", "transition", "transition_dicts"]
