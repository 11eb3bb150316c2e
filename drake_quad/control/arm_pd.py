"""PD control of the prismatic arm, Section 4.5 (Eq 4.98-4.100).

    e1 = q - q_r,  e2 = q' - q_r',   U_tau = m_p g - kp e1 - kd e2   (Eq 4.100)

With Eq 3.29 (q'' = U_tau/m_p - g) and a constant target the closed loop is
m_p e1'' + kd e1' + kp e1 = 0: Table 6.5 (kp = 1.3, kd = 1.1, m_p = 0.2 kg)
gives the real poles -1.72 and -3.78 1/s (overdamped, no overshoot).
"""

from __future__ import annotations


import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.control.gains import ArmPdGains, _check_number, check_period
from drake_quad.plants.parameters import ArmParams

# [m] Section 6.4.4: the end effector is extended by 10 cm.
EXTENSION_TARGET = 0.10


def arm_pd_law(q, dq, q_r, dq_r, *, mass, gravity, gains: ArmPdGains):
    """Eq 4.100."""
    return mass * gravity - gains.kp * (q - q_r) - gains.kd * (dq - dq_r)


def arm_closed_loop_poles(*, mass: float, gains: ArmPdGains) -> np.ndarray:
    """Roots of m_p s^2 + kd s + kp."""
    return np.roots([mass, gains.kd, gains.kp])


class ArmPdController(LeafSystem):
    """Eq 4.100 for :class:`drake_quad.plants.PrismaticArm`.

    .. pydrake_system::

        name: ArmPdController
        input_ports:
        - arm_state
        - arm_reference (optional)
        output_ports:
        - U_tau

    - ``arm_state`` [m, m/s]: (q, q') from the arm.
    - ``arm_reference`` [m, m/s]: (q_r, q_r'). Disconnected: (``target``, 0).
    - ``U_tau`` [N]: joint actuation. ``period`` None: continuous (direct
      feedthrough); > 0: sampled and held.
    """

    def __init__(self, *, arm: ArmParams | None = None,
                 gains: ArmPdGains | None = None, gravity: float = 9.81,
                 target: float = EXTENSION_TARGET,
                 period: float | None = None):
        super().__init__()
        self.arm = ArmParams() if arm is None else arm
        self.gains = ArmPdGains() if gains is None else gains
        _check_number("ArmPdController", "gravity", gravity, hi=100.0)
        _check_number("ArmPdController", "target", target,
                      lo=self.arm.stroke_min, lo_open=False,
                      hi=self.arm.stroke_max)
        check_period(period)
        self.gravity, self.target, self.period = float(gravity), target, period
        self._x = self.DeclareVectorInputPort("arm_state", 2)
        self._ref = self.DeclareVectorInputPort("arm_reference", 2)
        if period is None:
            self.DeclareVectorOutputPort(
                "U_tau", 1, lambda c, o: o.SetAtIndex(0, self._law(c)))
        else:
            idx = self.DeclareDiscreteState(
                BasicVector([self.arm.mass * self.gravity]))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=period, offset_sec=0.0,
                update=lambda c, s: s.get_mutable_vector(0).SetAtIndex(
                    0, self._law(c)))
            self.DeclareStateOutputPort("U_tau", idx)

    def _law(self, context) -> float:
        q, dq = self._x.Eval(context)
        if self._ref.HasValue(context):
            q_r, dq_r = self._ref.Eval(context)
        else:
            q_r, dq_r = self.target, 0.0
        return arm_pd_law(q, dq, q_r, dq_r, mass=self.arm.mass,
                          gravity=self.gravity, gains=self.gains)
