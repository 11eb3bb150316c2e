"""The capsules' physics and attachment rules, as plain functions on one
sample's record and state arrays of
:class:`drake_quad.mission.capsules.sensor_capsules.SensorCapsules` (thesis 5.2, Eq 5.1,
Eq 6.1), and the data that configure them (:class:`CapsuleWorld`,
:class:`CapsuleLayout`).

- :func:`capsule_fall_derivatives`: the fall under gravity and quadratic drag;
- :func:`in_zone_of_reach`: Eq 5.1;
- :func:`hand_position`: where a carried capsule's base is;
- :func:`attachment_step`: one periodic update of the attachment logic
  (impacts interpolated back to z = 0, release, grasp, let go, unload,
  reload, breakout of Eq 6.1's coupling);
- :func:`capsule_records`: the per-capsule results read from the record;
- :func:`check_capsule_layout`, :func:`initial_capsule_state`,
  :func:`rack_position`, :func:`capsule_drag_constant`: the start layout;
- :func:`record_readings`: the outputs read from the record (one sample's
  or, row-wise, n samples' at once).

SensorCapsules runs them for each sample of its batch.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass

import numpy as np

from drake_quad.plants import scalar_math as sm
from drake_quad.checks.ranges import check_int, check_range


class CapsuleStatus(enum.IntEnum):
    IN_HAND = 0
    FALLING = 1
    ON_GROUND = 2
    COUPLED = 3
    AT_BASE = 4


def in_zone_of_reach(offset_xy, zeta: float) -> bool:
    """Eq 5.1: x^T Lambda^-1 x <= 1 with Lambda = diag(zeta^2, zeta^2) (the
    thesis writes Lambda = diag(zeta1, zeta2) and calls the set a circle of
    radius zeta, which needs the squares), i.e. |x| <= zeta."""
    x = np.asarray(offset_xy, float)
    Lam_inv = np.diag([1.0 / zeta**2, 1.0 / zeta**2])
    return bool(x @ Lam_inv @ x <= 1.0 + 1e-12)


def capsule_fall_derivatives(v, *, mass, gravity, drag_k):
    """p' = v, v' = g - (k/m) |v| v (quadratic drag, k = rho Cd A / 2).
    Floats, or (N,) arrays (one entry per sample, plants.scalar_math)."""
    vx, vy, vz = v
    speed = sm.sqrt(vx * vx + vy * vy + vz * vz)
    c = drag_k * speed / mass
    return [vx, vy, vz, -c * vx, -c * vy, -gravity - c * vz]


@dataclass(frozen=True, kw_only=True)
class CapsuleWorld:
    """Physics around the capsules (project choices unless cited)."""
    # [kg/m^3] air density (ISA sea level).
    air_density: float = 1.225
    # [m/s^2] gravity (Table 6.1).
    gravity: float = 9.81
    # [N] downward pull of the soil on the grasped capsule (Eq 6.1: 0.98 N).
    coupling_force: float = 0.98
    # [m] rise of the vehicle above its grasp altitude that pulls the capsule
    # out of the soil (breaks the coupling).
    breakout_height: float = 0.02
    # [m] zone-of-reach radius zeta (Eq 5.1, 0.12 m).
    reach_radius: float = 0.12
    # [m] arm stroke above which the open hand surrounds a capsule on the
    # ground (the supervisor extends 0.10 m, Section 6.4.4).
    grasp_min_stroke: float = 0.08
    # [m] the body must be this low (landed: skid height 0.15 m + margin).
    grasp_max_altitude: float = 0.25
    # [Hz] rate of the attachment logic (release/grasp edges, impacts).
    rate_hz: float = 200.0

    def __post_init__(self):
        for name in ("air_density", "gravity", "coupling_force",
                     "breakout_height", "reach_radius", "grasp_min_stroke",
                     "grasp_max_altitude", "rate_hz"):
            check_range(f"CapsuleWorld.{name}", getattr(self, name), 0.0, 1e4)
        check_range("CapsuleWorld.rate_hz", self.rate_hz, 1.0, 1e4, unit="Hz")


@dataclass(frozen=True, kw_only=True)
class CapsuleLayout:
    """Where one vehicle's capsules start."""
    # Number of capsules (one per sortie), in [1, 64].
    count: int = 1
    # [m] (x, y) of each capsule lying on the ground at t = 0 (count
    # entries, None: that one is not on the ground); None: none is.
    initial_positions: tuple | None = None
    # Of the capsules not on the ground, how many (the first ones) start in
    # the hand; None: all of them. The rest start in the rack.
    in_hand: int | None = None
    # [m] (x, y) of the rack beside the base (rack_position).
    rack_xy: tuple = (0.0, 0.0)
    # [m] (x, y) of each capsule's cap from its base point once it rests
    # on the ground (count entries: a capsule leaning in the soil of the
    # realistic field, vision.capsule_geometry.cap_lean); the hand closes
    # on the cap, so the zone of reach (Eq 5.1) is measured to it. None:
    # upright capsules, the cap over the base.
    lean_offsets: tuple | None = None

    def __post_init__(self):
        check_capsule_layout("CapsuleLayout", self.count,
                             self.initial_positions, self.in_hand,
                             self.rack_xy)
        if self.lean_offsets is not None:
            if len(self.lean_offsets) != self.count:
                raise ValueError(
                    f"CapsuleLayout.lean_offsets: {len(self.lean_offsets)} "
                    f"entries; needs count = {self.count}")
            for i, d in enumerate(self.lean_offsets):
                check_range(f"CapsuleLayout.lean_offsets[{i}]",
                            math.hypot(*d), 0.0, 0.5, unit="m")

    def lean(self, i: int) -> tuple:
        """[m] (x, y) of capsule i's cap from its base point at rest."""
        return (0.0, 0.0) if self.lean_offsets is None \
            else tuple(self.lean_offsets[i])


