"""PD control of the prismatic arm, Section 4.5 (Eq 4.98-4.100).

    e1 = q - q_r,  e2 = q' - q_r',   U_tau = m_p g - kp e1 - kd e2   (Eq 4.100)

With Eq 3.29 (q'' = U_tau/m_p - g) and a constant target the closed loop is
m_p e1'' + kd e1' + kp e1 = 0: Table 6.5 (kp = 1.3, kd = 1.1, m_p = 0.2 kg)
gives the real poles -1.72 and -3.78 1/s (overdamped, no overshoot).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.control.gains import ArmPdGains, _check_number, check_period
from drake_quad.plants.parameters import ArmParams
from drake_quad.plants.width import check_width, flat, rows

# [m] Section 6.4.4: the end effector is extended by 10 cm.
EXTENSION_TARGET = 0.10


def arm_pd_law(q, dq, q_r, dq_r, *, mass, gravity, gains: ArmPdGains):
    """Eq 4.100 (floats, or (n,) rows of a batch: ``mass`` and the gains'
    ``kp``, ``kd`` may be rows too)."""
    return mass * gravity - gains.kp * (q - q_r) - gains.kd * (dq - dq_r)


def arm_closed_loop_poles(*, mass: float, gains: ArmPdGains) -> np.ndarray:
    """Roots of m_p s^2 + kd s + kp."""
    return np.roots([mass, gains.kd, gains.kp])


def _per_sample(name: str, value, n: int, kind=None) -> list:
    """``value`` n times when it is one value (a ``kind``; None: a
    number), else the sequence of n (one per sample)."""
    if not isinstance(value, (list, tuple, np.ndarray)):
        return [value] * n
    values = list(value)
    if len(values) != n or (kind is not None and not all(
            isinstance(v, kind) for v in values)):
        what = "a number" if kind is None else f"one {kind.__name__}"
        raise ValueError(f"ArmPdController.{name} must be {what} or {n} of "
                         f"them (one per sample), got {value!r}")
    return values


class ArmPdController(LeafSystem):
    """Eq 4.100 for :class:`drake_quad.plants.PrismaticArm`, for ``n``
    samples side by side.

    .. pydrake_system::

        name: ArmPdController
        input_ports:
        - arm_state
        - arm_reference (optional)
        output_ports:
        - U_tau

    - ``arm_state`` (2 n) [m, m/s]: (q, q') from the arm.
    - ``arm_reference`` (2 n) [m, m/s]: (q_r, q_r'). Disconnected: (each
      sample's ``target``, 0).
    - ``U_tau`` (n) [N]: joint actuation. ``period`` None: continuous
      (direct feedthrough); > 0: sampled and held (a periodic discrete
      update at ``period``, offset 0, from m_p g).

    Ports are component-major (entry i of sample j at i n + j,
    drake_quad.plants.width). ``arm``, ``gains`` and ``target`` [m] are
    one value for every sample or a sequence of ``n`` (one per sample);
    each target lies inside its arm's stroke.
    """

    def __init__(self, *, arm: ArmParams | None = None,
                 gains: ArmPdGains | None = None, gravity: float = 9.81,
                 target=EXTENSION_TARGET,
                 period: float | None = None, n: int = 1):
        super().__init__()
        self.n = n = check_width(n, "ArmPdController")
        arms = _per_sample("arm", ArmParams() if arm is None else arm, n,
                           ArmParams)
        gain_list = _per_sample("gains", ArmPdGains() if gains is None
                                else gains, n, ArmPdGains)
        if not isinstance(arms[0], ArmParams) or not isinstance(
                gain_list[0], ArmPdGains):
            raise ValueError("ArmPdController: arm must be ArmParams and "
                             "gains ArmPdGains (one, or n of them)")
        targets = _per_sample("target", target, n)
        _check_number("ArmPdController", "gravity", gravity, hi=100.0)
        for a, t in zip(arms, targets):
            _check_number("ArmPdController", "target", t,
                          lo=a.stroke_min, lo_open=False, hi=a.stroke_max)
        check_period(period)
        self.arm, self.gains = arms[0], gain_list[0]
        self.gravity, self.target, self.period = float(gravity), target, period
        if n == 1:
            self._mass, self._gains = arms[0].mass, gain_list[0]
            self._target = targets[0]
        else:
            # Eq 4.100's constants as (n,) rows (arm_pd_law reads .kp, .kd).
            self._mass = np.array([a.mass for a in arms])
            self._gains = SimpleNamespace(
                kp=np.array([g.kp for g in gain_list]),
                kd=np.array([g.kd for g in gain_list]))
            self._target = np.array(targets, float)
        self._x = self.DeclareVectorInputPort("arm_state", 2 * n)
        self._ref = self.DeclareVectorInputPort("arm_reference", 2 * n)
        if n == 1:   # a float law: one entry set
            def put(vector, c):
                vector.SetAtIndex(0, self._law(c))
        else:
            def put(vector, c):
                vector.SetFromVector(self._law(c))
        if period is None:
            self.DeclareVectorOutputPort("U_tau", n, lambda c, o: put(o, c))
        else:
            idx = self.DeclareDiscreteState(BasicVector(
                flat([self._mass * self.gravity])))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=period, offset_sec=0.0,
                update=lambda c, s: put(s.get_mutable_vector(0), c))
            self.DeclareStateOutputPort("U_tau", idx)

    def _law(self, context):
        n = self.n
        q, dq = rows(self._x.Eval(context), 2, n)
        if self._ref.HasValue(context):
            q_r, dq_r = rows(self._ref.Eval(context), 2, n)
        else:
            q_r, dq_r = self._target, 0.0
        return arm_pd_law(q, dq, q_r, dq_r, mass=self._mass,
                          gravity=self.gravity, gains=self._gains)
