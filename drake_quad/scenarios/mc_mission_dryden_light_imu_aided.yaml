# Whole deploy-and-retrieve missions (drake_quad.mission, the loop of
# drake-quad mission) flown by the imu_aided landing controller in light
# Dryden turbulence (MIL-F-8785C low altitude, W20 = 15 kt) on top of the
# thesis wind (Eq 3.26), with sigma_z = 0.14 m sensor noise and the camera in
# the loop over the realistic survey field. Each sample draws its survey
# point in a 1 m square, the stored-position error (up to 1.5 m), the true
# mass and inertia (+-10 %), the rotor speed limit (90-100 % of nominal, the
# one RotorMixer's, attitude priority), the accelerometer bias and the
# turbulence's heading and initial state.
#   drake-quad montecarlo drake_quad/scenarios/mc_mission_dryden_light_imu_aided.yaml --out out/mission_dryden
description: short missions, imu_aided landing controller, realistic field, light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: mission
n: 1000
seed: 40441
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
  landing_controller: imu_aided
  # RK3 with error control (accuracy 1e-3, steps <= 10 ms): the fixed 10 ms
  # RK2 step of drake-quad mission is unstable in hard skid contact (the
  # contact's tilt/lateral damping scales with the normal load, h * 2 w_tilt
  # * load > 2 at load > 3.3), so rough touchdowns would blow up.
  simulator: {integration_scheme: runge_kutta3, max_step_size: 0.01,
              use_error_control: true, accuracy: 1.0e-3}
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
  # [m/s^2] accelerometer white noise per 10 ms sample, per axis.
  imu: {sigma: [0.1, 0.1, 0.1]}
  faults:
    # Dryden turbulence: [m/s] W20 = 15 kt (light); [m] the cruise altitude.
    turbulence: {wind_speed_20ft: 7.716666, altitude: 3.0}
  # The survey field the camera sees: realistic (textured ground, clutter,
  # blue decoys, the sun and its shadows, image effects, buried caps), its
  # ground textures at 256 px per 2 m tile (7.8 mm a texel): each sample's
  # render engine holds its own copy of the field's ~34 textures, 0.7 MB
  # each at 256 px against 10.4 MB at 1024 px (campaigns.memory), and the
  # detector finds the same caps with the same false positives on the same
  # frames at 0.5-5 m as at 1024 px.
  field: {realistic: true, texture_px: 256}
  # A campaign's samples record no replay.
  meshcat_period: 0.0
  save_frames: false
draws:
  capsule_x: [1.5, 2.5]      # [m] survey point
  capsule_y: [1.0, 2.0]      # [m]
  position_error_max: 1.5    # [m]
  mass_variation: 0.1
  inertia_variation: 0.1
  rotor_limit: [0.9, 1.0]
  imu_bias_max: 0.1          # [m/s^2]
