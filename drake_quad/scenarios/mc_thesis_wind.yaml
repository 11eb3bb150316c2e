# Retrieval landings with the thesis wind (Eq 3.26, Section 6.4.2) and
# sigma_z = 0.14 m noise (Table 6.1); capsule anywhere in a 4 m x 4 m square,
# stored-position error up to 1.5 m, camera estimate error 2 cm per axis,
# nominal mass and inertia. Target: >= 99 % inside the zone of
# reach, 0 crashes, over 300 samples.
description: thesis wind + sigma_z 0.14 m, 300 seeded retrieval landings
kind: landing
n: 300
seed: 2026
workers: 2
duration: 20.0
capsule_x: [-2.0, 2.0]
capsule_y: [-2.0, 2.0]
position_error_max: 1.5
vision_sigma: 0.02
noise_sigma_z: 0.14
# IMU accelerometer of the imu_aided landing controller (the default):
# white noise per 10 ms sample and a per-sample constant bias drawn in
# [-imu_bias_max, imu_bias_max] per axis [m/s^2].
imu_sigma: 0.1
imu_bias_max: 0.1
mass_variation: 0.0
inertia_variation: 0.0
rotor_limit: [1.0, 1.0]
wind:
  sinusoid: true
  alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
  beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25]
  frequency: 2.0
  dryden: {enabled: false}
