# The thesis's controllers on trial: the whole missions of
# mc_mission.yaml (same seeds, thesis wind of Eq 3.26, sigma_z = 0.14 m)
# with the thesis's own landing design, landing_controller: thesis
# (Table 6.3 on roll/pitch/yaw, Table 6.4's noise-modified altitude ESO,
# b0 = G, as printed). The thesis's conditions include its plain scene (the
# VREP floor of Section 5.4): field: flat. Paired with
# mc_thesis_conditions_mission.yaml (imu_aided, the same seeds and field).
description: short missions with the thesis landing controller, thesis wind, sigma_z 0.14 m
kind: mission
mission: short
field: flat
n: 300
seed: 8123
workers: 2
landing_controller: thesis
# RK3 with error control (the mission's fixed 10 ms RK2 step blows up in hard
# skid contact: 51/300 diverged_velocity/below_ground with it, see report).
mission_integrator: rk3_error_controlled
capsule_x: [1.5, 2.5]
capsule_y: [1.0, 2.0]
position_error_max: 1.5
noise_sigma_z: 0.14
mass_variation: 0.0
inertia_variation: 0.0
wind:
  sinusoid: true
  dryden: {enabled: false}
