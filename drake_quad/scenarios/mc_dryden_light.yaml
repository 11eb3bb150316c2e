# Retrieval landings in light Dryden turbulence (MIL-F-8785C low altitude,
# W20 = 15 kt) on top of the thesis wind, mass and inertia +-10 %, rotor
# speed limit 90-100 % of nominal, 1.5 m stored-position error. Target:
# >= 97 % inside the zone of reach, every miss ends safely.
description: light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: landing
n: 300
seed: 2027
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
mass_variation: 0.1
inertia_variation: 0.1
rotor_limit: [0.9, 1.0]
wind:
  sinusoid: true
  dryden:
    enabled: true
    wind_speed_20ft: 7.716666   # [m/s] 15 kt, light
    altitude: 5.0
