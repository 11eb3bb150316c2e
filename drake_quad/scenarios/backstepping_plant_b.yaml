# Section 6.3.2: backstepping on Plant B (Eq 4.2: drag, ground effect, CoM
# offset, wind of Eq 3.26 with alpha = 0.1, beta = 0.25, n = 2), the
# disturbances known to the controller (Eq 4.59-4.62, Section 4.2.5).
# Simulink: Fig 6.69.
description: Backstepping, Plant B with drag, ground effect, CoM offset and known wind
section: "6.3.2"
duration: 20.0
plant: {model: B, payload_attached: true}
controller: {type: backstepping, position_loop: true}
reference: {z: 5.0, x: 5.0, y: 5.0, psi_deg: 5.0}
wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
figures:
  - {number: "6.12", kind: state, channel: z, title: "Altitude Dynamics (Backstepping Plant B)", file: fig6_12_altitude_backstepping_b}
  - {number: "6.13", kind: state, channel: phi, title: "Roll Dynamics (Backstepping Plant B)", file: fig6_13_roll_backstepping_b}
  - {number: "6.14", kind: state, channel: theta, title: "Pitch Dynamics (Backstepping Plant B)", file: fig6_14_pitch_backstepping_b}
  - {number: "6.15", kind: state, channel: psi, title: "Yaw Dynamics (Backstepping Plant B)", file: fig6_15_yaw_backstepping_b}
  - {number: "6.16", kind: input, channel: U1, title: "U1 Control Input (Backstepping Plant B)", file: fig6_16_U1_backstepping_b}
  - {number: "6.17", kind: input, channel: U2, title: "U2 Control Input (Backstepping Plant B)", file: fig6_17_U2_backstepping_b}
  - {number: "6.18", kind: input, channel: U3, title: "U3 Control Input (Backstepping Plant B)", file: fig6_18_U3_backstepping_b}
  - {number: "6.19", kind: input, channel: U4, title: "U4 Control Input (Backstepping Plant B)", file: fig6_19_U4_backstepping_b}
