"""The sensor capsules as physical objects (thesis 5.2, Eq 5.1, Section 6.1).

Each capsule is in one of five states:

- ``IN_HAND``: carried; it moves with the vehicle and the plant flies with the
  capsule's mass (``payload_attached`` = 1, m-bar = 2.0 kg);
- ``FALLING``: released at a rising edge of ``release``; a point mass under
  gravity and quadratic drag, starting from the hand's position with the
  vehicle's velocity; ``payload_attached`` drops to 0 at that instant (when
  no other capsule is carried);
- ``ON_GROUND``: it hit z = 0; the impact time, point and speed are recorded;
- ``COUPLED``: grasped on the ground (the fingers closed while it lay inside
  the zone of reach of Eq 5.1 and the arm was extended); it is still held by
  the soil, which pulls the vehicle down with the 0.98 N of Eq 6.1
  (``external_force`` = [0, 0, -0.98]) until the vehicle has risen
  ``breakout_height`` above its grasp altitude; then it is ``IN_HAND`` again;
- ``AT_BASE``: in the base's rack, off the vehicle: not yet loaded (a
  ``reload`` edge at base puts the next one in the hand) or delivered (an
  ``unload`` edge at base takes the retrieved one out of the hand).

A spread mission flies one sortie per capsule (the hand holds one capsule:
load, deploy, return; later fly out, grasp, return, unload), so
``payload_attached`` is 0 or 1 and the plant's mass is exact. If several are
carried at once (``in_hand`` > 1, not used by the mission) the output is the
count s, and the plant blends linearly: m = m0 + s (m1 - m0) is the exact
magazine mass, while z_G and the inertia are extrapolated linearly in s
(an approximation: the real CoM shift of a stack is not linear in its
height), and the backstepping model only knows 0 or 1 capsule.

The fall, the impacts and the attachment rules are plain functions in
:mod:`drake_quad.mission.capsule_physics` (re-exported here).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector, EventStatus, LeafSystem, ValueProducer)

from drake_quad.mission.capsule_physics import (
    CapsuleStatus, CapsuleWorld, attachment_step,
    capsule_drag_constant, capsule_fall_derivatives, capsule_position,
    capsule_records, check_capsule_layout, coupling_force_z, hand_position,
    in_zone_of_reach, initial_capsule_state, is_holding, payload_count,
    rack_position, statuses)
from drake_quad.plants.parameters import CapsuleParams


class SensorCapsules(LeafSystem):
    """The sensor capsules: carried, falling, on the ground, or grasped.

    .. pydrake_system::

        name: SensorCapsules
        input_ports:
        - state
        - release
        - gripper_command
        - arm_state (optional)
        - reload (optional)
        - unload (optional)
        output_ports:
        - payload_attached
        - external_force
        - holding
        - status
        - capsule_0_position
        - ...
        - capsule_{n-1}_position

    - ``state`` (12): the *true* vehicle state (the capsule is a real object).
    - ``release`` (1): a rising edge through 0.5 releases the lowest-index
      carried capsule.
    - ``gripper_command`` (1): 1 = closed. A rising edge (closing) grasps the
      nearest capsule on the ground inside the zone of reach (Eq 5.1), if the
      arm is extended and the vehicle is landed. Opening drops a grasped one.
    - ``arm_state`` (2): stroke [m], rate. Disconnected: counts as extended.
    - ``reload`` (1): a rising edge while the vehicle is landed with an
      empty hand puts the lowest-index never-deployed ``AT_BASE`` capsule in
      the hand. Disconnected: never.
    - ``unload`` (1): a rising edge while landed moves the capsule taken at
      the last grasp from the hand to the rack (``AT_BASE``, delivered).
      Disconnected: never.
    - ``payload_attached`` (1): the number of capsules carried or grasped
      (0 or 1 in a mission; plant input of the same name).
    - ``external_force`` (3, N, world): [0, 0, -coupling_force] while a
      grasped capsule is still held by the soil, else 0 (plant input).
    - ``holding`` (1): the hand's proximity sensor: 1 if the capsule taken at
      the last closing is in the hand (grasped or lifted).
    - ``status`` (n): :class:`CapsuleStatus` codes.
    - ``capsule_i_position`` (3, m): base centre p_WS of capsule i (for
      ``vision.scene.CapsuleGeometry``, an upright capsule).

    The continuous state holds [p (3), v (3)] per capsule; only falling
    capsules move. The attachment logic is a periodic unrestricted update at
    ``world.rate_hz``; an impact found between two updates is interpolated
    back to z = 0.
    """

    def __init__(self, *, n: int = 1, initial_positions=None,
                 in_hand: int | None = None, rack_xy=(0.0, 0.0),
                 params: CapsuleParams = CapsuleParams(),
                 world: CapsuleWorld = CapsuleWorld()):
        """``initial_positions``: None (none on the ground) or a list of n
        entries, each None (not on the ground) or (x, y) of a capsule lying
        on the ground. Of the others the first ``in_hand`` (None: all) start
        carried, the rest in the rack at ``rack_xy`` [m] (0.15 m apart in
        x, 0.5 m below the ground)."""
        super().__init__()
        check_capsule_layout("SensorCapsules", n, initial_positions, in_hand,
                             rack_xy)
        self.n = n
        self._rack_xy = (float(rack_xy[0]), float(rack_xy[1]))
        self.params = params
        self.world = world
        self._drag_k = capsule_drag_constant(params, world)
        self._state_port = self.DeclareVectorInputPort("state", 12)
        self._release_port = self.DeclareVectorInputPort("release", 1)
        self._gripper_port = self.DeclareVectorInputPort("gripper_command", 1)
        self._arm_port = self.DeclareVectorInputPort("arm_state", 2)
        self._reload_port = self.DeclareVectorInputPort("reload", 1)
        self._unload_port = self.DeclareVectorInputPort("unload", 1)

        xc, rec = initial_capsule_state(n, initial_positions, in_hand,
                                        self._rack_xy)
        self._xc_index = self.DeclareContinuousState(BasicVector(xc), 0, 0,
                                                     6 * n)
        self._no_motion = np.zeros(6 * n)
        self._xd_index = self.DeclareDiscreteState(rec)
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            1.0 / world.rate_hz, 0.0, self._update)

        xd = {self.xd_ticket()}
        # The falling capsules (the only ones that move): a function of the
        # records, so the derivatives at every integration stage only look
        # them up.
        self._falling = self.DeclareCacheEntry(
            description="falling capsules",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=lambda context, value: value.set_value(tuple(
                    i for i, s in enumerate(self._statuses(self._rec(
                        context))) if s == CapsuleStatus.FALLING))),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("payload_attached", 1,
                                     self._calc_payload,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("external_force", 3, self._calc_force,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("holding", 1, self._calc_holding,
                                     prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort("status", n, self._calc_status,
                                     prerequisites_of_calc=xd)
        self._position_ports = []
        for i in range(n):
            self._position_ports.append(self.DeclareVectorOutputPort(
                f"capsule_{i}_position", 3,
                lambda context, output, i=i: self._calc_position(
                    context, output, i),
                prerequisites_of_calc={self.xc_ticket(), self.xd_ticket(),
                                       self.input_port_ticket(
                                           self._state_port.get_index())}))

    # ------------------------------------------------------------ helpers
    def _rec(self, context) -> np.ndarray:
        return context.get_discrete_state(self._xd_index).value()

    def _statuses(self, rec):
        return statuses(rec, self.n)

    def rack_position(self, i: int) -> tuple:
        """[m] Where capsule i is kept at base: a stowage pit below the
        ground at ``rack_xy`` (out of the camera's view, and not graspable)."""
        return rack_position(self._rack_xy, i)

    def hand_position(self, state) -> np.ndarray:
        """[m] Where a carried capsule's base is: attach_depth below the body
        origin along the body z axis."""
        return hand_position(state, self.params.attach_depth)

    # ------------------------------------------------------------ dynamics
    def DoCalcTimeDerivatives(self, context, derivatives):
        falling = self._falling.Eval(context)
        if not falling:
            derivatives.SetFromVector(self._no_motion)
            return
        xc = context.get_continuous_state_vector().value()
        d = np.zeros(6 * self.n)
        for i in falling:
            d[6 * i:6 * i + 6] = capsule_fall_derivatives(
                xc[6 * i + 3:6 * i + 6], mass=self.params.mass,
                gravity=self.world.gravity, drag_k=self._drag_k)
        derivatives.get_mutable_vector().SetFromVector(d)

    def _update(self, context, state):
        rec = self._rec(context).copy()
        xc = context.get_continuous_state_vector().CopyToVector()
        x = self._state_port.Eval(context)
        attachment_step(
            rec, xc, n=self.n, world=self.world, x=x, t=context.get_time(),
            release=self._release_port.Eval(context)[0] > 0.5,
            gripper=self._gripper_port.Eval(context)[0] > 0.5,
            arm_q=(self._arm_port.Eval(context)[0]
                   if self._arm_port.HasValue(context) else math.inf),
            reload=(self._reload_port.HasValue(context)
                    and self._reload_port.Eval(context)[0] > 0.5),
            unload=(self._unload_port.HasValue(context)
                    and self._unload_port.Eval(context)[0] > 0.5),
            hand=self.hand_position(x), rack_position=self.rack_position)
        state.get_mutable_discrete_state(self._xd_index).SetFromVector(rec)
        state.get_mutable_continuous_state().SetFromVector(xc)
        return EventStatus.Succeeded()

    # ------------------------------------------------------------ outputs
    def _calc_payload(self, context, output):
        output.SetAtIndex(0, payload_count(self._rec(context), self.n))

    def _calc_force(self, context, output):
        output.SetFromVector([0.0, 0.0, coupling_force_z(
            self._rec(context), self.n, self.world.coupling_force)])

    def _calc_holding(self, context, output):
        output.SetAtIndex(0, is_holding(self._rec(context), self.n))

    def _calc_status(self, context, output):
        output.SetFromVector(np.asarray(self._statuses(self._rec(context)),
                                        float))

    def _calc_position(self, context, output, i):
        output.SetFromVector(capsule_position(
            self._rec(context), context.get_continuous_state_vector().value(),
            i, self._state_port.Eval(context), self.params.attach_depth))

    # ------------------------------------------------------------ records
    def records(self, context) -> list[dict]:
        """Per capsule: status, impact (time, point, speed), grasp (time,
        horizontal offset from the hand axis), delivery to the rack (time)."""
        return capsule_records(self._rec(context), self.n, self.params.mass)

    def position_port(self, i: int):
        return self._position_ports[i]


__all__ = ["CapsuleStatus", "CapsuleWorld", "SensorCapsules",
           "capsule_fall_derivatives", "in_zone_of_reach"]
__all__ += ["attachment_step", "capsule_records", "hand_position",
            "statuses"]
