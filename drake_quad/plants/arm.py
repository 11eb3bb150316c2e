"""The 1-DOF prismatic arm, Eq 3.29 / Eq 4.6, with stroke limits, of batch
width n (drake_quad.plants.width)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import (
    BasicVector_, LeafSystem_, SystemScalarConverter)
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.checks.ranges import check_range
from drake_quad.plants import scalar_math as sm
from drake_quad.plants.parameters import ArmParams
from drake_quad.plants.width import check_width

# [rad/s] natural frequency of the critically damped end stops.
END_STOP_FREQUENCY = 200.0


def arm_dynamics(x, U_tau, *, mass, gravity, stroke_min, stroke_max,
                 w_stop=END_STOP_FREQUENCY):
    """Eq 3.29: q' = v, v' = U_tau/m - g, plus end stops at the stroke limits.

    Beyond a limit a critically damped spring (``w_stop``) pushes the joint
    back; it only pushes, never pulls (unilateral), so the arm rests on a
    stop with at most (U_tau/m - g)/w_stop^2 of overtravel.
    """
    q, v = x
    acc = U_tau / mass - gravity
    over = q - stroke_max
    under = stroke_min - q
    acc = acc - sm.where_positive(
        over, sm.relu(w_stop * w_stop * over + 2.0 * w_stop * v), 0.0 * q)
    acc = acc + sm.where_positive(
        under, sm.relu(w_stop * w_stop * under - 2.0 * w_stop * v), 0.0 * q)
    return [v, acc]


def _arm_rows(arms, n: int):
    """(mass, stroke_min, stroke_max) of the per-sample ``arms``: floats
    where every sample has the same value, else (n,) arrays."""
    def row(name):
        v = np.array([getattr(a, name) for a in arms], dtype=float)
        return float(v[0]) if n == 1 or np.all(v == v[0]) else v
    return row("mass"), row("stroke_min"), row("stroke_max")


@TemplateSystem.define("PrismaticArm_")
def PrismaticArm_(T):

    class Impl(LeafSystem_[T]):
        """The prismatic joint of Section 3.5.5 (Eq 3.29).

        .. pydrake_system::

            name: PrismaticArm
            input_ports:
            - U_tau
            output_ports:
            - arm_state

        - ``U_tau`` [N]: joint actuation of Eq 3.29.
        - ``arm_state`` [m, m/s]: end-effector stroke q (0 retracted,
          ``stroke_max`` fully extended) and its rate. Not direct feedthrough.

        Width ``n`` (drake_quad.plants.width): ``U_tau`` (n) and
        ``arm_state`` (2 n: every sample's stroke, then every rate),
        component-major, the same :func:`arm_dynamics` on (n,) rows;
        ``params`` one ArmParams shared or a sequence of n (one per
        sample); each sample starts at rest at its ``stroke_min``;
        ``gravity`` shared. At n = 1 the system supports scalar conversion
        (AutoDiffXd, Expression); at n > 1 it is float only.
        """

        def _construct(self, params=None, gravity: float = 9.81, *,
                       n: int = 1, converter=None):
            n = check_width(n, "PrismaticArm")
            if n > 1:
                if T is not float:
                    raise ValueError(f"PrismaticArm: n = {n} is float only; "
                                     "scalar conversion needs n = 1")
                converter = SystemScalarConverter()  # float only
            LeafSystem_[T].__init__(self, converter)
            params = ArmParams() if params is None else params
            arms = ([params] * n if isinstance(params, ArmParams)
                    else list(params))
            if len(arms) != n or not all(isinstance(a, ArmParams)
                                         for a in arms):
                raise ValueError(
                    f"PrismaticArm.params: one ArmParams or a sequence of "
                    f"{n} ArmParams (one per sample), got {params!r}")
            check_range("PrismaticArm.gravity", gravity, 0.0, 100.0,
                        unit="m/s^2")
            self._params = params
            self.n = n
            self._gravity = float(gravity)
            self._mass, self._lo, self._hi = _arm_rows(arms, n)
            # The one sample's parameters at n = 1 (its fast path).
            self._single = arms[0] if n == 1 else None
            self._U = self.DeclareVectorInputPort("U_tau", n)
            x0 = np.concatenate([[a.stroke_min for a in arms], np.zeros(n)])
            index = self.DeclareContinuousState(BasicVector_[T](x0), n, n, 0)
            self.DeclareStateOutputPort("arm_state", index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._gravity, n=other.n,
                            converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector()
            p = self._single
            if p is None:  # n > 1 (float): the (n,) rows q, v
                x = x.value().reshape(2, self.n)
                derivatives.SetFromVector(np.concatenate(arm_dynamics(
                    (x[0], x[1]), self._U.Eval(context),
                    mass=self._mass, gravity=self._gravity,
                    stroke_min=self._lo, stroke_max=self._hi)))
                return
            u = self._U.Eval(context)[0]
            if T is float:  # plain floats (numpy scalars are slower)
                x, u = x.value().tolist(), u.item()
            else:
                x = x.CopyToVector()
            derivatives.SetFromVector(arm_dynamics(
                x, u, mass=p.mass, gravity=self._gravity,
                stroke_min=p.stroke_min, stroke_max=p.stroke_max))

    return Impl


PrismaticArm = PrismaticArm_[None]
