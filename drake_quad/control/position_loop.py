"""The position loop of Eq 4.44-4.45, re-derived z-up (docs/control_derivation.md).

Small angles in the z-up translational equations give

    [x''; y''] = a_T [[sin psi, cos psi], [-cos psi, sin psi]] [phi; theta]

with a_T = U1/m the thrust acceleration. The matrix is a rotation (its
inverse is its transpose), so the roll/pitch set-points that produce the
accelerations asked for by the PD law of Eq 4.45 are

    phi_r   = (sin psi x''_r - cos psi y''_r) / a_T
    theta_r = (cos psi x''_r + sin psi y''_r) / a_T

each bounded to |eps| <= max_tilt (20 degrees, Section 4.2.4). At psi = 0:
theta_r = x''_r / a_T (positive pitch accelerates +x) and
phi_r = -y''_r / a_T (positive roll accelerates -y). Works on any scalar type.
"""

from __future__ import annotations

from pydrake.symbolic import Expression
from pydrake.symbolic import max as _sym_max

from drake_quad.plants import scalar_math as sm

# [m/s^2] lower bound on the thrust acceleration a_T used to invert Eq 4.44
# (guards the division when a controller asks for near-zero thrust).
MIN_THRUST_ACCELERATION = 1.0


def _maximum(a, b):
    """max(a, b); on Expression a symbolic max node, which evaluates each
    argument once (an if-then-else evaluates one of them twice, and nested
    ones blow the expression up exponentially)."""
    if isinstance(a, Expression) or isinstance(b, Expression):
        return _sym_max(a, b)
    return sm.maximum(a, b)


def clip(v, bound: float):
    """v limited to [-bound, bound], any scalar type."""
    return -_maximum(-_maximum(v, -bound), -bound)


def position_loop(x, ref, a_T, *, kpx, kdx, kpy, kdy, max_tilt):
    """Eq 4.45 then Eq 4.44 (z-up): (phi_r, theta_r) from the x/y errors.

    Args:
      x: the 12 states (thesis order); ref: the 18-entry reference.
      a_T: U1/m, the thrust acceleration the attitude loop will produce.
    The reference accelerations x''_ref, y''_ref are fed forward (zero for
    set-points, which makes this Eq 4.45 exactly).
    """
    psi, px, dx, py, dy = x[4], x[8], x[9], x[10], x[11]
    # Eq 4.45 (+ reference acceleration feedforward).
    ax = ref[14] + kpx * (ref[12] - px) + kdx * (ref[13] - dx)
    ay = ref[17] + kpy * (ref[15] - py) + kdy * (ref[16] - dy)
    a_T = _maximum(a_T, MIN_THRUST_ACCELERATION)
    s, c = sm.sin(psi), sm.cos(psi)
    # Eq 4.44 inverted (z-up).
    phi_r = (s * ax - c * ay) / a_T
    theta_r = (c * ax + s * ay) / a_T
    return clip(phi_r, max_tilt), clip(theta_r, max_tilt)
