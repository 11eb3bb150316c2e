# Section 6.4.1: ADRC (ESO Eq 4.66, law Eq 4.67 with PD Eq 4.83, Table 6.3)
# on the quadrotor without disturbances (Plant A, Table 6.1 inertia);
# references of Section 6.2. Simulink: Fig 6.70.
description: ADRC, Plant A, no disturbances; ESO estimates and total disturbance per channel
section: "6.4.1"
duration: 20.0
plant: {model: A}
controller: {type: adrc, position_loop: true}
reference: {z: 5.0, x: 5.0, y: 5.0, psi_deg: 5.0}
figures:
  - {number: "6.24", kind: state, channel: z, title: "Altitude Dynamics (ADRC)", file: fig6_24_altitude_adrc}
  - {number: "6.25", kind: disturbance, channel: z, title: "Estimation of Total Disturbance in Altitude Dynamics (ADRC)", file: fig6_25_disturbance_altitude_adrc}
  - {number: "6.26", kind: input, channel: U1, title: "U1 Control Input (ADRC)", file: fig6_26_U1_adrc}
  - {number: "6.27", kind: state, channel: phi, title: "Roll Dynamics (ADRC)", file: fig6_27_roll_adrc}
  - {number: "6.28", kind: disturbance, channel: phi, title: "Estimation of Total Disturbance in Roll Dynamics (ADRC)", file: fig6_28_disturbance_roll_adrc}
  - {number: "6.29", kind: input, channel: U2, title: "U2 Control Input (ADRC)", file: fig6_29_U2_adrc}
  - {number: "6.30", kind: state, channel: theta, title: "Pitch Dynamics (ADRC)", file: fig6_30_pitch_adrc}
  - {number: "6.31", kind: disturbance, channel: theta, title: "Estimation of Total Disturbance in Pitch Dynamics (ADRC)", file: fig6_31_disturbance_pitch_adrc}
  - {number: "6.32", kind: input, channel: U3, title: "U3 Control Input (ADRC)", file: fig6_32_U3_adrc}
  - {number: "6.33", kind: state, channel: psi, title: "Yaw Dynamics (ADRC)", file: fig6_33_yaw_adrc}
  - {number: "6.34", kind: disturbance, channel: psi, title: "Estimation of Total Disturbance in Yaw Dynamics (ADRC)", file: fig6_34_disturbance_yaw_adrc}
  - {number: "6.35", kind: input, channel: U4, title: "U4 Control Input (ADRC)", file: fig6_35_U4_adrc}
  - {number: "6.36", kind: state, channel: x, title: "Dynamics of x Translation (ADRC)", file: fig6_36_x_adrc}
  - {number: "6.37", kind: state, channel: y, title: "Dynamics of y Translation (ADRC)", file: fig6_37_y_adrc}
