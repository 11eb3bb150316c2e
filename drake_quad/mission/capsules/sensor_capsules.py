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

The fall, the impacts and the attachment rules are plain functions of one
sample's arrays in :mod:`drake_quad.mission.capsules.physics`. A
SensorCapsules of width n holds n vehicles' capsules side by side (each its
own layout, CapsuleParams and CapsuleWorld) and runs those functions for
each sample, so a sample of a width-n block is exactly the width-1 block of
its configuration.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector, EventStatus, LeafSystem, ValueProducer)

from drake_quad.mission.capsules.physics import (
    _NGLOBAL, _NREC, _PREV_GRIPPER, _PREV_RELEASE, _PREV_RELOAD,
    _PREV_UNLOAD, _STATUS, CapsuleLayout, CapsuleStatus, CapsuleWorld,
    attachment_step, capsule_drag_constant, capsule_fall_derivatives,
    capsule_records, hand_position, initial_capsule_state, rack_position,
    record_readings)
from drake_quad.plants.parameters import CapsuleParams
from drake_quad.plants.width import (
    FROZEN_PORT, check_sample, check_width, flat, per_sample, rows, set_output,
    stack_samples)

_OWNER = "SensorCapsules"
# The record's input levels held from the last update, by input port.
_LEVELS = (("release", _PREV_RELEASE), ("gripper_command", _PREV_GRIPPER),
           ("reload", _PREV_RELOAD), ("unload", _PREV_UNLOAD))


def capsule_samples(layout, params, world, n: int) -> tuple:
    """SensorCapsules' (layouts, params, worlds), n of each (one argument
    for every sample, or a sequence of n), checked: ValueError naming the
    argument unless every sample has the same ``count`` and
    ``world.rate_hz`` (one state layout, one event)."""
    layouts = per_sample(layout, n, CapsuleLayout, f"{_OWNER}.layout")
    params = per_sample(params, n, CapsuleParams, f"{_OWNER}.params")
    worlds = per_sample(world, n, CapsuleWorld, f"{_OWNER}.world")
    count, rate = layouts[0].count, worlds[0].rate_hz
    for j, (lay, w) in enumerate(zip(layouts, worlds)):
        if lay.count != count:
            raise ValueError(f"{_OWNER}.layout[{j}].count = {lay.count};"
                             f" every sample needs count = {count}")
        if w.rate_hz != rate:
            raise ValueError(f"{_OWNER}.world[{j}].rate_hz = {w.rate_hz}"
                             f"; every sample needs {rate} (one event)")
    return layouts, params, worlds


def fall_rows(params, worlds) -> tuple:
    """Each sample's (mass [kg], gravity [m/s^2], drag constant, soil pull
    [N]) as rows: floats at n = 1, (n,) arrays else."""
    def row(values):
        return values[0] if len(values) == 1 else np.array(values)
    return (row([p.mass for p in params]), row([w.gravity for w in worlds]),
            row([capsule_drag_constant(p, w) for p, w in zip(params, worlds)]),
            row([w.coupling_force for w in worlds]))


def falling_capsules(status, still) -> tuple:
    """The falling capsules of the samples not frozen, from the status rows
    (one a capsule: a code at n = 1, (n,) codes else) and ``still`` (True,
    a bool or (n,) bools: not frozen): ((capsule, sample mask, or None for
    every sample), ...), capsules with no such sample left out."""
    falling = []
    for i, s in enumerate(status):
        mask = (s == CapsuleStatus.FALLING) & still
        if not isinstance(mask, np.ndarray):      # one sample
            if mask:
                falling.append((i, None))
        elif mask.all():
            falling.append((i, None))
        elif mask.any():
            falling.append((i, mask))
    return tuple(falling)


