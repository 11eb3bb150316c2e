"""The wires of the mission diagram (thesis Fig 5.1), declared once.

The mission diagram (:func:`~drake_quad.mission.diagram.MakeMissionDiagram`,
of one mission or of a batch of n at width n) connects its blocks with
:func:`ConnectMission`, so a batch is wired as the mission a user flies,
port for port. A wire is made when
both of its ends exist: the optional blocks (accelerometer, transit
controller, navigation state, wind) bring their wires with them.

Why each wire is there:

- the flare's thrust ceiling is held by ``thrust_limit_hold`` at the
  control rate, like every command the controllers issue: the applied U
  then changes only at a tick, so the selector and the mixer run once per
  tick, not at every integrator stage;
- the landing ADRC's ESO sees the U the rotors really produce, whoever
  commands it (flight controller, flare ceiling, saturation): its estimates
  are right when it takes over (bumpless transfer);
- with the IMU-aided altitude observer, the supervisor's z and z' come from
  the landing ADRC's estimate (``navigation_state``), not from the
  0.14 m-noise measurement: the spool-down and touchdown evidence need the
  height of the skids to a few cm (z^ error std about 2.5 cm);
- backstepping for Plant B knows the wind (Section 4.2.5), and so does
  the online planner, which plans the thrust against it; ADRC estimates
  it;
- the supervisor knows when it released or grasped a capsule, so the
  backstepping model is told the mass changed (m-bar 2.0 <-> 1.8 kg): no
  altitude offset after the release (the thesis's fixed model keeps one,
  Section 6.3.3); ADRC needs no such input (its ESO estimates it);
- with the online planner (Section 7.3), the flight controller's
  reference comes from it: it passes the supervisor's through and, in the
  transit modes, replaces the position channels with its plan;
- the obstacle monitor reads the true state: a contact is the body's, not
  the measurement's.

An input that two wires feed takes the first whose source exists (the
online planner's reference before the supervisor's).
"""

from __future__ import annotations

import numpy as np

from drake_quad.plants.state import STATE_NAMES
from drake_quad.plants.width import FROZEN_PORT, SAMPLE_MASK

# The state port the controllers read (sensor noise's, or the plant's
# without noise) and the summed wind: ports, not named systems.
MEASURED, WIND = "<measured>", "<wind>"

