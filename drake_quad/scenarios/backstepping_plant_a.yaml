# Section 6.3.1: backstepping on Plant A (Eq 4.1, no disturbances), Table 6.2
# gains, references of Section 6.2 (z = x = y = 5 m, yaw 5 deg; roll and
# pitch come from the position loop of Eq 4.44-4.45). Simulink: Fig 6.68.
description: Backstepping, Plant A, no disturbances; tracks z = x = y = 5 m, yaw 5 deg
section: "6.3.1"
duration: 20.0
plant: {model: A}
controller: {type: backstepping, position_loop: true}
reference: {z: 5.0, x: 5.0, y: 5.0, psi_deg: 5.0}
figures:
  - {number: "6.2", kind: state, channel: z, title: "Altitude Dynamics (Backstepping)", file: fig6_2_altitude_backstepping}
  - {number: "6.3", kind: state, channel: phi, title: "Roll Dynamics Stabilized for y Translation (Backstepping)", file: fig6_3_roll_backstepping}
  - {number: "6.4", kind: state, channel: theta, title: "Pitch Dynamics Stabilized for x Translation (Backstepping)", file: fig6_4_pitch_backstepping}
  - {number: "6.5", kind: state, channel: psi, title: "Yaw Dynamics (Backstepping)", file: fig6_5_yaw_backstepping}
  - {number: "6.6", kind: state, channel: x, title: "Dynamics of x Translation (Backstepping)", file: fig6_6_x_backstepping}
  - {number: "6.7", kind: state, channel: y, title: "Dynamics of y Translation (Backstepping)", file: fig6_7_y_backstepping}
  - {number: "6.8", kind: input, channel: U1, title: "U1 Control Input (Backstepping)", file: fig6_8_U1_backstepping}
  - {number: "6.9", kind: input, channel: U2, title: "U2 Control Input (Backstepping)", file: fig6_9_U2_backstepping}
  - {number: "6.10", kind: input, channel: U3, title: "U3 Control Input (Backstepping)", file: fig6_10_U3_backstepping}
  - {number: "6.11", kind: input, channel: U4, title: "U4 Control Input (Backstepping)", file: fig6_11_U4_backstepping}
