"""The rotor mixer: Eq 3.7 (rotor speeds -> U) and Eq 3.8 (U -> rotor speeds).

Eq 3.8 takes square roots of expressions that go negative for large U2..U4 or
small U1; the mixer keeps each squared speed in [0, w_max^2] (by default
giving up collective thrust, then yaw, before roll/pitch), reports the
saturation, and gives back the U that the saturated rotors really produce
(Eq 3.7), together with Omega_r = -W1 + W2 - W3 + W4 for the plant's
gyroscopic term (Eq 3.2).
"""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import LeafSystem, ValueProducer

from drake_quad.plants.parameters import QuadrotorParams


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


def rotor_speeds_from_U(U, params: QuadrotorParams,
                        desaturation: str = "attitude_priority"):
    """Eq 3.8 with saturation.

    Returns (speeds [rad/s], U_achieved, saturated: bool). The squared speeds
    of Eq 3.8 must lie in [0, max_rotor_speed^2]. When they do not:

    - ``"clip"`` clips each squared speed on its own (the literal reading of
      Eq 3.8 with a saturation); a thrust request beyond the maximum then
      also wipes out the roll and pitch moments.
    - ``"attitude_priority"`` (default, as flight-controller mixers do)
      keeps the roll and pitch moments U2, U3: it first moves the collective
      (U1) into the feasible band, then gives up yaw (U4), and only then
      scales the roll/pitch moments down, so the vehicle never loses its
      attitude to a thrust request.
    """
    if desaturation not in DESATURATION_MODES:
        raise ValueError(
            f"desaturation = {desaturation!r}; allowed values: "
            f"{DESATURATION_MODES}")
    U1, U2, U3, U4 = (float(u) for u in U)
    kf, km, wmax2 = params.k_f, params.k_m, params.max_rotor_speed ** 2
    a, b, c = U1 / (4.0 * kf), 1.0 / (2.0 * kf), U4 / (4.0 * km)
    # Eq 3.8, squared speeds = collective a + differential part.
    rp = [b * U3, -b * U2, -b * U3, b * U2]     # roll/pitch part
    yw = [c, -c, c, -c]                          # yaw part
    sq = [a + rp[i] + yw[i] for i in range(4)]
    saturated = any(s < 0.0 or s > wmax2 for s in sq)
    if saturated and desaturation == "clip":
        sq = [min(max(s, 0.0), wmax2) for s in sq]
    elif saturated:
        k_yaw, k_rp = 1.0, 1.0
        spread_rp = max(rp) - min(rp)
        if spread_rp > wmax2:           # roll/pitch alone do not fit
            k_yaw, k_rp = 0.0, wmax2 / spread_rp
        else:
            d = [rp[i] + yw[i] for i in range(4)]
            if max(d) - min(d) > wmax2:  # give up as much yaw as needed
                # largest k in [0, 1] with spread(rp + k yw) <= wmax2
                lo, hi = 0.0, 1.0
                for _ in range(40):
                    mid = 0.5 * (lo + hi)
                    dm = [rp[i] + mid * yw[i] for i in range(4)]
                    lo, hi = (mid, hi) if max(dm) - min(dm) <= wmax2 \
                        else (lo, mid)
                k_yaw = lo
        d = [k_rp * rp[i] + k_yaw * yw[i] for i in range(4)]
        # Collective as close to the request as the band allows.
        a = min(max(a, -min(d)), wmax2 - max(d))
        sq = [min(max(a + di, 0.0), wmax2) for di in d]
    speeds = [math.sqrt(s) for s in sq]
    U_achieved = [kf * (sq[0] + sq[1] + sq[2] + sq[3]),
                  kf * (sq[3] - sq[1]),
                  kf * (sq[0] - sq[2]),
                  km * (sq[0] - sq[1] + sq[2] - sq[3])]
    return speeds, U_achieved, saturated


class RotorMixer(LeafSystem):
    """Eq 3.8 then Eq 3.7: commanded U -> saturated rotor speeds -> achieved U.

    .. pydrake_system::

        name: RotorMixer
        input_ports:
        - U_command
        output_ports:
        - U
        - rotor_speeds
        - Omega_r
        - saturated

    - ``U_command``: U1..U4 asked for by a controller.
    - ``U``: U1..U4 the saturated rotors produce (feed the plant's ``U``).
    - ``rotor_speeds`` [rad/s]: W1..W4, each in [0, max_rotor_speed].
    - ``Omega_r`` [rad/s]: -W1 + W2 - W3 + W4 (feed the plant's ``Omega_r``).
    - ``saturated``: 1 when any rotor hit 0 or the maximum speed, else 0.

    ``desaturation`` chooses what is given up when the rotors saturate (see
    :func:`rotor_speeds_from_U`): by default roll/pitch are kept, then yaw,
    and the collective thrust gives way first.

    All outputs are direct feedthrough of ``U_command`` (the plant has none,
    so a controller -> mixer -> plant loop is not algebraic). The outputs
    share one cache entry, so the mixing runs once per evaluation.
    """

    def __init__(self, *, params: QuadrotorParams | None = None,
                 desaturation: str = "attitude_priority"):
        super().__init__()
        self._params = QuadrotorParams() if params is None else params
        if desaturation not in DESATURATION_MODES:
            raise ValueError(
                f"RotorMixer.desaturation = {desaturation!r}; allowed values: "
                f"{DESATURATION_MODES}")
        self._desaturation = desaturation
        self._U_cmd = self.DeclareVectorInputPort("U_command", 4)
        self._cache = self.DeclareCacheEntry(
            description="mix",
            value_producer=ValueProducer(
                allocate=lambda: AbstractValue.Make(
                    (np.zeros(4), np.zeros(4), 0.0, 0.0)),
                calc=self._calc_mix),
            prerequisites_of_calc={self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort(
            "U", 4, lambda c, out: out.SetFromVector(self._mix(c)[1]),
            prerequisites_of_calc={self._cache.ticket()})
        self.DeclareVectorOutputPort(
            "rotor_speeds", 4,
            lambda c, out: out.SetFromVector(self._mix(c)[0]),
            prerequisites_of_calc={self._cache.ticket()})
        self.DeclareVectorOutputPort(
            "Omega_r", 1, lambda c, out: out.SetAtIndex(0, self._mix(c)[2]),
            prerequisites_of_calc={self._cache.ticket()})
        self.DeclareVectorOutputPort(
            "saturated", 1, lambda c, out: out.SetAtIndex(0, self._mix(c)[3]),
            prerequisites_of_calc={self._cache.ticket()})

    def _calc_mix(self, context, value):
        speeds, U, sat = rotor_speeds_from_U(
            self._U_cmd.Eval(context).tolist(), self._params,
            self._desaturation)
        Omega_r = -speeds[0] + speeds[1] - speeds[2] + speeds[3]
        value.set_value((np.array(speeds), np.array(U), Omega_r,
                         1.0 if sat else 0.0))

    def _mix(self, context):
        return self._cache.Eval(context)