# (source system, output port, destination system, input port). The
# vehicle's own wires (mixer -> plant U, Omega_r; plant -> sensor noise) are
# made with the vehicle (diagram.AddVehicle).
MISSION_WIRES = (
    ("plant", "state", "accelerometer", "state"),
    ("accelerometer", "acceleration", "landing_controller", "acceleration"),
    (MEASURED, "", "transit_controller", "state"),
    ("supervisor", "segment", "transit_controller", "segment"),
    ("supervisor", "controller_mode", "transit_controller",
     "controller_mode"),
    ("flight_controller", "U_command", "transit_controller", "U_flight"),
    ("transit_controller", "U_command", "controller_selector", "U_transit"),
    (MEASURED, "", "flight_controller", "state"),
    (MEASURED, "", "online_planner", "state"),
    ("supervisor", "reference", "online_planner", "reference"),
    ("supervisor", "segment", "online_planner", "segment"),
    ("supervisor", "mode", "online_planner", "mode"),
    ("online_planner", "reference", "flight_controller", "reference"),
    ("supervisor", "reference", "flight_controller", "reference"),
    (MEASURED, "", "landing_controller", "state"),
    ("supervisor", "reference", "landing_controller", "reference"),
    ("mixer", "Omega_r", "flight_controller", "Omega_r"),
    ("flight_controller", "U_command", "controller_selector", "U_flight"),
    ("landing_controller", "U_command", "controller_selector", "U_landing"),
    ("supervisor", "controller_mode", "controller_selector",
     "controller_mode"),
    ("supervisor", "thrust_limit", "thrust_limit_hold", "u"),
    ("thrust_limit_hold", "y", "controller_selector", "thrust_limit"),
    ("controller_selector", "U_command", "mixer", "U_command"),
    ("mixer", "U", "landing_controller", "U_applied"),
    (MEASURED, "", "navigation_state_mux", "u0"),
    ("landing_controller", "estimated_state", "navigation_state_mux", "u1"),
    ("navigation_state_mux", "y0", "navigation_state", "u"),
    ("navigation_state", "y", "supervisor", "state"),
    ("mixer", "U", "supervisor", "U"),
    (WIND, "", "plant", "wind"),
    (WIND, "", "flight_controller", "wind"),
    (WIND, "", "online_planner", "wind"),
    ("plant", "state", "capsules", "state"),
    ("supervisor", "release", "capsules", "release"),
    ("supervisor", "gripper_command", "capsules", "gripper_command"),
    ("supervisor", "reload", "capsules", "reload"),
    ("supervisor", "unload", "capsules", "unload"),
    ("capsules", "payload_attached", "plant", "payload_attached"),
    ("capsules", "payload_attached", "flight_controller", "payload_attached"),
    ("capsules", "external_force", "plant", "external_force"),
    ("capsules", "holding", "supervisor", "holding"),
    ("capsules", "payload_attached", "transit_controller", "payload_attached"),
    ("supervisor", "arm_command", "arm_controller", "arm_reference"),
    ("arm", "arm_state", "arm_controller", "arm_state"),
    ("arm_controller", "U_tau", "arm", "U_tau"),
    ("arm", "arm_state", "supervisor", "arm_state"),
    ("arm", "arm_state", "capsules", "arm_state"),
    ("plant", "state", "obstacle_monitor", "state"),
    # A diagram of width n > 1: the per-sample frozen flags (plants.width).
    (SAMPLE_MASK, FROZEN_PORT, "plant", FROZEN_PORT),
    (SAMPLE_MASK, FROZEN_PORT, "mixer", FROZEN_PORT),
    (SAMPLE_MASK, FROZEN_PORT, "supervisor", FROZEN_PORT),
    (SAMPLE_MASK, FROZEN_PORT, "capsules", FROZEN_PORT),
    (SAMPLE_MASK, FROZEN_PORT, "transit_controller", FROZEN_PORT),
)


def navigation_pick() -> np.ndarray:
    """The (12, 24) selection of ``navigation_state`` (a SparseMatrixGain):
    from [measured; landing ADRC estimate], the estimate's z and z', the
    measured rest."""
    pick = np.zeros((12, 24))
    for i, name in enumerate(STATE_NAMES):
        pick[i, i + 12 if name in ("z", "zdot") else i] = 1.0
    return pick


def ConnectMission(builder, systems: dict, *, measured, wind=None) -> int:
    """Makes every wire of :data:`MISSION_WIRES` whose ends are in
    ``systems`` (name -> system added to ``builder``; ``measured`` and
    ``wind`` are output ports, ``wind`` None: no wind). Without a
    ``navigation_state`` the supervisor reads ``measured``. Returns the
    number of wires made. An input fed by two wires takes the first
    whose source exists."""
    ports = {MEASURED: measured, WIND: wind}
    wires = MISSION_WIRES
    if "navigation_state" not in systems:
        wires += ((MEASURED, "", "supervisor", "state"),)
    made, fed = 0, set()
    for src, out, dst, inp in wires:
        if dst not in systems or (dst, inp) in fed:
            continue
        if src in ports:
            port = ports[src]
        elif src in systems:
            port = systems[src].GetOutputPort(out)
        else:
            continue
        if port is None:
            continue
        builder.Connect(port, systems[dst].GetInputPort(inp))
        fed.add((dst, inp))
        made += 1
    return made


__all__ = ["ConnectMission", "MEASURED", "MISSION_WIRES", "WIND",
           "navigation_pick"]
