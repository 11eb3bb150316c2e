"""The rotor mixer: Eq 3.7 (rotor speeds -> U) and Eq 3.8 (U -> rotor speeds).

Eq 3.8 takes square roots of expressions that go negative for large U2..U4 or
small U1; the mixer keeps each squared speed in [0, w_max_i^2] (one limit per
rotor; by default giving up collective thrust, then yaw, before roll/pitch),
reports the saturation, and gives back the U that the saturated rotors really produce
(Eq 3.7), together with Omega_r = -W1 + W2 - W3 + W4 for the plant's
gyroscopic term (Eq 3.2).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.width import FROZEN_PORT, check_width, frozen_mask


def mixer_matrix(k_f: float, k_m: float) -> np.ndarray:
    """Eq 3.7: U = M [W1^2, W2^2, W3^2, W4^2]."""
    return np.array([
        [k_f, k_f, k_f, k_f],
        [0.0, -k_f, 0.0, k_f],
        [k_f, 0.0, -k_f, 0.0],
        [k_m, -k_m, k_m, -k_m],
    ])


def U_from_rotor_speeds(speeds, params: QuadrotorParams) -> np.ndarray:
    """Eq 3.7 for rotor speeds [rad/s]."""
    w = np.asarray(speeds, dtype=float)
    return mixer_matrix(params.k_f, params.k_m) @ (w * w)


DESATURATION_MODES = ("attitude_priority", "clip")


def rotor_limits_squared(params: QuadrotorParams, limits=None) -> list:
    """[w_max_i^2] per rotor: ``limits`` [rad/s] (4 speeds) or, when None,
    ``params.max_rotor_speed`` for every rotor."""
    if limits is None:
        return [params.max_rotor_speed ** 2] * 4
    w = [float(v) for v in limits]
    if len(w) != 4 or not all(math.isfinite(v) and v > 0.0 for v in w):
        raise ValueError(f"rotor limits = {limits!r}; need 4 speeds in "
                         "(0, inf) rad/s")
    return [v * v for v in w]


def _largest_fraction(base, part, hi) -> float:
    """Largest k in [0, 1] with base_i + k part_i - base_j - k part_j <= hi_i
    for every pair (i, j): the differential part fits between 0 and each
    rotor's own limit (for some collective). ``base`` must fit on its own."""
    k = 1.0
    for i in range(4):
        for j in range(4):
            slope = part[i] - part[j]
            if slope > 0.0:
                k = min(k, (hi[i] - base[i] + base[j]) / slope)
    return max(k, 0.0)


def squared_speed_parts(U1, U2, U3, U4, kf: float, km: float):
    """Eq 3.8 as (collective a, roll/pitch part, yaw part, squared speeds
    a + parts) of rotors 1..4; floats or arrays (one entry per sample)."""
    a, b, c = U1 / (4.0 * kf), 1.0 / (2.0 * kf), U4 / (4.0 * km)
    rp = [b * U3, -b * U2, -b * U3, b * U2]     # roll/pitch part
    yw = [c, -c, c, -c]                          # yaw part
    return a, rp, yw, [a + rp[i] + yw[i] for i in range(4)]


def achieved_U(sq, kf: float, km: float) -> list:
    """Eq 3.7 of the squared rotor speeds ``sq`` (floats or arrays)."""
    return [kf * (sq[0] + sq[1] + sq[2] + sq[3]),
            kf * (sq[3] - sq[1]),
            kf * (sq[0] - sq[2]),
            km * (sq[0] - sq[1] + sq[2] - sq[3])]


def rotor_speeds_from_U(U, params: QuadrotorParams,
                        desaturation: str = "attitude_priority",
                        limits=None):
    """Eq 3.8 with saturation, one speed limit per rotor.

    Returns (speeds [rad/s], U_achieved, saturated: bool). The squared speeds
    of Eq 3.8 must lie in [0, w_max_i^2], w_max_i = ``limits[i]`` (default
    ``params.max_rotor_speed`` for all four). When they do not:

    - ``"clip"`` clips each squared speed on its own (the literal reading of
      Eq 3.8 with a saturation); a thrust request beyond the maximum then
      also wipes out the roll and pitch moments.
    - ``"attitude_priority"`` (default, as flight-controller mixers do)
      keeps the roll and pitch moments U2, U3: it first moves the collective
      (U1) into the feasible band, then gives up yaw (U4), and only then
      scales the roll/pitch moments down, so the vehicle never loses its
      attitude to a thrust request. With squared speeds a + d_i (collective
      a, differential part d), a feasible collective exists iff
      d_i - d_j <= w_max_i^2 for every pair (i, j); the yaw and roll/pitch
      fractions are the largest that keep this (closed form, pairwise).
    """
    if desaturation not in DESATURATION_MODES:
        raise ValueError(
            f"desaturation = {desaturation!r}; allowed values: "
            f"{DESATURATION_MODES}")
    U1, U2, U3, U4 = (float(u) for u in U)
    return _mix(U1, U2, U3, U4, params.k_f, params.k_m,
                rotor_limits_squared(params, limits), desaturation)


