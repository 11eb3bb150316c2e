# Retrieval landings (the landing loop of drake_quad.campaigns.landing_loop)
# flown by the imu_aided landing controller in light Dryden turbulence
# (MIL-F-8785C low altitude, W20 = 15 kt) on top of the thesis wind (Eq
# 3.26), with sigma_z = 0.14 m sensor noise. Each sample draws the capsule
# position in a 4 m x 4 m square, the stored-position error (up to 1.5 m),
# the camera's estimate error (2 cm per axis), the true mass and inertia
# (+-10 %), the rotor speed limit (90-100 % of nominal, the one RotorMixer's,
# attitude priority), the accelerometer bias and the turbulence's heading
# and initial state.
#   drake-quad montecarlo diagrams/mc_landing_dryden_light_imu_aided.yaml --out out/landing_dryden
description: retrieval landings, imu_aided landing controller, light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: landing
n: 300
seed: 2027
workers: 2
# The sections the landing loop flies, as drake-quad mission reads them.
scenario:
  landing_controller: imu_aided
  # Eq 4.85 descent: beta [1/s], c [-], final height [m].
  landing_beta: 1.0
  landing_c: 5.0
  landing_final_height: 0.05
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
  # [m/s^2] accelerometer white noise per 10 ms sample, per axis.
  imu: {sigma: [0.1, 0.1, 0.1]}
  faults:
    # Dryden turbulence: [m/s] W20 = 15 kt (light); [m] the hover altitude.
    turbulence: {wind_speed_20ft: 7.716666, altitude: 5.0}
draws:
  capsule_x: [-2.0, 2.0]     # [m]
  capsule_y: [-2.0, 2.0]     # [m]
  position_error_max: 1.5    # [m]
  vision_sigma: 0.02         # [m]
  mass_variation: 0.1
  inertia_variation: 0.1
  rotor_limit: [0.9, 1.0]
  imu_bias_max: 0.1          # [m/s^2]
landing:
  altitude: 5.0              # [m] hover over the stored point
  transfer_time: 4.0         # [s] minimum-jerk transfer to the estimate
  descent_start: 6.0         # [s]
  duration: 20.0             # [s]
  simulator: {integration_scheme: runge_kutta2, max_step_size: 0.005, use_error_control: false}
