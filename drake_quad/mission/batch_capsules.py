"""The sensor capsules of N missions in one block (the batched path of
whole-mission campaigns).

:class:`BatchSensorCapsules` holds N samples' :class:`~drake_quad.mission.
capsule.SensorCapsules`, each with its own layout (where its capsules
start: on the ground, in the hand, in its rack), its own CapsuleParams and
CapsuleWorld, and runs the same functions of
:mod:`drake_quad.mission.capsule_physics`:

- the fall (:func:`capsule_fall_derivatives`) on (N,) arrays, one row per
  capsule state entry, masked to the falling capsules;
- the attachment logic (:func:`attachment_step`: impacts interpolated back
  to z = 0, release, grasp, let go, unload, reload, Eq 6.1's breakout) per
  sample, in the same periodic unrestricted update (``rate_hz``, offset 0);
- the outputs (:func:`payload_count`, :func:`coupling_force_z`,
  :func:`is_holding`, :func:`capsule_position`) and the records
  (:func:`capsule_records`) per sample.

Every signal is component-major (entry i of sample j at i N + j,
drake_quad.plants.batch); the continuous state is the single system's
[p (3), v (3)] per capsule of each sample ((6 n, N) flattened), the
discrete state its record ((9 n + 5, N) flattened).

A sample whose update could change nothing (no input level differs from
the level held at the last update, no capsule falling or coupled) is
skipped: :func:`attachment_step` would leave its record and state as they
are, so the skip is exact.
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import (
    BasicVector, EventStatus, LeafSystem, ValueProducer)

from drake_quad.mission.capsule_physics import (
    _NREC, _PREV_GRIPPER, _PREV_RELEASE, _PREV_RELOAD,
    _PREV_UNLOAD, _STATUS, CapsuleStatus, CapsuleWorld, attachment_step,
    capsule_drag_constant, capsule_fall_derivatives, capsule_position,
    capsule_records, check_capsule_layout, coupling_force_z, hand_position,
    initial_capsule_state, is_holding, payload_count, rack_position)
from drake_quad.mission.resolve import CapsuleLayout, ResolvedMission
from drake_quad.plants.parameters import CapsuleParams

_OWNER = "BatchSensorCapsules"


def _per_sample(name: str, value, n: int, kind) -> list:
    """``value`` N times when it is one ``kind``, else its N entries."""
    if isinstance(value, kind):
        return [value] * n
    values = list(value)
    if len(values) != n or not all(isinstance(v, kind) for v in values):
        raise ValueError(f"{_OWNER}.{name} must be one {kind.__name__} or "
                         f"{n} of them (one per sample)")
    return values


class BatchSensorCapsules(LeafSystem):
    """The sensor capsules of N samples (SensorCapsules of each).

    .. pydrake_system::

        name: BatchSensorCapsules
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
        - capsule_positions

    Every port is SensorCapsules's of the same name for each sample,
    component-major (module doc): ``state`` (12 N, the true vehicle
    states), ``release``, ``gripper_command`` (N each), ``arm_state``
    (2 N; disconnected: every arm counts as extended), ``reload``,
    ``unload`` (N each; disconnected: never); ``payload_attached`` (N),
    ``external_force`` (3 N, world [N]), ``holding`` (N), ``status``
    (n N: status i of sample j at i N + j, CapsuleStatus codes).

    ``capsule_positions`` (3 n N): the base centres p_WS of every capsule
    of every sample, sample j's vector being SensorCapsules's
    ``capsule_0_position`` ... ``capsule_{n-1}_position`` stacked
    (3 n), laid out component-major: coordinate k of capsule i of sample
    j at (3 i + k) N + j (:meth:`position_index`; :meth:`position_selection`
    picks one sample's 3 n vector for its camera).

    ``layouts``: one CapsuleLayout (drake_quad.mission.resolve) per sample
    (N = its length, each with the same number n of capsules); ``params``
    and ``world``: one for all samples or one per sample (every world with
    the same ``rate_hz``: the one update event).
    """

    def __init__(self, *, layouts, params: CapsuleParams = CapsuleParams(),
                 world: CapsuleWorld = CapsuleWorld()):
        super().__init__()
        layouts = list(layouts)
        if not layouts or not all(isinstance(lay, CapsuleLayout)
                                  for lay in layouts):
            raise ValueError(f"{_OWNER}.layouts must be a non-empty sequence "
                             "of CapsuleLayout (one per sample)")
        self.N = N = len(layouts)
        self.n = n = layouts[0].n
        for j, lay in enumerate(layouts):
            check_capsule_layout(f"{_OWNER}.layouts[{j}]", lay.n,
                                 lay.initial_positions, lay.in_hand,
                                 lay.rack_xy)
            if lay.n != n:
                raise ValueError(f"{_OWNER}.layouts[{j}].n = {lay.n}; every "
                                 f"sample needs n = {n} (layouts[0].n)")
        self.params = _per_sample("params", params, N, CapsuleParams)
        self.worlds = _per_sample("world", world, N, CapsuleWorld)
        rate = self.worlds[0].rate_hz
        for j, w in enumerate(self.worlds):
            if w.rate_hz != rate:
                raise ValueError(f"{_OWNER}.world[{j}].rate_hz = {w.rate_hz}"
                                 f"; every sample needs {rate} (one event)")
        self.layouts = layouts
        self._rack_xy = [(float(lay.rack_xy[0]), float(lay.rack_xy[1]))
                         for lay in layouts]
        # Each sample's fall constants, as (N,) rows.
        self._mass = np.array([p.mass for p in self.params])
        self._gravity = np.array([w.gravity for w in self.worlds])
        self._drag_k = np.array([capsule_drag_constant(p, w) for p, w in
                                 zip(self.params, self.worlds)])
        self._depth = [p.attach_depth for p in self.params]

        self._state_port = self.DeclareVectorInputPort("state", 12 * N)
        self._release_port = self.DeclareVectorInputPort("release", N)
        self._gripper_port = self.DeclareVectorInputPort("gripper_command", N)
        self._arm_port = self.DeclareVectorInputPort("arm_state", 2 * N)
        self._reload_port = self.DeclareVectorInputPort("reload", N)
        self._unload_port = self.DeclareVectorInputPort("unload", N)

        starts = [initial_capsule_state(
            n, None if lay.initial_positions is None
            else list(lay.initial_positions), lay.in_hand, xy)
            for lay, xy in zip(layouts, self._rack_xy)]
        xc = np.stack([s[0] for s in starts], axis=1)     # (6 n, N)
        rec = np.stack([s[1] for s in starts], axis=1)    # (9 n + 5, N)
        self._n_rec = rec.shape[0]
        self._g0 = _NREC * n
        self._xc_index = self.DeclareContinuousState(
            BasicVector(xc.ravel()), 0, 0, 6 * n * N)
        self._xd_index = self.DeclareDiscreteState(rec.ravel())
        self.DeclarePeriodicUnrestrictedUpdateEvent(
            1.0 / rate, 0.0, self._update)

        xd = {self.xd_ticket()}
        # Everything read from the records alone, once per update:
        # (statuses (n, N), payload (N), force z (N), holding (N)).
        self._readings_of = [None] * N  # per sample (bytes, readings)
        self._readings = self.DeclareCacheEntry(
            description="record readings",
            value_producer=ValueProducer(
                allocate=AbstractValue.Make(()).Clone,
                calc=self._calc_readings),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "payload_attached", N,
            lambda c, o: o.SetFromVector(self._readings.Eval(c)[1]),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "external_force", 3 * N, self._calc_force,
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "holding", N,
            lambda c, o: o.SetFromVector(self._readings.Eval(c)[3]),
            prerequisites_of_calc=xd)
        self.DeclareVectorOutputPort(
            "status", n * N,
            lambda c, o: o.SetFromVector(
                self._readings.Eval(c)[0].astype(float).ravel()),
            prerequisites_of_calc=xd)
        self._positions = self.DeclareVectorOutputPort(
            "capsule_positions", 3 * n * N, self._calc_positions,
            prerequisites_of_calc={self.xc_ticket(), self.xd_ticket(),
                                   self.input_port_ticket(
                                       self._state_port.get_index())})

    @staticmethod
    def from_resolved(missions) -> "BatchSensorCapsules":
        """The capsules of N resolved missions (their ``capsules`` layout,
        ``plant.capsule`` and ``capsule_world``), as MakeMissionDiagram
        builds each one's SensorCapsules."""
        missions = list(missions)
        if not all(isinstance(r, ResolvedMission) for r in missions):
            raise ValueError(f"{_OWNER}.from_resolved: missions must be "
                             "ResolvedMission")
        return BatchSensorCapsules(
            layouts=[r.capsules for r in missions],
            params=[r.plant.capsule for r in missions],
            world=[r.capsule_world for r in missions])

    # ------------------------------------------------------------ helpers
    def _rec(self, context) -> np.ndarray:
        """The records, (9 n + 5, N)."""
        return context.get_discrete_state(self._xd_index).value().reshape(
            self._n_rec, self.N)

    def _xc(self, context) -> np.ndarray:
        """The capsules' [p, v], (6 n, N)."""
        return context.get_continuous_state_vector().value().reshape(
            6 * self.n, self.N)

    def rack_position(self, j: int, i: int) -> tuple:
        """[m] Where capsule i of sample j is kept at base."""
        return rack_position(self._rack_xy[j], i)

    def position_index(self, j: int, i: int) -> int:
        """Index in ``capsule_positions`` of coordinate x of capsule i of
        sample j (y and z follow N and 2 N later)."""
        return 3 * i * self.N + j

    def position_port(self):
        return self._positions

    def position_selection(self, j: int) -> np.ndarray:
        """(3 n, 3 n N) 0/1 matrix taking sample j's capsule positions
        (SensorCapsules's capsule_i_position stacked) out of
        ``capsule_positions`` (a MatrixGain for that sample's camera)."""
        rows = 3 * self.n
        S = np.zeros((rows, rows * self.N))
        S[np.arange(rows), np.arange(rows) * self.N + j] = 1.0
        return S

    def _levels(self, port, context) -> np.ndarray:
        return port.Eval(context) > 0.5

    # ------------------------------------------------------------ dynamics
    def DoCalcTimeDerivatives(self, context, derivatives):
        falling = self._readings.Eval(context)[0] == CapsuleStatus.FALLING
        d = np.zeros((6 * self.n, self.N))
        if falling.any():
            X = self._xc(context)
            for i in np.flatnonzero(falling.any(axis=1)):
                rows = capsule_fall_derivatives(
                    [X[6 * i + 3], X[6 * i + 4], X[6 * i + 5]],
                    mass=self._mass, gravity=self._gravity,
                    drag_k=self._drag_k)
                d[6 * i:6 * i + 6] = np.where(falling[i], np.array(rows), 0.0)
        derivatives.get_mutable_vector().SetFromVector(d.ravel())

    def _update(self, context, state):
        N, g0 = self.N, self._g0
        rec = self._rec(context).copy()
        xc = self._xc(context).copy()
        x = self._state_port.Eval(context).reshape(12, N)
        release = self._levels(self._release_port, context)
        gripper = self._levels(self._gripper_port, context)
        arm_q = (self._arm_port.Eval(context)[:N]
                 if self._arm_port.HasValue(context)
                 else np.full(N, math.inf))
        no = np.zeros(N, dtype=bool)
        reload = (self._levels(self._reload_port, context)
                  if self._reload_port.HasValue(context) else no)
        unload = (self._levels(self._unload_port, context)
                  if self._unload_port.HasValue(context) else no)
        st = self._readings.Eval(context)[0]
        # Samples where attachment_step can change something (module doc).
        active = ((st == CapsuleStatus.FALLING)
                  | (st == CapsuleStatus.COUPLED)).any(axis=0)
        for level, k in ((release, _PREV_RELEASE), (gripper, _PREV_GRIPPER),
                         (reload, _PREV_RELOAD), (unload, _PREV_UNLOAD)):
            active |= level != (rec[g0 + k] > 0.5)
        t = context.get_time()
        for j in np.flatnonzero(active):
            rec_j, xc_j, x_j = rec[:, j].copy(), xc[:, j].copy(), x[:, j].copy()
            xy = self._rack_xy[j]
            attachment_step(
                rec_j, xc_j, n=self.n, world=self.worlds[j], x=x_j, t=t,
                release=bool(release[j]), gripper=bool(gripper[j]),
                arm_q=arm_q[j], reload=bool(reload[j]),
                unload=bool(unload[j]),
                hand=hand_position(x_j, self._depth[j]),
                rack_position=lambda i, xy=xy: rack_position(xy, i))
            rec[:, j], xc[:, j] = rec_j, xc_j
        state.get_mutable_discrete_state(self._xd_index).SetFromVector(
            rec.ravel())
        state.get_mutable_continuous_state().SetFromVector(xc.ravel())
        return EventStatus.Succeeded()

    # ------------------------------------------------------------ outputs
    def _sample_readings(self, j: int, r: np.ndarray) -> tuple:
        """(payload_count, coupling_force_z, is_holding) of sample j's
        record column ``r``; memoised on the record's exact bytes (most
        updates leave most records as they were)."""
        key = r.tobytes()
        memo = self._readings_of[j]
        if memo is not None and memo[0] == key:
            return memo[1]
        n = self.n
        out = (payload_count(r, n),
               coupling_force_z(r, n, self.worlds[j].coupling_force),
               is_holding(r, n))
        self._readings_of[j] = (key, out)
        return out

    def _calc_readings(self, context, value):
        rec, n = self._rec(context), self.n
        st = rec[_STATUS:_NREC * n:_NREC].astype(int)        # (n, N)
        rows = [self._sample_readings(j, rec[:, j]) for j in range(self.N)]
        value.set_value((
            st,
            np.array([r[0] for r in rows]),
            np.array([r[1] for r in rows]),
            np.array([r[2] for r in rows])))

    def _calc_force(self, context, output):
        f = np.zeros((3, self.N))
        f[2] = self._readings.Eval(context)[2]
        output.SetFromVector(f.ravel())

    def _calc_positions(self, context, output):
        n, N = self.n, self.N
        X = self._xc(context)
        # Every capsule's own position, then the carried ones at the hand.
        P = X.reshape(n, 6, N)[:, :3, :].copy()               # (n, 3, N)
        st = self._readings.Eval(context)[0]
        if (st == CapsuleStatus.IN_HAND).any():
            rec = self._rec(context)
            x = self._state_port.Eval(context).reshape(12, N)
            for i, j in zip(*np.nonzero(st == CapsuleStatus.IN_HAND)):
                P[i, :, j] = capsule_position(rec[:, j], X[:, j], i,
                                              x[:, j], self._depth[j])
        output.SetFromVector(P.ravel())

    # ------------------------------------------------------------ records
    def records(self, context, j: int) -> list[dict]:
        """SensorCapsules.records of sample j: per capsule, status, impact
        (time, point, speed, energy), grasp (time, offset), delivery."""
        if not 0 <= j < self.N:
            raise ValueError(f"{_OWNER}.records: j = {j!r}; allowed: "
                             f"0 .. {self.N - 1}")
        return capsule_records(self._rec(context)[:, j], self.n,
                               self.params[j].mass)

    def statuses(self, context, j: int) -> list[int]:
        """The CapsuleStatus codes of sample j's capsules."""
        return [int(s) for s in self._readings.Eval(context)[0][:, j]]


__all__ = ["BatchSensorCapsules"]
