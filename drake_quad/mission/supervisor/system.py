"""The hybrid supervisor of thesis Chapter 5 (Figs 5.1-5.3) as a Drake
diagram of Fig 5.1's own boxes:

- :class:`~drake_quad.mission.supervisor.monitor.StateMonitor` -- the *state monitor*,
  a low-pass filter of the measured state (guards do not chatter on the
  sigma_z = 0.14 m altitude noise);
- :class:`~drake_quad.mission.supervisor.logic.MissionLogic` -- the *decision block*,
  the finite-state automaton of Figs 5.2/5.3 in the table
  :data:`~drake_quad.mission.supervisor.mode_spec.MODE_SPEC`: a periodic unrestricted
  update calls the pure :func:`~drake_quad.mission.supervisor.logic.transition`, which
  checks the guards of the current mode, each with its own dwell timer and
  timeout (the switched-system dwell-time argument of 5.2);
- :class:`~drake_quad.mission.supervisor.setpoints.SetpointGenerator` -- the commands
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

A supervisor of width n runs n missions side by side (one plan each, one
:class:`SupervisorParams` for all): its ports are the single supervisor's,
n-fold and component-major, and each sample's automaton steps by the same
pure ``transition``, so a sample of a width-n supervisor is exactly the
width-1 supervisor of its plan.
"""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder

from drake_quad.mission.supervisor.logic import MissionLogic
from drake_quad.mission.supervisor.logic_state import (
    MissionState, event_dicts, held_at, transition_dicts)
from drake_quad.mission.supervisor.mode_spec import MODE_SPEC
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.supervisor.monitor import StateMonitor
from drake_quad.mission.supervisor.params import MissionPlan, SupervisorParams
from drake_quad.mission.supervisor.setpoints import SetpointGenerator, thrust_limit
from drake_quad.plants.width import (
    FROZEN_PORT, check_sample, check_width, per_sample)

# The inputs of the mission logic and the outputs of the set-point
# generator, exported under their own names (in this order).
LOGIC_INPUTS = ("U", "capsule_position_W", "capsule_valid", "capsule_age",
                "arm_state", "holding", FROZEN_PORT)
SETPOINT_OUTPUTS = ("reference", "controller_mode", "camera_enabled",
                    "arm_command", "gripper_command", "release",
                    "thrust_limit", "reload", "unload", "segment")


class Supervisor(Diagram):
    """The state monitor, decision block and set-point generator of Fig 5.1,
    for each of n samples (n = 1: one mission).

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
        - frozen (optional)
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

    ``state`` (12 n, thesis order, component-major: entry i of sample j at
    i n + j): the measured or estimated vehicle states, filtered by the
    state monitor; every guard reads the filter. The other inputs and the
    outputs are those of :class:`MissionLogic` and
    :class:`SetpointGenerator` (a disconnected optional input is documented
    there; ``frozen`` (n), disconnected: no sample frozen; a frozen sample's
    mission state holds). No output is direct feedthrough of an input.

    ``plan``: one MissionPlan for every sample or a sequence of n (one per
    sample); ``params``: one SupervisorParams shared, or a sequence of n
    that differ only in ``descent_offset`` (the mission logic's, per
    sample; every other field is sample 0's). Subsystems: ``state_monitor``,
    ``mission_logic``, ``setpoint_generator``. The accessors take the
    sample index ``j`` (default 0).
    """

    def __init__(self, *, plan=MissionPlan(),
                 params: SupervisorParams = SupervisorParams(), n: int = 1):
        super().__init__()
        n = self.n = check_width(n, "Supervisor")
        plans = per_sample(plan, n, MissionPlan, "Supervisor.plan")
        sample_params = per_sample(params, n, SupervisorParams,
                                   "Supervisor.params")
        params = sample_params[0]
        for j, p in enumerate(sample_params):
            if dataclasses.replace(p, descent_offset=params.descent_offset
                                   ) != params:
                raise ValueError(f"Supervisor.params[{j}] differs from "
                                 "params[0] in more than descent_offset")
        b = DiagramBuilder()
        monitor = b.AddNamedSystem("state_monitor", StateMonitor(
            rate_hz=params.rate_hz,
            time_constant=params.monitor_time_constant, n=n))
        self._logic = b.AddNamedSystem("mission_logic", MissionLogic(
            plan=plans, params=sample_params if n > 1 else params, n=n))
        setpoints = b.AddNamedSystem("setpoint_generator", SetpointGenerator(
            plan=self._logic.plans, params=params, n=n))
        self.plans, self.params = self._logic.plans, params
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
    def supervisor_states(self, context) -> tuple:
        """The n mission states (``context``: this diagram's)."""
        return self._logic.mission_states(
            self.GetSubsystemContext(self._logic, context))

    def supervisor_state(self, context, j: int = 0) -> MissionState:
        """Sample ``j``'s mission state (the mission logic's abstract
        state)."""
        return self.supervisor_states(context)[check_sample(j, self.n, "Supervisor")]

    def mission_state(self, context, j: int = 0) -> MissionState:
        """:meth:`supervisor_state`."""
        return self.supervisor_state(context, j)

    def set_supervisor_states(self, context, states) -> None:
        """Sets the n mission states."""
        self._logic.set_mission_states(
            self.GetMutableSubsystemContext(self._logic, context), states)

    def set_supervisor_state(self, context, state: MissionState,
                             j: int = 0) -> None:
        """Sets sample ``j``'s mission state."""
        states = list(self.supervisor_states(context))
        states[check_sample(j, self.n, "Supervisor")] = state
        self.set_supervisor_states(context, states)

    def modes(self, context) -> list[Mode]:
        """Every sample's current mode."""
        return [s.mode for s in self.supervisor_states(context)]

    def get_mode(self, context, j: int = 0) -> Mode:
        return self.supervisor_state(context, j).mode

    def finished(self, context) -> np.ndarray:
        """(n,) True where the sample's mode is terminal (DONE, ABORTED)."""
        return np.array([MODE_SPEC[m].terminal for m in self.modes(context)])

    def transition_log(self, context, j: int = 0) -> list[dict]:
        """Sample ``j``'s transitions: {"t", "from", "to", "guard",
        "reason"} (mode and guard names)."""
        return transition_dicts(self.supervisor_state(context, j))

    def events(self, context, j: int = 0) -> list[dict]:
        """Sample ``j``'s recorded events (releases, ZOR checks, grasps):
        {"t", "kind", ...}."""
        return event_dicts(self.supervisor_state(context, j))

    def set_initial_position(self, context, xyz) -> None:
        """Puts each sample's segment (its hold point) at ``xyz`` [m]: (3,)
        at n = 1, (n, 3) (a row per sample) at any n."""
        positions = np.asarray(xyz, float)
        allowed = [(self.n, 3)] + ([(3,)] if self.n == 1 else [])
        if positions.shape not in allowed:
            raise ValueError(f"Supervisor.set_initial_position: xyz must be "
                             f"(n, 3) = ({self.n}, 3) positions, got shape "
                             f"{positions.shape}")
        self.set_supervisor_states(context, [
            held_at(s, p) for s, p in zip(
                self.supervisor_states(context),
                positions.reshape(self.n, 3).tolist())])

    def thrust_limit(self, s: MissionState, t: float) -> float:
        """[N] Ceiling on the applied U1 in state ``s`` at ``t``."""
        return thrust_limit(s, self.params, t)


__all__ = ["LOGIC_INPUTS", "SETPOINT_OUTPUTS", "Supervisor"]
