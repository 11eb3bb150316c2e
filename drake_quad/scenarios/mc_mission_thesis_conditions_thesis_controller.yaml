# Whole deploy-and-retrieve missions (drake_quad.mission, the loop of
# drake-quad mission) flown by the thesis's own landing design,
# landing_controller: thesis (Table 6.3 on roll, pitch and yaw, Table 6.4's
# noise-modified altitude ESO with b0 = G, as printed), under the thesis's
# conditions: the wind of Eq 3.26, sigma_z = 0.14 m sensor noise, no Dryden,
# nominal mass and inertia, and the thesis's plain scene. Each sample draws
# its survey point in a 1 m square and the stored-position error (up to
# 1.5 m). Paired with mc_mission_thesis_conditions_imu_aided.yaml (the same
# seeds and field).
#   drake-quad montecarlo drake_quad/scenarios/mc_mission_thesis_conditions_thesis_controller.yaml --out out/mission_thesis
description: short missions, thesis landing controller (Tables 6.3/6.4 as printed), thesis conditions (thesis wind, sigma_z 0.14 m, plain scene)
kind: mission
n: 300
seed: 61003
workers: 2
# The base mission: the sections of drake-quad mission (MissionScenario),
# the short mission (a survey point near (2, 1.5), 3 m cruise, short dwells).
# Each sample's draw replaces its survey point, stored-position error, seed,
# accelerometer bias and the true vehicle's factors.
scenario:
  description: shortened deploy-and-retrieve mission
  duration: 150.0
  cruise_altitude: 3.0
  release_height: 2.0
  required_impact_energy: 2.0
  landing_beta: 1.5
  supervisor: {arrive_dwell: 0.5, hover_dwell: 1.0, ground_dwell: 0.5,
               release_dwell: 0.5, camera_timeout: 1.5, search_look_dwell: 0.5}
  landing_controller: thesis
  # RK3 with error control (accuracy 1e-3, steps <= 10 ms): the fixed 10 ms
  # RK2 step of drake-quad mission is unstable in hard skid contact (the
  # contact's tilt/lateral damping scales with the normal load, h * 2 w_tilt
  # * load > 2 at load > 3.3), so rough touchdowns would blow up.
  simulator: {integration_scheme: runge_kutta3, max_step_size: 0.01,
              use_error_control: true, accuracy: 1.0e-3}
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
  # The thesis's plain scene (the VREP floor of Section 5.4).
  field: {realistic: false}
  # A campaign's samples record no replay.
  meshcat_period: 0.0
  save_frames: false
draws:
  capsule_x: [1.5, 2.5]      # [m] survey point
  capsule_y: [1.0, 2.0]      # [m]
  position_error_max: 1.5    # [m]
  mass_variation: 0.0
  inertia_variation: 0.0
  rotor_limit: [1.0, 1.0]
  imu_bias_max: 0.1          # [m/s^2]
