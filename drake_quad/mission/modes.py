"""Modes of the finite-state automaton (thesis Figs 5.2, 5.3) and the codes of
the supervisor's ``controller_mode`` output."""

from __future__ import annotations

import enum


class Mode(enum.IntEnum):
    """Supervisor modes. Deployment (5.2.1), retrieval (5.2.2), target search
    (5.4.5) and the terminal modes. The value is what the ``mode`` port emits."""
    IDLE = 0               # on the ground at base before the start, motors off
    TAKEOFF = 1            # climb to the cruise altitude above the base/ground
    FLY_TO_SURVEY = 2      # 5.2.1: fly to the survey point (x, y)
    ALTITUDE_ADJUST = 3    # 5.2.1: adjust altitude to z = h (release height)
    HOVER_RELEASE = 4      # 5.2.1: hold the release altitude (dwell)
    RELEASE = 5            # 5.2.1: open the fingers, the capsule falls
    CLIMB = 6              # climb back to the cruise altitude
    RETURN_TO_BASE = 7     # fly back to the base
    LAND = 8               # land at base along Eq 4.85 (ADRC, b0 = G)
    ON_GROUND = 9          # at base between sorties/phases (load, unload), motors off
    FLY_TO_STORED = 10     # 5.2.2: fly to the stored point (x*, y*)
    HOVER_CAMERA = 11      # 5.2.2: hover, camera on, look for the cap
    ALIGN = 12             # 5.4.5: vision set-points drive (x*, y*) -> (x, y)
    ATTITUDE_LOCK = 13     # 5.2.2: aligned; hold position and attitude
    DESCEND = 14           # 5.2.2: descend along Eq 4.85 (ADRC, b0 = G)
    TOUCHDOWN = 15         # on the ground above the capsule (settle)
    EXTEND_ARM = 16        # 5.2.2: extend the prismatic arm, fingers open
    GRASP = 17             # 5.2.2/5.3: close the fingers (capsule in the ZOR)
    LIFT_OFF = 18          # 5.2.2: break the ground coupling (0.98 N, Eq 6.1)
    SEARCH_CLIMB = 19      # 5.4.5: target not found: climb to widen the view
    SEARCH_PATTERN = 20    # 5.4.5: loiter/search around the stored point
    RETRACT = 21           # retract the arm on the ground before leaving
    DONE = 22              # mission complete, landed at base, motors off
    ABORTED = 23           # safe mode: landed at base after an abort, motors off


TERMINAL_MODES = (Mode.DONE, Mode.ABORTED)


class ControllerMode(enum.IntEnum):
    """What the ``controller_mode`` port selects (see ControllerSelector)."""
    FLIGHT = 0        # flight controller (backstepping + position loop)
    LANDING_ADRC = 1  # landing ADRC, ESO with b0 = G (Section 4.3.3)
    MOTORS_OFF = 2    # U = 0 (resting on the skids)


# Controller used in each mode.
CONTROLLER_OF_MODE = {m: ControllerMode.FLIGHT for m in Mode}
# The landing ADRC also holds the precision hovers (release, camera hover,
# alignment, attitude lock): it estimates the wind and gusts instead of
# being told them, and its x/y ESOs (gust_rejecting) remove the PD offset
# of the flight controller's position loop, which would otherwise throw
# the capsule or the alignment off by F/k_p under turbulence.
for _m in (Mode.HOVER_RELEASE, Mode.RELEASE, Mode.HOVER_CAMERA, Mode.ALIGN,
           Mode.ATTITUDE_LOCK, Mode.LAND, Mode.DESCEND, Mode.LIFT_OFF):
    CONTROLLER_OF_MODE[_m] = ControllerMode.LANDING_ADRC
# On the skids over the capsule (settle, arm out, grasp, arm back) the
# motors are off: the vehicle rests with its full weight on the skids (the
# most friction), and no position or attitude loop can wind up against
# the ground. With the loops running there, their ESOs estimated the skids'
# friction and levelling moment as disturbances, the roll/pitch torques
# grew, and the rotors pushed a landed vehicle 0.1 m sideways before the
# grasp (light Dryden). The landing ADRC's ESO keeps being fed the applied
# U (zero), so it takes over at the lift-off without a bump.
for _m in (Mode.IDLE, Mode.ON_GROUND, Mode.TOUCHDOWN, Mode.EXTEND_ARM,
           Mode.GRASP, Mode.RETRACT, Mode.DONE, Mode.ABORTED):
    CONTROLLER_OF_MODE[_m] = ControllerMode.MOTORS_OFF

# Modes with the camera on (5.2.2: "enters hover mode and the camera is
# switched on"; it stays on through alignment, search and the descent; once
# landed the camera, below the hand, is closer to the ground than the cap's
# top and sees nothing, so it is off).
CAMERA_MODES = frozenset({
    Mode.HOVER_CAMERA, Mode.ALIGN, Mode.ATTITUDE_LOCK, Mode.DESCEND,
    Mode.SEARCH_CLIMB, Mode.SEARCH_PATTERN})
