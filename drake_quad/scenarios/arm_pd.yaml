# Section 6.4.4: the prismatic arm (Eq 3.29) under the PD of Eq 4.100
# (Table 6.5: kp = 1.3, kd = 1.1) extends the end effector 10 cm while the
# vehicle (backstepping, Plant B) hovers at 5 m. Simulink: Fig 6.74.
description: Prismatic-arm PD (Eq 4.100, Table 6.5) extends the end effector 10 cm during a 5 m hover
section: "6.4.4"
duration: 6.0
initial_state: {z: 5.0}
plant: {model: B, payload_attached: true}
controller: {type: backstepping, position_loop: true}
reference: {z: 5.0, x: 0.0, y: 0.0, psi_deg: 0.0}
arm: {reference: 0.10}
figures:
  - {number: "6.57", kind: arm_position, title: "Prismatic Arm position dynamics (PD Controller)", file: fig6_57_arm_position}
  - {number: "6.58", kind: arm_velocity, title: "Velocity dynamics (PD Controller)", file: fig6_58_arm_velocity}
  - {number: "6.59", kind: arm_input, title: "Controller Input U_tau (PD Controller)", file: fig6_59_arm_input}