def _mix(U1: float, U2: float, U3: float, U4: float, kf: float, km: float,
         hi: list, desaturation: str):
    """:func:`rotor_speeds_from_U` on checked floats: ``hi`` the 4 squared
    speed limits, ``desaturation`` one of :data:`DESATURATION_MODES`."""
    a, rp, yw, sq = squared_speed_parts(U1, U2, U3, U4, kf, km)
    s0, s1, s2, s3 = sq
    saturated = (s0 < 0.0 or s0 > hi[0] or s1 < 0.0 or s1 > hi[1]
                 or s2 < 0.0 or s2 > hi[2] or s3 < 0.0 or s3 > hi[3])
    if saturated and desaturation == "clip":
        sq = [min(max(sq[i], 0.0), hi[i]) for i in range(4)]
    elif saturated:
        zero = [0.0] * 4
        # Roll/pitch alone: the largest fraction that fits (1 if they do).
        k_rp = _largest_fraction(zero, rp, hi)
        # Then as much yaw as fits beside them (none if they were scaled).
        k_yaw = _largest_fraction(rp, yw, hi) if k_rp >= 1.0 else 0.0
        d = [k_rp * rp[i] + k_yaw * yw[i] for i in range(4)]
        # Collective as close to the request as the band allows.
        a = min(max(a, max(-di for di in d)),
                min(hi[i] - d[i] for i in range(4)))
        sq = [min(max(a + d[i], 0.0), hi[i]) for i in range(4)]
    speeds = [math.sqrt(s) for s in sq]
    return speeds, achieved_U(sq, kf, km), saturated


def _per_sample_limits(params: QuadrotorParams, limits, n: int) -> tuple:
    """The mixer's ``limits`` as a tuple of 4 speeds (n = 1) or of n such
    tuples (n > 1): None -> the maximum speed, (4,) shared, (n, 4) per
    sample."""
    if limits is None:
        row = (params.max_rotor_speed,) * 4
        return row if n == 1 else (row,) * n
    a = np.asarray(limits, dtype=float)
    if a.ndim == 2 and a.shape[0] == n:
        each = [tuple(float(v) for v in r) for r in a]
    elif a.ndim <= 1:
        each = [tuple(float(v) for v in a.ravel())] * n
    else:
        raise ValueError(f"RotorMixer.limits has shape {a.shape}; allowed: "
                         f"(4,) or ({n}, 4) rad/s")
    for row in each:
        rotor_limits_squared(params, row)  # validated here
    return each[0] if n == 1 else tuple(each)


