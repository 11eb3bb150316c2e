"""The 12-state of Section 3.4 read by name, as Drake's authoring tutorial
does (``pydrake.common.containers.namedview``).

``x = [phi, phi', theta, theta', psi, psi', z, z', x, x', y, y']`` (thesis
order, z up). ``QuadrotorState(v)`` wraps a 12-vector without copying::

    s = QuadrotorState(x)
    s.z, s.zdot          # altitude [m] and climb rate [m/s] (x7, x8)
    s.x = 1.0            # writes into x
    QuadrotorState.Zero()  # a new zero state

Defined once here; ``plants.quadrotor.STATE_NAMES`` is this module's.
"""

from pydrake.common.containers import namedview

#: State names in thesis order (Section 3.4).
STATE_NAMES = ("phi", "phidot", "theta", "thetadot", "psi", "psidot",
               "z", "zdot", "x", "xdot", "y", "ydot")

QuadrotorState = namedview("QuadrotorState", STATE_NAMES)

__all__ = ["QuadrotorState", "STATE_NAMES"]
