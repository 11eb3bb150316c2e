"""The prismatic arm's PD control (Eq 4.100) of N samples in one block.

Signals are component-major (entry i of sample j at i N + j,
drake_quad.plants.batch): ``arm_state`` (2 N) is every sample's stroke
then every sample's rate. The law is :func:`~drake_quad.control.arm_pd.
arm_pd_law` itself on (N,) arrays (one mass, one pair of gains and one
target per sample), and the block declares ArmPdController's event
(a periodic discrete update at ``period``, offset 0, state starting at
m_p g), so a batch of N reproduces N single controllers.
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem

from drake_quad.control.arm_pd import EXTENSION_TARGET, arm_pd_law
from drake_quad.control.gains import ArmPdGains, _check_number, check_period
from drake_quad.plants.parameters import ArmParams


def _per_sample(owner: str, name: str, value, n: int, kind) -> list:
    """``value`` itself N times when it is one ``kind``, else the list of N
    (each a ``kind``)."""
    if isinstance(value, kind):
        return [value] * n
    values = list(value)
    if len(values) != n or not all(isinstance(v, kind) for v in values):
        raise ValueError(f"{owner}.{name} must be one {kind.__name__} or "
                         f"{n} of them (one per sample), got {value!r}")
    return values


class BatchArmPdController(LeafSystem):
    """Eq 4.100 of N samples for :class:`drake_quad.plants.batch.
    BatchPrismaticArm`.

    .. pydrake_system::

        name: BatchArmPdController
        input_ports:
        - arm_state
        - arm_reference (optional)
        output_ports:
        - U_tau

    - ``arm_state`` (2 N) [m, m/s]: (q, q') of every sample.
    - ``arm_reference`` (2 N) [m, m/s]: (q_r, q_r') of every sample.
      Disconnected: (each sample's ``target``, 0).
    - ``U_tau`` (N) [N]. ``period`` None: continuous (direct
      feedthrough); > 0: sampled and held (ArmPdController's event).

    ``arms``: one ArmParams per sample (N = its length); ``gains``: one
    ArmPdGains for all or one per sample; ``target`` [m]: one for all or
    one per sample, each inside its arm's stroke.
    """

    def __init__(self, *, arms, gains: ArmPdGains | None = None,
                 gravity: float = 9.81, target=EXTENSION_TARGET,
                 period: float | None = None):
        super().__init__()
        owner = "BatchArmPdController"
        arms = list(arms)
        if not arms or not all(isinstance(a, ArmParams) for a in arms):
            raise ValueError(f"{owner}.arms must be a non-empty sequence of "
                             "ArmParams (one per sample)")
        self.n = n = len(arms)
        gains = _per_sample(owner, "gains",
                            ArmPdGains() if gains is None else gains, n,
                            ArmPdGains)
        targets = [target] * n if isinstance(target, (int, float)) \
            else list(target)
        if len(targets) != n:
            raise ValueError(f"{owner}.target must be a number or {n} of "
                             f"them, got {target!r}")
        _check_number(owner, "gravity", gravity, hi=100.0)
        for a, t in zip(arms, targets):
            _check_number(owner, "target", t, lo=a.stroke_min,
                          lo_open=False, hi=a.stroke_max)
        check_period(period)
        self.arms, self.gains, self.period = arms, gains, period
        self.gravity = float(gravity)
        self._mass = np.array([a.mass for a in arms])
        # Eq 4.100's gains as (N,) rows (arm_pd_law reads .kp and .kd).
        self._gain_rows = SimpleNamespace(
            kp=np.array([g.kp for g in gains]),
            kd=np.array([g.kd for g in gains]))
        self._target = np.array(targets, float)
        self._x = self.DeclareVectorInputPort("arm_state", 2 * n)
        self._ref = self.DeclareVectorInputPort("arm_reference", 2 * n)
        if period is None:
            self.DeclareVectorOutputPort(
                "U_tau", n, lambda c, o: o.SetFromVector(self._law(c)))
        else:
            idx = self.DeclareDiscreteState(
                BasicVector(self._mass * self.gravity))
            self.DeclarePeriodicDiscreteUpdateEvent(
                period_sec=period, offset_sec=0.0,
                update=lambda c, s: s.get_mutable_vector(0).SetFromVector(
                    self._law(c)))
            self.DeclareStateOutputPort("U_tau", idx)

    def _law(self, context) -> np.ndarray:
        q, dq = self._x.Eval(context).reshape(2, self.n)
        if self._ref.HasValue(context):
            q_r, dq_r = self._ref.Eval(context).reshape(2, self.n)
        else:
            q_r, dq_r = self._target, 0.0
        return arm_pd_law(q, dq, q_r, dq_r, mass=self._mass,
                          gravity=self.gravity, gains=self._gain_rows)


__all__ = ["BatchArmPdController"]

