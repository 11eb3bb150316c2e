# Whole deploy-and-retrieve missions (short base mission) in light Dryden
# turbulence (MIL-F-8785C low altitude, W20 = 15 kt) on top of the thesis
# wind, sigma_z = 0.14 m, mass and inertia +-10 %, rotor speed limit
# 90-100 %, stored-position error up to 1.5 m. Every draw becomes data of the
# mission scenario (mission.faults: turbulence, rotor_limit_factors, ...).
# The rotor limit is the one RotorMixer's (attitude priority), as in
# drake-quad mission.
# Target: >= 97 % inside the zone of reach, every miss ends safely
# (abort or return, never a crash).
description: short missions, light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: mission
mission: short
# The survey field the camera sees: realistic (textured ground, clutter, blue
# decoys, the sun and its shadows, image effects, buried caps; the default) or
# flat (thesis 5.4 plain scene, only on request).
field: realistic
n: 100
seed: 2029
workers: 2
# RK3 with error control: the mission's fixed 10 ms RK2 step is unstable in
# hard skid contact (rough touchdowns in turbulence), see MonteCarloConfig.
mission_integrator: rk3_error_controlled
capsule_x: [1.5, 2.5]
capsule_y: [1.0, 2.0]
position_error_max: 1.5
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
    wind_speed_20ft: 7.716666
    altitude: 3.0   # [m] the short mission's cruise altitude