class RotorMixer(LeafSystem):
    """Eq 3.8 then Eq 3.7: commanded U -> saturated rotor speeds -> achieved U.

    .. pydrake_system::

        name: RotorMixer
        input_ports:
        - U_command
        - frozen (optional)
        output_ports:
        - U
        - rotor_speeds
        - Omega_r
        - saturated

    - ``U_command``: U1..U4 asked for by a controller.
    - ``U``: U1..U4 the saturated rotors produce (feed the plant's ``U``).
    - ``rotor_speeds`` [rad/s]: W1..W4, W_i in [0, limits[i]].
    - ``Omega_r`` [rad/s]: -W1 + W2 - W3 + W4 (feed the plant's ``Omega_r``).
    - ``saturated``: 1 when any rotor hit 0 or its maximum speed, else 0.

    ``limits`` [rad/s]: one maximum speed per rotor (a degraded motor or
    battery); None: ``params.max_rotor_speed`` for all four.

    ``desaturation`` chooses what is given up when the rotors saturate (see
    :func:`rotor_speeds_from_U`): by default roll/pitch are kept, then yaw,
    and the collective thrust gives way first.

    All outputs are direct feedthrough of ``U_command`` (the plant has none,
    so a controller -> mixer -> plant loop is not algebraic). The outputs
    share one cache entry, so the mixing runs once per evaluation (Drake
    recomputes it only when ``U_command`` may have changed).

    Width ``n`` (drake_quad.plants.width): ``U_command``, ``U`` and
    ``rotor_speeds`` 4 n, ``Omega_r`` and ``saturated`` n, component-major;
    ``limits`` (4,) shared or (n, 4) one row per sample. The samples
    inside their limits go through the Eq 3.8/3.7 helpers on (n,) rows,
    the saturated ones through :func:`rotor_speeds_from_U`'s desaturation
    one by one;
    ``frozen`` (n; > 0.5: that sample skips the saturated path, its U
    drives nothing; disconnected: none frozen).
    """

    def __init__(self, *, params: QuadrotorParams | None = None,
                 desaturation: str = "attitude_priority", limits=None,
                 n: int = 1):
        super().__init__()
        self.n = n = check_width(n, "RotorMixer")
        self._params = QuadrotorParams() if params is None else params
        self.limits = _per_sample_limits(self._params, limits, n)
        if desaturation not in DESATURATION_MODES:
            raise ValueError(
                f"RotorMixer.desaturation = {desaturation!r}; allowed values: "
                f"{DESATURATION_MODES}")
        self._desaturation = desaturation
        self._U_cmd = self.DeclareVectorInputPort("U_command", 4 * n)
        self._frozen = self.DeclareVectorInputPort(FROZEN_PORT, n)
        each = [self.limits] if n == 1 else self.limits
        self._hi = np.array([rotor_limits_squared(self._params, row)
                             for row in each]).T  # (4, n)
        self._hi_one = rotor_limits_squared(self._params, each[0])
        self._cache = self.DeclareCacheEntry(
            description="mix",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(
                    (np.zeros(4 * n), np.zeros(4 * n)) + (
                        (0.0, 0.0) if n == 1 else (np.zeros(n), np.zeros(n)))),
                calc=self._calc_mix if n == 1 else self._calc_mix_rows),
            prerequisites_of_calc={self.all_input_ports_ticket()})
        # The cache holds (rotor_speeds, U, Omega_r, saturated): arrays,
        # at n = 1 lists and floats.
        for name, size, k in (("U", 4, 1), ("rotor_speeds", 4, 0),
                              ("Omega_r", 1, 2), ("saturated", 1, 3)):
            self.DeclareVectorOutputPort(
                name, size * n, self._output_calc(k, scalar=n == 1 and
                                                  size == 1),
                prerequisites_of_calc={self._cache.ticket()})

    def _output_calc(self, k: int, *, scalar: bool):
        if scalar:
            return lambda c, out: out.SetAtIndex(0, self._cache.Eval(c)[k])
        if k == 3:  # the (n,) saturated flags are kept as booleans
            return lambda c, out: out.SetFromVector(
                self._cache.Eval(c)[3].astype(float))
        return lambda c, out: out.SetFromVector(self._cache.Eval(c)[k])

    def _calc_mix(self, context, value):
        # n = 1: rotor_speeds_from_U on floats, the squared limits computed
        # once (a frozen sample takes the rows path, which skips the
        # saturated fallback).
        if self._frozen.HasValue(context) and \
                self._frozen.Eval(context)[0] > 0.5:
            self._calc_mix_rows(context, value)
            return
        U1, U2, U3, U4 = self._U_cmd.Eval(context).tolist()
        speeds, U, sat = _mix(U1, U2, U3, U4, self._params.k_f,
                              self._params.k_m, self._hi_one,
                              self._desaturation)
        # Lists: converted only when an output is read.
        value.set_value((speeds, U,
                         -speeds[0] + speeds[1] - speeds[2] + speeds[3],
                         1.0 if sat else 0.0))

    def _calc_mix_rows(self, context, value):
        n = self.n
        kf, km = self._params.k_f, self._params.k_m
        Uc = self._U_cmd.Eval(context).reshape(4, n)
        sq = np.array(squared_speed_parts(*Uc, kf, km)[3])
        # A negative squared speed saturates: its sample is mixed again
        # below (unless frozen), so the clamp only spares numpy a warning.
        w = np.sqrt(np.maximum(sq, 0.0))
        U = np.array(achieved_U(sq, kf, km))
        saturated = ((sq < 0.0) | (sq > self._hi)).any(axis=0)
        if saturated.any():
            live = saturated & ~frozen_mask(self._frozen, context, n)
            for j in np.flatnonzero(live):
                speeds, U_j, _ = _mix(*Uc[:, j].tolist(), kf, km,
                                      self._hi[:, j].tolist(),
                                      self._desaturation)
                w[:, j], U[:, j] = speeds, U_j
        Omega_r = -w[0] + w[1] - w[2] + w[3]
        if n == 1:  # the n = 1 layout (floats), for a frozen sample
            Omega_r, saturated = Omega_r.item(), float(saturated[0])
        value.set_value((w.ravel(), U.ravel(), Omega_r, saturated))