# Discrete record per capsule.
(_STATUS, _T_IMP, _X_IMP, _Y_IMP, _V_IMP, _T_GRASP, _D_GRASP, _Z_GRASP,
 _T_DELIVER) = range(9)
_NREC = 9
# Globals after the records.
_PREV_RELEASE, _PREV_GRIPPER, _GRASPED, _PREV_RELOAD, _PREV_UNLOAD = range(5)
_NGLOBAL = 5


def statuses(rec, n: int) -> list[int]:
    """The :class:`CapsuleStatus` codes of the n capsules in record rec."""
    return [int(rec[_NREC * i + _STATUS]) for i in range(n)]


def hand_position(state, attach_depth: float) -> np.ndarray:
    """[m] Where a carried capsule's base is: attach_depth below the body
    origin along the body z axis."""
    phi, th, psi = state[0], state[2], state[4]
    # Third column of R_WB = Rz(psi) Ry(theta) Rx(phi).
    bz = np.array([
        math.cos(phi) * math.sin(th) * math.cos(psi)
        + math.sin(phi) * math.sin(psi),
        math.cos(phi) * math.sin(th) * math.sin(psi)
        - math.sin(phi) * math.cos(psi),
        math.cos(phi) * math.cos(th)])
    return (np.array([state[8], state[10], state[6]])
            - attach_depth * bz)


def _settle_impacts(rec, xc, status, n, t, gravity):
    """Falling capsules below z = 0 are put on the ground at the impact
    point, time and speed interpolated back to z = 0."""
    for i in range(n):
        if status[i] != CapsuleStatus.FALLING:
            continue
        p, v = xc[6 * i:6 * i + 3], xc[6 * i + 3:6 * i + 6]
        if p[2] > 0.0:
            continue
        tau = p[2] / v[2] if v[2] < 0.0 else 0.0   # time since impact
        p_imp = p - v * tau
        v_imp = v + np.array([0.0, 0.0, gravity]) * tau
        r = _NREC * i
        rec[r + _STATUS] = CapsuleStatus.ON_GROUND
        rec[r + _T_IMP] = t - tau
        rec[r + _X_IMP], rec[r + _Y_IMP] = p_imp[0], p_imp[1]
        rec[r + _V_IMP] = float(np.linalg.norm(v_imp))
        xc[6 * i:6 * i + 6] = (p_imp[0], p_imp[1], 0.0, 0.0, 0.0, 0.0)
        status[i] = CapsuleStatus.ON_GROUND


