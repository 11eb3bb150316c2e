"""Modes of the finite-state automaton (thesis Figs 5.2, 5.3) and the codes of
the supervisor's ``controller_mode`` output. What each mode does (controller,
camera, arm, guards) is the table :data:`drake_quad.mission.supervisor.mode_spec.MODE_SPEC`."""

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


class ControllerMode(enum.IntEnum):
    """What the ``controller_mode`` port selects (see ControllerSelector)."""
    FLIGHT = 0        # flight controller (backstepping + position loop)
    LANDING_ADRC = 1  # landing ADRC, ESO with b0 = G (Section 4.3.3)
    MOTORS_OFF = 2    # U = 0 (resting on the skids)
    # TV-LQR along an optimised transit leg (mission ``transit`` enabled,
    # in the MODE_SPEC modes marked ``transit``; mission.transit.controller)
    TRANSIT_LQR = 3
