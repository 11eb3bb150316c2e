"""The hybrid supervisor of thesis Chapter 5 (Fig 5.1) for N missions in
one Drake diagram (the batched mission path).

:class:`BatchSupervisor` is :class:`~drake_quad.mission.supervisor.
Supervisor` for N samples: one plan per sample (survey points, stored
points), one :class:`SupervisorParams` for all. Its three boxes declare the
events of the single boxes, so Drake orders them the same and a batch of N
reproduces N single supervisors:

- :class:`BatchStateMonitor`: the periodic discrete update of
  :class:`~drake_quad.mission.monitor.StateMonitor`, the same filter
  (:func:`~drake_quad.mission.monitor.low_pass`) on (12, N) arrays;
- :class:`BatchMissionLogic`: the periodic unrestricted update of
  :class:`~drake_quad.mission.logic.MissionLogic`, calling the pure
  :func:`~drake_quad.mission.logic.transition` per sample (its inputs from
  :func:`~drake_quad.mission.logic.logic_inputs`, each port evaluated once
  per update for all samples); the abstract state is the
  :class:`SampleStates` (the N :class:`MissionState`);
- :class:`BatchSetpointGenerator`: the outputs of
  :class:`~drake_quad.mission.setpoints.SetpointGenerator` per sample, by
  its functions (:func:`~drake_quad.mission.setpoints.reference`,
  :func:`~drake_quad.mission.setpoints.thrust_limit`,
  :func:`~drake_quad.mission.setpoints.arm_command`,
  :data:`~drake_quad.mission.setpoints.SCALAR_OUTPUTS`,
  :func:`~drake_quad.mission.setpoints.segment_values`).

Every signal is component-major (entry i of sample j at i N + j,
drake_quad.plants.batch). The optional ``frozen`` input (one flag per
sample, drake_quad.plants.width) stops a sample's logic: its mission state
holds (a terminal mode holds anyway, as in the single logic); its filter
and outputs are still computed (per column, from its held state).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector, Diagram, DiagramBuilder, EventStatus, LeafSystem)

from drake_quad.mission.logic import logic_inputs, transition
from drake_quad.mission.logic_state import MissionState, initial_state
from drake_quad.mission.mode_spec import MODE_SPEC
from drake_quad.mission.modes import Mode
from drake_quad.mission.monitor import low_pass, smoothing_factor
from drake_quad.mission.params import MissionPlan, SupervisorParams
from drake_quad.mission.batch_setpoints import (
    BatchSetpointGenerator, SampleStates)
from drake_quad.mission.setpoints import thrust_limit
from drake_quad.mission.supervisor import (
    LOGIC_INPUTS, SETPOINT_OUTPUTS, event_dicts, held_at, transition_dicts)
from drake_quad.plants.width import FROZEN_PORT, frozen_mask


class BatchStateMonitor(LeafSystem):
    """StateMonitor of N samples: x_f+ = x_f + a (x - x_f), a = 1 -
    exp(-h / tau), sampled at ``rate_hz``; each sample's first sample
    initialises its filter.

    .. pydrake_system::

        name: BatchStateMonitor
        input_ports:
        - state
        output_ports:
        - filtered_state

    ``state`` and ``filtered_state`` (12 N), component-major;
    ``filtered_state`` includes the current input (direct feedthrough of
    ``state``), as StateMonitor's. The discrete state is (13, N): the 12
    filtered values and the initialised flag of each sample.
    """

    def __init__(self, *, n: int, rate_hz: float, time_constant: float):
        super().__init__()
        if not (rate_hz > 0.0 and time_constant > 0.0):
            raise ValueError(f"BatchStateMonitor: rate_hz = {rate_hz!r} and "
                             f"time_constant = {time_constant!r} must be > 0")
        self.n = int(n)
        self._a = smoothing_factor(rate_hz, time_constant)
        self._x = self.DeclareVectorInputPort("state", 12 * n)
        self._xf = self.DeclareDiscreteState(13 * n)
        self.DeclarePeriodicDiscreteUpdateEvent(1.0 / rate_hz, 0.0,
                                                self._update)
        self._out = self.DeclareVectorOutputPort(
            "filtered_state", 12 * n, self._calc, prerequisites_of_calc={
                self._x.ticket(), self.discrete_state_ticket(self._xf)})

    def _filtered(self, context) -> np.ndarray:
        n = self.n
        x = self._x.Eval(context).reshape(12, n)
        held = context.get_discrete_state(self._xf).get_value().reshape(
            13, n)
        fresh = held[12] < 0.5
        if fresh.all():
            return np.array(x, float).ravel()
        xf = low_pass(x, held[:12], self._a)
        if fresh.any():
            xf = np.where(fresh, x, xf)
        return xf.ravel()

    def _calc(self, context, output: BasicVector):
        output.SetFromVector(self._filtered(context))

    def _update(self, context, discrete_state):
        discrete_state.get_mutable_vector(self._xf).SetFromVector(
            np.concatenate([self._out.Eval(context), np.ones(self.n)]))


def _rows(port, context, size: int, n: int):
    """The port's value as n per-sample lists of ``size`` floats (None when
    disconnected)."""
    if not port.HasValue(context):
        return None
    return port.Eval(context).reshape(size, n).T.tolist()


class BatchMissionLogic(LeafSystem):
    """MissionLogic of N samples: the automaton of Figs 5.2/5.3 per sample.

    .. pydrake_system::

        name: BatchMissionLogic
        input_ports:
        - filtered_state
        - U (optional)
        - capsule_position_W (optional)
        - capsule_valid (optional)
        - capsule_age (optional)
        - arm_state (optional)
        - holding (optional)
        - frozen (optional)
        output_ports:
        - mission_state
        - mode

    Inputs as MissionLogic's, N-fold, component-major: ``filtered_state``
    (12 N), ``U`` (4 N), ``capsule_position_W`` (3 N), ``capsule_valid``,
    ``capsule_age`` (N), ``arm_state`` (2 N), ``holding`` (N); a
    disconnected port means what it means there, for every sample.
    ``mission_state`` (abstract) is the :class:`SampleStates` (the N
    :class:`MissionState`); ``mode`` (N) their :class:`Mode` values. A
    periodic unrestricted update at ``rate_hz`` calls :func:`transition`
    for every sample neither terminal nor ``frozen`` (N; disconnected:
    none frozen).
    """

    def __init__(self, *, plans, params: SupervisorParams):
        super().__init__()
        self.plans, self.params = tuple(plans), params
        n = self.n = len(self.plans)
        self._x = self.DeclareVectorInputPort("filtered_state", 12 * n)
        self._U = self.DeclareVectorInputPort("U", 4 * n)
        self._cap_p = self.DeclareVectorInputPort("capsule_position_W", 3 * n)
        self._cap_valid = self.DeclareVectorInputPort("capsule_valid", n)
        self._cap_age = self.DeclareVectorInputPort("capsule_age", n)
        self._arm = self.DeclareVectorInputPort("arm_state", 2 * n)
        self._holding = self.DeclareVectorInputPort("holding", n)
        self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
        states = SampleStates(initial_state(p, params) for p in self.plans)
        self._s = self.DeclareAbstractState(AbstractValue.Make(states))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            1.0 / params.rate_hz, 0.0, self._update)
        dep = {self.abstract_state_ticket(self._s)}
        self.DeclareAbstractOutputPort(
            "mission_state", lambda: AbstractValue.Make(states),
            lambda ctx, out: out.set_value(self.mission_states(ctx)),
            prerequisites_of_calc=dep)
        self.DeclareVectorOutputPort(
            "mode", n, lambda ctx, out: out.SetFromVector(
                [float(s.mode) for s in self.mission_states(ctx)]),
            prerequisites_of_calc=dep)

    def mission_states(self, context) -> tuple:
        """The N :class:`MissionState` (``context``: this system's)."""
        return context.get_abstract_state(self._s).get_value()

    def set_mission_states(self, context, states) -> None:
        states = SampleStates(states)
        if len(states) != self.n or not all(
                isinstance(s, MissionState) for s in states):
            raise ValueError(f"BatchMissionLogic: states must be {self.n} "
                             "MissionState")
        context.SetAbstractState(self._s, states)

    def read_inputs(self, context, samples) -> dict:
        """{j: LogicInputs} of the samples ``samples``; each port is
        evaluated once for all of them."""
        n = self.n
        X = _rows(self._x, context, 12, n)
        U = (self._U.Eval(context)[:n].tolist()
             if self._U.HasValue(context) else None)
        has = self._cap_valid.HasValue(context)
        cap_p = _rows(self._cap_p, context, 3, n) if has else None
        valid = self._cap_valid.Eval(context).tolist() if has else None
        age = (self._cap_age.Eval(context).tolist()
               if has and self._cap_age.HasValue(context) else None)
        arm = _rows(self._arm, context, 2, n)
        holding = (self._holding.Eval(context).tolist()
                   if self._holding.HasValue(context) else None)
        return {j: logic_inputs(
            X[j], U1=None if U is None else U[j],
            cap_p=None if cap_p is None else cap_p[j],
            cap_valid=None if valid is None else valid[j],
            cap_age=None if age is None else age[j],
            arm=None if arm is None else arm[j],
            holding=None if holding is None else holding[j])
            for j in samples}

    def _update(self, context, state):
        old = self.mission_states(context)
        frozen = frozen_mask(self._frozen, context, self.n)
        active = [j for j, s in enumerate(old)
                  if not frozen[j] and not MODE_SPEC[s.mode].terminal]
        if not active:
            return EventStatus.DidNothing()
        inputs = self.read_inputs(context, active)
        t = context.get_time()
        new = list(old)
        for j in active:
            new[j], _ = transition(old[j], inputs[j], self.params, t,
                                   plan=self.plans[j])
        state.get_mutable_abstract_state(self._s).set_value(
            SampleStates(new))
        return EventStatus.Succeeded()


class BatchSupervisor(Diagram):
    """The supervisor of Fig 5.1 for N samples (one plan each, shared
    parameters).

    .. pydrake_system::

        name: BatchSupervisor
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

    The ports of :class:`~drake_quad.mission.supervisor.Supervisor`, each
    N-fold and component-major (entry i of sample j at i N + j): ``state``
    (12 N), ``U`` (4 N), ``capsule_position_W`` (3 N), ``capsule_valid``,
    ``capsule_age`` (N), ``arm_state`` (2 N), ``holding`` (N); outputs as
    :class:`BatchSetpointGenerator`'s and ``mode`` (N). A disconnected
    optional input means what it means in the single supervisor. No output
    is direct feedthrough of an input.

    Subsystems: ``state_monitor``, ``mission_logic``, ``setpoint_generator``.
    ``frozen`` (N, the logic's; disconnected: none): a frozen sample's
    mission state holds.
    """

    def __init__(self, *, plans: list[MissionPlan],
                 params: SupervisorParams = SupervisorParams()):
        super().__init__()
        plans = tuple(plans)
        if not plans:
            raise ValueError("BatchSupervisor: plans must hold at least one "
                             "MissionPlan")
        for k, p in enumerate(plans):
            if not isinstance(p, MissionPlan):
                raise ValueError(f"BatchSupervisor: plans[{k}] must be a "
                                 f"MissionPlan, got {type(p).__name__}")
        if not isinstance(params, SupervisorParams):
            raise ValueError("BatchSupervisor: params must be "
                             "SupervisorParams")
        self.plans, self.params, self.n = plans, params, len(plans)
        b = DiagramBuilder()
        monitor = b.AddNamedSystem("state_monitor", BatchStateMonitor(
            n=self.n, rate_hz=params.rate_hz,
            time_constant=params.monitor_time_constant))
        self._logic = b.AddNamedSystem("mission_logic", BatchMissionLogic(
            plans=plans, params=params))
        setpoints = b.AddNamedSystem("setpoint_generator",
                                     BatchSetpointGenerator(
                                         plans=plans, params=params))
        b.ExportInput(monitor.GetInputPort("state"), "state")
        b.Connect(monitor.GetOutputPort("filtered_state"),
                  self._logic.GetInputPort("filtered_state"))
        for name in LOGIC_INPUTS + (FROZEN_PORT,):
            b.ExportInput(self._logic.GetInputPort(name), name)
        b.Connect(self._logic.GetOutputPort("mission_state"),
                  setpoints.GetInputPort("mission_state"))
        for name in SETPOINT_OUTPUTS:
            b.ExportOutput(setpoints.GetOutputPort(name), name)
        b.ExportOutput(self._logic.GetOutputPort("mode"), "mode")
        b.BuildInto(self)
        self.set_name("supervisor")

    # ------------------------------------------------------------ accessors
    def _sample(self, j: int) -> int:
        if not (isinstance(j, (int, np.integer)) and 0 <= j < self.n):
            raise ValueError(f"BatchSupervisor: sample j = {j!r} must be an "
                             f"integer in [0, {self.n})")
        return int(j)

    def supervisor_states(self, context) -> tuple:
        """The N mission states (``context``: this diagram's)."""
        return self._logic.mission_states(
            self.GetSubsystemContext(self._logic, context))

    def supervisor_state(self, context, j: int) -> MissionState:
        """Sample ``j``'s mission state (Supervisor.supervisor_state)."""
        return self.supervisor_states(context)[self._sample(j)]

    def mission_state(self, context, j: int) -> MissionState:
        """:meth:`supervisor_state` (the name of MissionLogic's accessor)."""
        return self.supervisor_state(context, j)

    def set_supervisor_states(self, context, states) -> None:
        self._logic.set_mission_states(
            self.GetMutableSubsystemContext(self._logic, context), states)

    def set_supervisor_state(self, context, j: int,
                             state: MissionState) -> None:
        states = list(self.supervisor_states(context))
        states[self._sample(j)] = state
        self.set_supervisor_states(context, states)

    def modes(self, context) -> list[Mode]:
        """Every sample's current mode."""
        return [s.mode for s in self.supervisor_states(context)]

    def get_mode(self, context, j: int) -> Mode:
        return self.supervisor_state(context, j).mode

    def finished(self, context) -> np.ndarray:
        """(N,) True where the sample's mode is terminal (DONE, ABORTED)."""
        return np.array([MODE_SPEC[m].terminal for m in self.modes(context)])

    def transition_log(self, context, j: int) -> list[dict]:
        """Sample ``j``'s transitions (Supervisor.transition_log)."""
        return transition_dicts(self.supervisor_state(context, j))

    def events(self, context, j: int) -> list[dict]:
        """Sample ``j``'s recorded events (Supervisor.events)."""
        return event_dicts(self.supervisor_state(context, j))

    def set_initial_position(self, context, positions) -> None:
        """Puts each sample's segment (its hold point) at its row of
        ``positions`` ((N, 3) m)."""
        positions = np.asarray(positions, float)
        if positions.shape != (self.n, 3):
            raise ValueError(f"BatchSupervisor.set_initial_position: "
                             f"positions must be ({self.n}, 3), got "
                             f"{positions.shape}")
        self.set_supervisor_states(context, [
            held_at(s, xyz) for s, xyz in zip(
                self.supervisor_states(context), positions.tolist())])

    def thrust_limit(self, s: MissionState, t: float) -> float:
        """[N] Ceiling on the applied U1 in state ``s`` at ``t``."""
        return thrust_limit(s, self.params, t)


__all__ = ["BatchMissionLogic", "BatchSetpointGenerator",
           "BatchStateMonitor", "BatchSupervisor", "SampleStates"]
