"""The set-point generator of thesis Fig 5.1 for N missions
(:class:`BatchSetpointGenerator`, a box of
:class:`~drake_quad.mission.batch_supervisor.BatchSupervisor`): the outputs
of :class:`~drake_quad.mission.setpoints.SetpointGenerator` per sample, by
its functions, with per-sample memos where a value cannot change (a settled
segment's reference, a time-free thrust ceiling, the state-only outputs of
an unchanged state). Signals are component-major (entry i of sample j at
i N + j, drake_quad.plants.batch).
"""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector, LeafSystem, ValueProducer

from drake_quad.mission.logic_state import MissionState, initial_state
from drake_quad.mission.params import SupervisorParams
from drake_quad.mission.setpoints import (
    SCALAR_OUTPUTS, arm_command, reference, reference_settled,
    segment_values, thrust_limit, thrust_limit_constant)


class SampleStates(tuple):
    """The N :class:`MissionState` of a batch, in sample order. Immutable
    (as each MissionState), so Drake's copies of the abstract state share
    it instead of walking the N states."""
    __slots__ = ()

    def __deepcopy__(self, memo):
        return self


class BatchSetpointGenerator(LeafSystem):
    """SetpointGenerator of N samples: each sample's outputs by the single
    generator's functions, from its state and plan.

    .. pydrake_system::

        name: BatchSetpointGenerator
        input_ports:
        - mission_state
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

    ``mission_state`` (abstract): the :class:`SampleStates` of
    BatchMissionLogic. Outputs as SetpointGenerator's, N-fold,
    component-major: ``reference`` (18 N), ``arm_command`` (2 N),
    ``segment`` (8 N), the others (N). ``reference`` and ``thrust_limit``
    depend on time; the others come from one cache entry computed once
    per change of ``mission_state``.
    """

    def __init__(self, *, plans, params: SupervisorParams):
        super().__init__()
        self.plans, self.params = tuple(plans), params
        n = self.n = len(self.plans)
        self._s = self.DeclareAbstractInputPort(
            "mission_state", AbstractValue.Make(
                SampleStates(initial_state(p, params) for p in self.plans)))
        timed = {self._s.ticket(), self.time_ticket()}
        # Per sample (p1, reference) of a settled segment (setpoints.
        # reference_settled): the reference of any state with that very p1
        # tuple and yaw at any later time; a pure memo, valid in every
        # context.
        self._settled = [None] * n
        self._outputs_of = [None] * n  # per sample (state, outputs) memo
        self._limit_of = [None] * n  # per sample (state, constant ceiling)
        self._cache = self.DeclareCacheEntry(
            description="state outputs", value_producer=ValueProducer(
                allocate=AbstractValue.Make({}).Clone,
                calc=lambda c, v: v.set_value(self._state_outputs(c))),
            prerequisites_of_calc={self._s.ticket()})
        cached = {self._cache.ticket()}
        self.DeclareVectorOutputPort(
            "reference", 18 * n, self._calc_reference,
            prerequisites_of_calc=timed)
        sizes = dict(arm_command=2, segment=8)
        for name in ("arm_command", *(k for k, _ in SCALAR_OUTPUTS),
                     "segment"):
            self.DeclareVectorOutputPort(
                name, sizes.get(name, 1) * n,
                lambda c, o, name=name: o.SetFromVector(
                    self._cache.Eval(c)[name]),
                prerequisites_of_calc=cached)
        self.DeclareVectorOutputPort(
            "thrust_limit", n, self._calc_thrust_limit,
            prerequisites_of_calc=timed)

    def _sample_outputs(self, j: int, s: MissionState) -> tuple:
        """Sample j's (SCALAR_OUTPUTS values, arm_command, segment_values)
        in state ``s``; memoised on the state object (immutable: a held
        state, e.g. a frozen sample's, is not recomputed)."""
        memo = self._outputs_of[j]
        if memo is not None and memo[0] is s:
            return memo[1]
        p = self.plans[j]
        row = (tuple(fn(s, p) for _, fn in SCALAR_OUTPUTS),
               arm_command(s, self.params), segment_values(s))
        self._outputs_of[j] = (s, row)
        return row

    def _state_outputs(self, context) -> dict:
        rows = [self._sample_outputs(j, s)
                for j, s in enumerate(self._s.Eval(context))]
        out = {name: np.array([r[0][k] for r in rows])
               for k, (name, _) in enumerate(SCALAR_OUTPUTS)}
        out["arm_command"] = np.array(
            [r[1] for r in rows], float).T.ravel()
        out["segment"] = np.array(
            [r[2] for r in rows], float).T.ravel()
        return out

    def _calc_thrust_limit(self, context, output: BasicVector):
        t, memo = context.get_time(), self._limit_of
        values = []
        for j, s in enumerate(self._s.Eval(context)):
            m = memo[j]
            if m is None or m[0] is not s:
                # thrust_limit of a state whose ceiling holds in time, or
                # None: evaluated at every t.
                m = memo[j] = (s, thrust_limit(s, self.params, t)
                               if thrust_limit_constant(s) else None)
            values.append(m[1] if m[1] is not None
                          else thrust_limit(s, self.params, t))
        output.SetFromVector(values)

    def _calc_reference(self, context, output: BasicVector):
        t = context.get_time()
        held = self._settled
        cols = []
        for j, (s, p) in enumerate(zip(self._s.Eval(context), self.plans)):
            h = held[j]
            if h is not None and h[0] is s.p1 and reference_settled(s, t):
                cols.append(h[1])  # reference(s, t, yaw): p1's, held
                continue
            r = reference(s, t, p.yaw)
            held[j] = ((s.p1, r) if isinstance(s.p1, tuple)  # immutable
                       and reference_settled(s, t) else None)
            cols.append(r)
        output.SetFromVector(np.array(cols).T.ravel())


__all__ = ["BatchSetpointGenerator", "SampleStates"]