def _nearest_in_reach(xc, status, n, x, reach_radius, lean):
    """(index, horizontal distance) of the nearest capsule on the ground
    whose cap (its base point + ``lean(i)``) is inside the zone of reach
    (Eq 5.1) of the hand axis; (-1, inf) if none."""
    best, best_d = -1, math.inf
    for i in range(n):
        if status[i] != CapsuleStatus.ON_GROUND:
            continue
        off = xc[6 * i:6 * i + 2] + np.asarray(lean(i)) - np.array(
            [x[8], x[10]])
        dist = float(np.hypot(*off))
        if in_zone_of_reach(off, reach_radius) and dist < best_d:
            best, best_d = i, dist
    return best, best_d


def attachment_step(rec, xc, *, n, world, x, t, release, gripper, arm_q,
                    reload, unload, hand, rack_position,
                    lean=lambda i: (0.0, 0.0)) -> None:
    """One update of the attachment logic, in place on the record ``rec``
    (n records + the globals) and the continuous state ``xc``.

    ``x``: the true vehicle state (12); ``release``, ``gripper``, ``reload``,
    ``unload``: the inputs' levels (bool); ``arm_q``: the arm stroke [m]
    (inf when not connected); ``hand``: :func:`hand_position` at ``x``;
    ``rack_position(i)``: where capsule i is kept at base; ``lean(i)``:
    its cap's (x, y) from its base point at rest (CapsuleLayout.lean)."""
    w = world
    g0 = _NREC * n
    prev_release = rec[g0 + _PREV_RELEASE] > 0.5
    prev_gripper = rec[g0 + _PREV_GRIPPER] > 0.5
    grasped = int(rec[g0 + _GRASPED])
    status = statuses(rec, n)
    v_W = np.array([x[9], x[11], x[7]])

    # Impacts of falling capsules (interpolated back to z = 0).
    _settle_impacts(rec, xc, status, n, t, w.gravity)

    # Release: rising edge -> lowest-index carried capsule falls.
    if release and not prev_release:
        for i in range(n):
            if status[i] == CapsuleStatus.IN_HAND and i != grasped:
                rec[_NREC * i + _STATUS] = CapsuleStatus.FALLING
                xc[6 * i:6 * i + 3] = hand
                xc[6 * i + 3:6 * i + 6] = v_W
                status[i] = CapsuleStatus.FALLING
                break

    # Gripper closing: grasp the nearest capsule inside the ZOR.
    if gripper and not prev_gripper:
        landed = x[6] < w.grasp_max_altitude
        extended = arm_q >= w.grasp_min_stroke
        best, best_d = _nearest_in_reach(xc, status, n, x, w.reach_radius,
                                         lean)
        if landed and extended and best >= 0:
            r = _NREC * best
            rec[r + _STATUS] = CapsuleStatus.COUPLED
            rec[r + _T_GRASP], rec[r + _D_GRASP] = t, best_d
            rec[r + _Z_GRASP] = x[6]
            status[best] = CapsuleStatus.COUPLED
            grasped = best
    # Gripper opening: a grasped capsule is let go.
    if not gripper and prev_gripper and grasped >= 0:
        r = _NREC * grasped
        if status[grasped] == CapsuleStatus.COUPLED:
            rec[r + _STATUS] = CapsuleStatus.ON_GROUND
        elif status[grasped] == CapsuleStatus.IN_HAND:
            rec[r + _STATUS] = CapsuleStatus.FALLING
            xc[6 * grasped:6 * grasped + 3] = hand
            xc[6 * grasped + 3:6 * grasped + 6] = v_W
        grasped = -1
    landed = x[6] < w.grasp_max_altitude
    # Unload at base: the retrieved capsule goes from the hand to the
    # rack (delivered).
    if unload and not rec[g0 + _PREV_UNLOAD] > 0.5 and landed and \
            grasped >= 0 and status[grasped] == CapsuleStatus.IN_HAND:
        r = _NREC * grasped
        rec[r + _STATUS] = CapsuleStatus.AT_BASE
        rec[r + _T_DELIVER] = t
        xc[6 * grasped:6 * grasped + 6] = (*rack_position(grasped),
                                           0.0, 0.0, 0.0)
        status[grasped] = CapsuleStatus.AT_BASE
        grasped = -1
    # Reload at base: the next never-deployed capsule into the hand.
    if reload and not rec[g0 + _PREV_RELOAD] > 0.5 and landed and \
            CapsuleStatus.IN_HAND not in status and \
            CapsuleStatus.COUPLED not in status:
        for i in range(n):
            r = _NREC * i
            if status[i] == CapsuleStatus.AT_BASE and \
                    not np.isfinite(rec[r + _T_IMP]):
                rec[r + _STATUS] = CapsuleStatus.IN_HAND
                status[i] = CapsuleStatus.IN_HAND
                break
    # Breakout: the vehicle has pulled the capsule out of the soil.
    if grasped >= 0 and int(rec[_NREC * grasped + _STATUS]) == \
            CapsuleStatus.COUPLED:
        if x[6] > rec[_NREC * grasped + _Z_GRASP] + w.breakout_height:
            rec[_NREC * grasped + _STATUS] = CapsuleStatus.IN_HAND

    rec[g0 + _PREV_RELEASE] = 1.0 if release else 0.0
    rec[g0 + _PREV_GRIPPER] = 1.0 if gripper else 0.0
    rec[g0 + _GRASPED] = float(grasped)
    rec[g0 + _PREV_RELOAD] = 1.0 if reload else 0.0
    rec[g0 + _PREV_UNLOAD] = 1.0 if unload else 0.0


