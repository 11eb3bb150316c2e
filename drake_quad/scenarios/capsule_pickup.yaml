# Section 6.3.3: pick-up. Backstepping on Plant B lifts off from the skids
# (z = 0.15 m, deep in ground effect) against the 0.98 N ground-capsule
# coupling of Eq 6.1 for t < 1 s; the capsule is attached at t = 1 s
# (m-bar 1.8 -> 2.0 kg).
description: Backstepping, Plant B, lift-off from 0.15 m with the capsule (Eq 6.1 coupling 0.98 N, t < 1 s)
section: "6.3.3"
duration: 10.0
plant: {model: B, payload_attached: false}
controller: {type: backstepping, position_loop: true}
reference: {z: 5.0, x: 0.0, y: 0.0, psi_deg: 0.0}
payload: {attach_time: 1.0, coupling_force: 0.98, coupling_duration: 1.0}
figures:
  - {number: "6.22", kind: state, channel: z, title: "Effect of Lifting the Sensor Capsule on the Quadrotor Dynamics", file: fig6_22_altitude_capsule_pickup}
  - {number: "6.23", kind: input, channel: U1, title: "U1 Control Input During Pick-up", file: fig6_23_U1_capsule_pickup}