def samples_to_update(rec, count: int, levels, still) -> list:
    """The samples whose attachment update can change something: not
    frozen (``still`` as in :func:`falling_capsules`), and a capsule
    falling or coupled, or an input level that differs from the one held.
    ``rec``: the record rows (9 count + 5; floats at n = 1, (n,) else);
    ``levels``: (record slot of the held level, the input's level row)
    per input."""
    g0 = _NREC * count
    active = False
    for i in range(count):
        s = rec[_NREC * i + _STATUS]
        active = active | (s == CapsuleStatus.FALLING) | (
            s == CapsuleStatus.COUPLED)
    for k, level in levels:
        active = active | (level != (rec[g0 + k] > 0.5))
    active = active & still
    if not isinstance(active, np.ndarray):        # one sample
        return [0] if active else []
    return np.flatnonzero(active).tolist()


class SensorCapsules(LeafSystem):
    """The sensor capsules: carried, falling, on the ground, or grasped;
    for each of n vehicles (samples).

    .. pydrake_system::

        name: SensorCapsules
        input_ports:
        - state
        - release
        - gripper_command
        - arm_state (optional)
        - reload (optional)
        - unload (optional)
        - frozen (optional)
        output_ports:
        - payload_attached
        - external_force
        - holding
        - status
        - capsule_0_position
        - ...
        - capsule_{count-1}_position

    Every port is component-major (entry i of sample j at i n + j); per
    sample:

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
    - ``frozen`` (1): > 0.5 freezes the sample: its capsules neither move
      nor change state. Disconnected: no sample is frozen.
    - ``payload_attached`` (1): the number of capsules carried or grasped
      (0 or 1 in a mission; plant input of the same name).
    - ``external_force`` (3, N, world): [0, 0, -coupling_force] while a
      grasped capsule is still held by the soil, else 0 (plant input).
    - ``holding`` (1): the hand's proximity sensor: 1 if the capsule taken at
      the last closing is in the hand (grasped or lifted).
    - ``status`` (count): :class:`CapsuleStatus` codes.
    - ``capsule_i_position`` (3, m): base centre p_WS of capsule i (for
      ``vision.capsule_geometry.CapsuleGeometry``, an upright capsule).

    The continuous state holds [p (3), v (3)] per capsule of each sample
    (6 count n); only falling capsules move. The discrete state is each
    sample's record (capsule_physics: 9 per capsule + 5). The attachment
    logic is a periodic unrestricted update at ``world.rate_hz``; an impact
    found between two updates is interpolated back to z = 0. A sample whose
    update could change nothing (no input level differs from the one held
    at its last update, no capsule falling or coupled) is left as it is
    (:func:`attachment_step` would leave it so), and an update that leaves
    every sample so does nothing.

    ``layout`` (CapsuleLayout: count, where the capsules start), ``params``
    (CapsuleParams) and ``world`` (CapsuleWorld): each one for every sample
    or a sequence of n (one per sample); every sample needs the same
    ``count`` and ``world.rate_hz`` (one state layout, one event).
    """

    def __init__(self, *, layout=CapsuleLayout(), params=CapsuleParams(),
                 world=CapsuleWorld(), n: int = 1):
        super().__init__()
        n = self.n = check_width(n, _OWNER)
        self.layouts, self.params, self.worlds = capsule_samples(
            layout, params, world, n)
        count = self.count = self.layouts[0].count
        self._rack_xy = [(float(lay.rack_xy[0]), float(lay.rack_xy[1]))
                         for lay in self.layouts]
        self._mass, self._gravity, self._drag_k, self._coupling = (
            fall_rows(self.params, self.worlds))
        self._ports = {name: self.DeclareVectorInputPort(name, size * n)
                       for name, size in (
                           ("state", 12), ("release", 1),
                           ("gripper_command", 1), ("arm_state", 2),
                           ("reload", 1), ("unload", 1), (FROZEN_PORT, 1))}
        self._n_rec = _NREC * count + _NGLOBAL
        starts = [initial_capsule_state(
            count, lay.initial_positions, lay.in_hand, xy)
            for lay, xy in zip(self.layouts, self._rack_xy)]
        xc = stack_samples([s[0] for s in starts])
        self.DeclareContinuousState(BasicVector(xc), 0, 0, xc.size)
        self._no_motion = np.zeros(xc.size)
        self._xd_index = self.DeclareDiscreteState(
            stack_samples([s[1] for s in starts]))
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            1.0 / self.worlds[0].rate_hz, 0.0, self._update)

        xd = {self.xd_ticket()}
        # Everything read from the records alone, row-wise: the statuses,
        # payload counts, soil pulls and proximity sensors.
        self._readings = self.DeclareCacheEntry(
            description="record readings",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_readings),
            prerequisites_of_calc=xd)
        # The falling capsules (the only ones that move) of the samples not
        # frozen: ((capsule, sample mask or None = every sample), ...), so
        # the derivatives at every integration stage only look them up.
        self._falling = self.DeclareCacheEntry(
            description="falling capsules",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_falling),
            prerequisites_of_calc={
                self._readings.ticket(), self._ports[FROZEN_PORT].ticket()})
        cached = {self._readings.ticket()}
        self.DeclareVectorOutputPort(
            "payload_attached", n, lambda c, o: set_output(
                o, self._readings.Eval(c)[1]), prerequisites_of_calc=cached)
        self.DeclareVectorOutputPort("external_force", 3 * n,
                                     self._calc_force,
                                     prerequisites_of_calc=cached)
        self.DeclareVectorOutputPort(
            "holding", n, lambda c, o: set_output(
                o, self._readings.Eval(c)[3]), prerequisites_of_calc=cached)
        self.DeclareVectorOutputPort(
            "status", count * n, lambda c, o: o.SetFromVector(
                flat(self._readings.Eval(c)[0])),
            prerequisites_of_calc=cached)
        self._position_ports = [self.DeclareVectorOutputPort(
            f"capsule_{i}_position", 3 * n,
            lambda context, output, i=i: self._calc_position(
                context, output, i),
            prerequisites_of_calc={
                self.xc_ticket(), self._readings.ticket(),
                self._ports["state"].ticket()}) for i in range(count)]

    # ------------------------------------------------------------ helpers
    def _records(self, context) -> np.ndarray:
        """The records, (9 count + 5, n)."""
        return context.get_discrete_state(self._xd_index).get_value() \
            .reshape(self._n_rec, self.n)

    def _still(self, context):
        """The samples not frozen, row-wise (True: ``frozen``
        disconnected)."""
        frozen = self._ports[FROZEN_PORT]
        if not frozen.HasValue(context):
            return True
        return rows(frozen.Eval(context), 1, self.n)[0] <= 0.5

    def _levels(self, name, context):
        """The n levels (> 0.5) of input ``name`` (False: disconnected)."""
        port = self._ports[name]
        if not port.HasValue(context):
            return [False] * self.n
        return [v > 0.5 for v in port.Eval(context).tolist()]

    def rack_position(self, i: int, j: int = 0) -> tuple:
        """[m] Where capsule i of sample j is kept at base: a stowage pit
        below the ground at its ``rack_xy`` (out of the camera's view, and
        not graspable)."""
        return rack_position(self._rack_xy[check_sample(j, self.n, _OWNER)], i)

    # ------------------------------------------------------------ dynamics
    def _calc_falling(self, context, value):
        value.set_value(falling_capsules(self._readings.Eval(context)[0],
                                         self._still(context)))

    def DoCalcTimeDerivatives(self, context, derivatives):
        falling = self._falling.Eval(context)
        if not falling:
            derivatives.SetFromVector(self._no_motion)
            return
        n = self.n
        xc = context.get_continuous_state_vector().value()
        d = np.zeros(xc.size)
        for i, mask in falling:
            v = rows(xc[(6 * i + 3) * n:(6 * i + 6) * n], 3, n)
            rate = capsule_fall_derivatives(
                v, mass=self._mass, gravity=self._gravity,
                drag_k=self._drag_k)
            if mask is not None:
                rate = [np.where(mask, r, 0.0) for r in rate]
            d[6 * i * n:(6 * i + 6) * n] = flat(rate)
        derivatives.get_mutable_vector().SetFromVector(d)

    def _active(self, context) -> list:
        """The samples whose update can change something (class doc,
        :func:`samples_to_update`)."""
        n = self.n
        levels = []
        for name, k in _LEVELS:
            port = self._ports[name]
            levels.append((k, rows(port.Eval(context), 1, n)[0] > 0.5
                           if port.HasValue(context) else False))
        return samples_to_update(
            rows(context.get_discrete_state(self._xd_index).get_value(),
                 self._n_rec, n), self.count, levels, self._still(context))

    def _update(self, context, state):
        n = self.n
        active = self._active(context)
        if not active:
            return EventStatus.DidNothing()
        levels = {name: self._levels(name, context) for name, _ in _LEVELS}
        rec = self._records(context).copy()
        xc = context.get_continuous_state_vector().CopyToVector().reshape(
            6 * self.count, n)
        x = self._ports["state"].Eval(context).reshape(12, n)
        arm = self._ports["arm_state"]
        arm_q = (arm.Eval(context)[:n].tolist() if arm.HasValue(context)
                 else [math.inf] * n)
        t = context.get_time()
        for j in active:
            rec_j, xc_j, x_j = rec[:, j].copy(), xc[:, j].copy(), \
                x[:, j].copy()
            xy = self._rack_xy[j]
            attachment_step(
                rec_j, xc_j, n=self.count, world=self.worlds[j], x=x_j, t=t,
                release=levels["release"][j],
                gripper=levels["gripper_command"][j], arm_q=arm_q[j],
                reload=levels["reload"][j], unload=levels["unload"][j],
                hand=hand_position(x_j, self.params[j].attach_depth),
                rack_position=lambda i, xy=xy: rack_position(xy, i),
                lean=self.layouts[j].lean)
            rec[:, j], xc[:, j] = rec_j, xc_j
        state.get_mutable_discrete_state(self._xd_index).SetFromVector(
            rec.ravel())
        state.get_mutable_continuous_state().SetFromVector(xc.ravel())
        return EventStatus.Succeeded()

    # ------------------------------------------------------------ outputs
    def _calc_readings(self, context, value):
        """(status rows, payload counts, soil pulls z, proximity sensors),
        row-wise (capsule_physics.record_readings)."""
        # A copy: the rows kept in the cache must not view the state.
        rec = rows(context.get_discrete_state(self._xd_index).get_value()
                   .copy(), self._n_rec, self.n)
        value.set_value(record_readings(rec, self.count, self._coupling))

    def _calc_force(self, context, output):
        fz = self._readings.Eval(context)[2]
        if self.n == 1:
            output.SetFromVector([0.0, 0.0, fz])
            return
        f = np.zeros(3 * self.n)
        f[2 * self.n:] = fz
        output.SetFromVector(f)

    def _sample_rows(self, row) -> list:
        """A readings row (a float, or (n,)) as n per-sample values."""
        return [row] if self.n == 1 else row.tolist()

    def _calc_position(self, context, output, i):
        """Capsule i's base centre per sample: its own position, at the
        hand while carried."""
        n = self.n
        xc = context.get_continuous_state_vector().CopyToVector()
        P = xc[6 * i * n:(6 * i + 3) * n].reshape(3, n)
        status = self._sample_rows(self._readings.Eval(context)[0][i])
        carried = [j for j, s in enumerate(status)
                   if s == CapsuleStatus.IN_HAND]
        if carried:
            x = self._ports["state"].Eval(context).reshape(12, n)
            for j in carried:
                P[:, j] = hand_position(x[:, j], self.params[j].attach_depth)
        output.SetFromVector(P.ravel())

    # ------------------------------------------------------------ records
    def records(self, context, j: int = 0) -> list[dict]:
        """Sample j's capsules: per capsule, status, impact (time, point,
        speed, energy), grasp (time, horizontal offset from the hand axis),
        delivery to the rack (time)."""
        j = check_sample(j, self.n, _OWNER)
        return capsule_records(self._records(context)[:, j], self.count,
                               self.params[j].mass)

    def statuses(self, context, j: int = 0) -> list[int]:
        """The CapsuleStatus codes of sample j's capsules."""
        j = check_sample(j, self.n, _OWNER)
        return [int(self._sample_rows(s)[j])
                for s in self._readings.Eval(context)[0]]

    def position_port(self, i: int):
        """The ``capsule_i_position`` output port."""
        return self._position_ports[i]


__all__ = ["SensorCapsules", "capsule_samples", "fall_rows",
           "falling_capsules", "samples_to_update"]