def capsule_records(rec, n: int, mass: float) -> list[dict]:
    """Per capsule: status, impact (time, point, speed, energy at ``mass``),
    grasp (time, horizontal offset from the hand axis), delivery to the
    rack (time)."""
    def num(v):
        return None if not np.isfinite(v) else float(v)

    out = []
    for i in range(n):
        r = rec[_NREC * i:_NREC * (i + 1)]
        out.append(dict(
            index=i, status=CapsuleStatus(int(r[_STATUS])).name,
            impact_time=num(r[_T_IMP]),
            impact_point=(None if not np.isfinite(r[_X_IMP])
                          else [float(r[_X_IMP]), float(r[_Y_IMP]), 0.0]),
            impact_speed=num(r[_V_IMP]),
            impact_energy=(None if not np.isfinite(r[_V_IMP]) else
                           0.5 * mass * float(r[_V_IMP])**2),
            grasp_time=num(r[_T_GRASP]),
            grasp_offset=num(r[_D_GRASP]),
            delivered_time=num(r[_T_DELIVER])))
    return out


def capsule_drag_constant(params, world) -> float:
    """[kg/m] Quadratic drag constant of the capsule falling axially:
    k = rho Cd A / 2 (``params``: CapsuleParams)."""
    area = math.pi * params.body_radius ** 2
    return 0.5 * world.air_density * params.drag_coefficient * area


def rack_position(rack_xy, i: int) -> tuple:
    """[m] Where capsule i is kept at base: a stowage pit below the ground
    at ``rack_xy`` (0.15 m apart in x; out of the camera's view, and not
    graspable)."""
    return (rack_xy[0] + 0.15 * i, rack_xy[1], -0.5)


