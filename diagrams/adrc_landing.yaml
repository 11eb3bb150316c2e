# Section 6.4.3: landing from 5 m on profile L1 of Eq 4.85 (alpha = 5,
# beta = 5, c = 5, gamma = 0.031: ends at the 0.150 m skid height) with ADRC
# on Plant B: the noise-modified altitude ESO of Eq 4.75/4.76 (Table 6.4),
# b0 = G (Section 4.3.3), sensor noise sigma_z = 0.14 m (Table 6.1), ground
# effect of Eq 3.25. Simulink: Fig 6.72.
description: ADRC landing on profile L1 (Eq 4.85) with sigma_z = 0.14 m noise and ground effect, Table 6.4
section: "6.4.3"
duration: 6.0
initial_state: {z: 5.0}
plant: {model: B, payload_attached: true}
controller: {type: adrc, position_loop: true, landing_eso: true}
reference:
  x: 0.0
  y: 0.0
  psi_deg: 0.0
  landing: {alpha: 5.0, beta: 5.0, c: 5.0, gamma: 0.031}
noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
seed: 6
figures:
  - {number: "6.50", kind: noise_integrator, title: "Effect of Integrator on Noise Signal", file: fig6_50_noise_integrator}
  - {number: "6.51", kind: ground_effect, title: "Ground Effect during Quadrotor Landing", file: fig6_51_ground_effect_landing}
  - {number: "6.52", kind: state, channel: z, title: "Quadrotor Landing (ADRC True and Estimated Altitude State)", file: fig6_52_altitude_landing}
  - {number: "6.53", kind: velocity, channel: z, title: "True and Estimated Quadrotor Velocity During Landing", file: fig6_53_velocity_landing}
  - {number: "6.54", kind: estimation_error, channel: z, title: "ESO Estimation Error in Altitude and Velocity", file: fig6_54_eso_error_landing}
  - {number: "6.55", kind: disturbance, channel: z, title: "Estimation of Total Disturbance during Landing", file: fig6_55_disturbance_landing}
  - {number: "6.56", kind: input, channel: U1, title: "U1 Control Input during Landing", file: fig6_56_U1_landing}
