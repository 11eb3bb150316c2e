# The thesis's controllers on trial: the project's imu_aided landing
# controller (the default) on the whole missions of
# mc_thesis_controller_mission.yaml: the same seeds, the thesis wind of
# Eq 3.26, sigma_z = 0.14 m, no Dryden, nominal mass and inertia, the
# thesis's plain scene (field: flat). The accelerometer has the default
# noise and bias of MonteCarloConfig.
description: short missions with the imu_aided landing controller, thesis wind, sigma_z 0.14 m
kind: mission
mission: short
field: flat
n: 300
seed: 8123
workers: 2
landing_controller: imu_aided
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