def check_capsule_layout(owner: str, count, initial_positions, in_hand,
                         rack_xy) -> None:
    """ValueError naming the field of ``owner`` when the layout is bad."""
    check_int(f"{owner}.count", count, 1, 64)
    if initial_positions is not None and len(initial_positions) != count:
        raise ValueError(
            f"{owner}.initial_positions has "
            f"{len(initial_positions)} entries; need count = {count}")
    if in_hand is not None and (isinstance(in_hand, bool) or
                                not isinstance(in_hand, int) or
                                not 0 <= in_hand <= count):
        raise ValueError(f"{owner}.in_hand = {in_hand!r}; allowed:"
                         f" None or an integer in [0, count = {count}]")
    if len(rack_xy) != 2 or not all(math.isfinite(float(v))
                                    for v in rack_xy):
        raise ValueError(f"{owner}.rack_xy = {rack_xy!r}; must be "
                         "(x, y) [m]")


def initial_capsule_state(n: int, initial_positions, in_hand,
                          rack_xy) -> tuple[np.ndarray, np.ndarray]:
    """(continuous state [p, v] per capsule (6 n), record (n records + the
    globals)) at the start: capsules on the ground at ``initial_positions``
    (entries None: not on the ground), of the others the first ``in_hand``
    (None: all) carried, the rest at base (:func:`rack_position`)."""
    xc = np.zeros(6 * n)
    rec = np.full(_NREC * n + _NGLOBAL, np.nan)
    carried = 0
    for i in range(n):
        pos = None if initial_positions is None else initial_positions[i]
        if pos is not None:
            rec[_NREC * i + _STATUS] = CapsuleStatus.ON_GROUND
            xc[6 * i:6 * i + 3] = (float(pos[0]), float(pos[1]), 0.0)
        elif in_hand is None or carried < in_hand:
            rec[_NREC * i + _STATUS] = CapsuleStatus.IN_HAND
            carried += 1
        else:
            rec[_NREC * i + _STATUS] = CapsuleStatus.AT_BASE
            xc[6 * i:6 * i + 3] = rack_position(rack_xy, i)
    g0 = _NREC * n
    rec[g0 + _PREV_RELEASE] = 0.0
    rec[g0 + _PREV_GRIPPER] = 1.0
    rec[g0 + _GRASPED] = -1.0
    rec[g0 + _PREV_RELOAD] = 0.0
    rec[g0 + _PREV_UNLOAD] = 0.0
    return xc, rec


def record_readings(rec, count: int, coupling_force) -> tuple:
    """What the outputs read from a record, row-wise: ``rec`` holds the
    record's entries as rows (floats for one sample, (n,) arrays for n
    samples side by side; plants.width.rows), ``coupling_force`` [N] a
    float or one per sample. Returns (the ``count`` status rows, the
    number of capsules carried or grasped (the plant's
    ``payload_attached``), the world z of Eq 6.1's pull (-coupling_force
    while a grasped capsule is still held by the soil, else 0), the hand's
    proximity sensor (1 if the capsule taken at the last closing is in the
    hand, grasped or lifted, else 0)), each a float or an (n,) row."""
    grasped = rec[_NREC * count + _GRASPED]
    status = [rec[_NREC * i + _STATUS] for i in range(count)]
    payload, coupled, holding = 0, False, False
    for i, s in enumerate(status):
        held = s == CapsuleStatus.COUPLED
        carried = (s == CapsuleStatus.IN_HAND) | held
        payload = payload + carried
        coupled = coupled | held
        holding = holding | ((grasped == i) & carried)
    if isinstance(coupled, np.ndarray):
        return (status, payload.astype(float),
                np.where(coupled, -coupling_force, 0.0), holding.astype(float))
    return (status, float(payload), -coupling_force if coupled else 0.0,
            1.0 if holding else 0.0)


__all__ = ["CapsuleLayout", "CapsuleStatus", "CapsuleWorld", "attachment_step",
           "capsule_drag_constant", "capsule_fall_derivatives",
           "capsule_records", "check_capsule_layout",
           "hand_position", "in_zone_of_reach",
           "initial_capsule_state", "record_readings",
           "rack_position", "statuses"]
