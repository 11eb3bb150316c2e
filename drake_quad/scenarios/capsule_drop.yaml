# Section 6.3.3: backstepping on Plant B hovering at 5 m drops the capsule
# (m-bar 2.0 -> 1.8 kg, inertia and z_G change) at t = 5 s. The controller
# keeps its with-capsule model, so the altitude keeps an offset (the thesis's
# "kink" that does not recover).
description: Backstepping, Plant B, capsule dropped at t = 5 s while hovering at 5 m
section: "6.3.3"
duration: 10.0
initial_state: {z: 5.0}
plant: {model: B, payload_attached: true}
controller: {type: backstepping, position_loop: true}
reference: {z: 5.0, x: 0.0, y: 0.0, psi_deg: 0.0}
payload: {drop_time: 5.0}
figures:
  - {number: "6.20", kind: state, channel: z, title: "Effect of Sensor Capsule drop on Altitude Dynamics at t = 5 s", file: fig6_20_altitude_capsule_drop}
  - {number: "6.21", kind: input, channel: U1, title: "U1 Control Input during drop", file: fig6_21_U1_capsule_drop}
