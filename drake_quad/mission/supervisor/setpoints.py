"""The set-point generator: what the mission logic's state asks of the
control system, each output read from :data:`MODE_SPEC` and the state."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_quad.control.landing_profile import landing_profile
from drake_quad.mission.supervisor.logic_state import (
    MissionState, SampleStates, initial_state, thrust_ceiling)
from drake_quad.mission.supervisor.mode_spec import MODE_SPEC, controller_of
from drake_quad.mission.supervisor.params import (MissionPlan, SupervisorParams,
                                      quintic_lists)
from drake_quad.plants.width import (
    check_width, per_sample, row_of, set_output, stack_samples)

# Reference layout (the controller contract): channels (phi, theta, psi, z,
# x, y) x (value, rate, acceleration), channel-major; z starts at 9.
_Z = 9


def reference_values(s: MissionState, t: float, yaw: float) -> list:
    """The 18 entries of :func:`reference` as floats (the generator's
    per-tick path)."""
    tau, T = t - s.t0, s.T
    if T <= 0.0 or tau >= T:     # the segment is over: at p1, at rest
        x, y, z = s.p1
        ref = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, yaw, 0.0, 0.0,
               float(z), 0.0, 0.0, float(x), 0.0, 0.0, float(y), 0.0, 0.0]
    else:
        val, rate, acc = quintic_lists(s.p0, s.p1, tau, T)
        ref = [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, yaw, 0.0, 0.0,
               val[2], rate[2], acc[2], val[0], rate[0], acc[0],
               val[1], rate[1], acc[1]]
    if s.landing is not None:
        z, zd, zdd = landing_profile(t, s.landing)  # Eq 4.85
        ref[_Z:_Z + 3] = float(z), float(zd), float(zdd)
    return ref


def reference(s: MissionState, t: float, yaw: float) -> np.ndarray:
    """The 18-entry reference at ``t``: the quintic segment in x, y (and z),
    or Eq 4.85 in z during a descent; (phi, theta, psi, z, x, y) x (value,
    rate, acceleration), channel-major."""
    return np.array(reference_values(s, t, yaw), float)


def thrust_limit(s: MissionState, p: SupervisorParams, t: float) -> float:
    """[N] Ceiling on U1: the flare's in a flare mode, 0 with the motors
    off, inf otherwise."""
    spec = MODE_SPEC[s.mode]
    if spec.on_ground:
        return 0.0
    return thrust_ceiling(s, p, t) if spec.flare else float("inf")


def arm_command(s: MissionState, p: SupervisorParams) -> list:
    """(q_r [m], q_r' [m/s]) for the arm PD (Eq 4.100): the grasp stroke
    in an arm-out mode, else retracted."""
    return [p.arm_extend_stroke if MODE_SPEC[s.mode].arm_extended else 0.0,
            0.0]


def controller_mode(s: MissionState, plan: MissionPlan):
    """MODE_SPEC's controller; TRANSIT_LQR in a transit mode of a mission
    with optimised legs."""
    return controller_of(MODE_SPEC[s.mode], bool(plan.transit_legs))


def reloading(s: MissionState, plan: MissionPlan) -> bool:
    """At base before a deployment sortie (the next capsule goes in)."""
    spec = MODE_SPEC[s.mode]
    return (spec.at_base and not spec.terminal and s.phase == "deploy"
            and s.index < len(plan.deploy_points))


def unloading(s: MissionState) -> bool:
    """At base after a retrieval sortie (the capsule goes to the rack)."""
    return MODE_SPEC[s.mode].at_base and s.phase == "retrieve"


def segment_values(s: MissionState) -> list:
    """The ``segment`` output: p0 (x, y, z), p1 (x, y, z) [m], t0, T [s]."""
    return [*s.p0, *s.p1, s.t0, s.T]


#: The one-entry outputs that depend on the state only: (name, f(s, plan)).
SCALAR_OUTPUTS = (
    ("controller_mode", lambda s, plan: float(controller_mode(s, plan))),
    ("camera_enabled", lambda s, plan: float(MODE_SPEC[s.mode].camera)),
    ("gripper_command",
     lambda s, plan: 0.0 if MODE_SPEC[s.mode].gripper_open else 1.0),
    ("release", lambda s, plan: float(MODE_SPEC[s.mode].release)),
    ("reload", lambda s, plan: float(reloading(s, plan))),
    ("unload", lambda s, plan: float(unloading(s))))


class SetpointGenerator(LeafSystem):
    """Set-points for the control system, capsules and arm from the mission
    logic's state (Fig 5.1: the decision block's commands), for each of n
    samples (n = 1: one mission).

    .. pydrake_system::

        name: SetpointGenerator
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

    ``mission_state`` (abstract): the mission logic's (a MissionState at
    n = 1, the n-tuple SampleStates at n > 1). Per sample (every output is
    component-major, entry i of sample j at i n + j):

    - ``reference`` (18): (phi, theta, psi, z, x, y) x (value, rate,
      acceleration), channel-major; phi/theta are zero (the position loop
      sets them).
    - ``controller_mode`` (1): the mode's :class:`ControllerMode` code
      (:func:`controller_mode`).
    - ``camera_enabled`` (1): 1 while the camera must render (5.2.2).
    - ``arm_command`` (2: m, m/s): stroke set-point (q_r, q_r') for the arm
      PD (Eq 4.100).
    - ``gripper_command`` (1): 1 = fingers closed, 0 = open.
    - ``release`` (1): 1 while releasing a capsule (5.2.1).
    - ``thrust_limit`` (1, N): the flare's ceiling on U1 at the end of a
      descent, 0 in the motors-off modes, inf otherwise.
    - ``reload`` (1): 1 while resting at base before a deployment sortie.
    - ``unload`` (1): 1 while resting at base after a retrieval sortie.
    - ``segment`` (8): the current transfer p0 (x, y, z), p1 (x, y, z) [m],
      its start t0 and duration T [s] (what a transit controller tracks).

    ``reference`` and ``thrust_limit`` depend on time; every output depends
    on ``mission_state`` (which itself is no feedthrough of anything).
    ``plan``: one MissionPlan for every sample or a sequence of n.
    """

    def __init__(self, *, plan, params: SupervisorParams, n: int = 1):
        super().__init__()
        n = self.n = check_width(n, "SetpointGenerator")
        plans = self.plans = tuple(per_sample(plan, n, MissionPlan,
                                              "SetpointGenerator.plan"))
        self.params = params
        model = (initial_state(plans[0], params) if n == 1 else
                 SampleStates(initial_state(p, params) for p in plans))
        self._s = self.DeclareAbstractInputPort(
            "mission_state", AbstractValue.Make(model))
        timed = {self._s.ticket(), self.time_ticket()}
        # Every output that depends on the state alone, computed once per
        # change of the state.
        self._state_outputs = self.DeclareCacheEntry(
            description="state outputs", value_producer=ValueProducer(
                allocate=AbstractValue.Make({}).Clone,
                calc=self._calc_state_outputs),
            prerequisites_of_calc={self._s.ticket()})
        cached = {self._state_outputs.ticket()}
        self.DeclareVectorOutputPort(
            "reference", 18 * n, lambda c, o: o.SetFromVector(stack_samples([
                reference_values(s, c.get_time(), p.yaw)
                for s, p in zip(self._states(c), plans)])),
            prerequisites_of_calc=timed)

        def state_output(name, size):
            self.DeclareVectorOutputPort(
                name, size * n, lambda c, o: set_output(
                    o, self._state_outputs.Eval(c)[name]),
                prerequisites_of_calc=cached)

        state_output("arm_command", 2)
        for name, _ in SCALAR_OUTPUTS:
            state_output(name, 1)
        self.DeclareVectorOutputPort(
            "thrust_limit", n, lambda c, o: set_output(o, row_of([
                thrust_limit(s, params, c.get_time())
                for s in self._states(c)])),
            prerequisites_of_calc=timed)
        state_output("segment", 8)

    def _calc_state_outputs(self, context, value):
        """{output name: its value} of the outputs of the state alone."""
        states, params = self._states(context), self.params
        rows = [[fn(s, p) for _, fn in SCALAR_OUTPUTS]
                for s, p in zip(states, self.plans)]
        out = {name: row_of([row[k] for row in rows])
               for k, (name, _) in enumerate(SCALAR_OUTPUTS)}
        out["arm_command"] = stack_samples(
            [arm_command(s, params) for s in states])
        out["segment"] = stack_samples([segment_values(s) for s in states])
        value.set_value(out)

    def _states(self, context) -> tuple:
        """The n mission states read from ``mission_state``."""
        value = self._s.Eval(context)
        return (value,) if self.n == 1 else value


__all__ = ["SCALAR_OUTPUTS", "SetpointGenerator", "arm_command",
           "controller_mode", "reference", "reference_values", "reloading",
           "segment_values",
           "thrust_limit", "unloading"]
