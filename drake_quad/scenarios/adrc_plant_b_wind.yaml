# Section 6.4.2: ADRC (Table 6.3) on Plant B with the wind of Eq 3.26
# (alpha_i = 0.1, beta = 0.25, n = 2) and the Eq 6.1 resisting force
# (0.98 N for t < 1 s). The ESOs are told nothing of either.
# Simulink: Fig 6.71.
description: ADRC, Plant B, wind alpha 0.1 beta 0.25 n 2 plus the Eq 6.1 force; ESO told nothing
section: "6.4.2"
duration: 20.0
plant: {model: B, payload_attached: true}
controller: {type: adrc, position_loop: true}
reference: {z: 5.0, x: 5.0, y: 5.0, psi_deg: 5.0}
wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
payload: {coupling_force: 0.98, coupling_duration: 1.0}
figures:
  - {number: "6.38", kind: state, channel: z, title: "Altitude Dynamics (ADRC Plant B)", file: fig6_38_altitude_adrc_b}
  - {number: "6.39", kind: disturbance, channel: z, title: "Estimation of Total Disturbance in Altitude Dynamics (ADRC Plant B)", file: fig6_39_disturbance_altitude_adrc_b}
  - {number: "6.40", kind: input, channel: U1, title: "U1 Control Input (ADRC Plant B)", file: fig6_40_U1_adrc_b}
  - {number: "6.41", kind: state, channel: phi, title: "Roll Dynamics (ADRC Plant B)", file: fig6_41_roll_adrc_b}
  - {number: "6.42", kind: disturbance, channel: phi, title: "Estimation of Total Disturbance in Roll Dynamics (ADRC Plant B)", file: fig6_42_disturbance_roll_adrc_b}
  - {number: "6.43", kind: input, channel: U2, title: "U2 Control Input (ADRC Plant B)", file: fig6_43_U2_adrc_b}
  - {number: "6.44", kind: state, channel: theta, title: "Pitch Dynamics (ADRC Plant B)", file: fig6_44_pitch_adrc_b}
  - {number: "6.45", kind: disturbance, channel: theta, title: "Estimation of Total Disturbance in Pitch Dynamics (ADRC Plant B)", file: fig6_45_disturbance_pitch_adrc_b}
  - {number: "6.46", kind: input, channel: U3, title: "U3 Control Input (ADRC Plant B)", file: fig6_46_U3_adrc_b}
  - {number: "6.47", kind: state, channel: psi, title: "Yaw Dynamics (ADRC Plant B)", file: fig6_47_yaw_adrc_b}
  - {number: "6.48", kind: disturbance, channel: psi, title: "Estimation of Total Disturbance in Yaw Dynamics (ADRC Plant B)", file: fig6_48_disturbance_yaw_adrc_b}
  - {number: "6.49", kind: input, channel: U4, title: "U4 Control Input (ADRC Plant B)", file: fig6_49_U4_adrc_b}
