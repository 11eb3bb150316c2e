"""The 1-DOF prismatic arm, Eq 3.29 / Eq 4.6, with stroke limits."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector_, LeafSystem_
from pydrake.systems.scalar_conversion import TemplateSystem

from drake_quad.plants import scalar_math as sm
from drake_quad.plants.parameters import ArmParams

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
        """

        def _construct(self, params: ArmParams | None = None,
                       gravity: float = 9.81, converter=None):
            LeafSystem_[T].__init__(self, converter)
            self._params = ArmParams() if params is None else params
            self._gravity = float(gravity)
            self._U = self.DeclareVectorInputPort("U_tau", 1)
            index = self.DeclareContinuousState(
                BasicVector_[T](np.array([self._params.stroke_min, 0.0])),
                1, 1, 0)
            self.DeclareStateOutputPort("arm_state", index)

        def _construct_copy(self, other, converter=None):
            Impl._construct(self, other._params, other._gravity,
                            converter=converter)

        def DoCalcTimeDerivatives(self, context, derivatives):
            x = context.get_continuous_state_vector()
            u = self._U.Eval(context)[0]
            p = self._params
            if T is float:  # plain floats (numpy scalars are slower)
                x, u = x.value().tolist(), u.item()
            else:
                x = x.CopyToVector()
            derivatives.SetFromVector(arm_dynamics(
                x, u, mass=p.mass,
                gravity=self._gravity, stroke_min=p.stroke_min,
                stroke_max=p.stroke_max))

    return Impl


PrismaticArm = PrismaticArm_[None]
