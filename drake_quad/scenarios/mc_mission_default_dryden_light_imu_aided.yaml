# The default deploy-and-retrieve mission of drake-quad mission (survey
# point (15, 20), 5 m cruise and camera altitude, release from 3 m, the
# resolved supervisor's dwells) flown by the imu_aided landing controller in
# light Dryden turbulence (MIL-F-8785C low altitude, W20 = 15 kt) on top of
# the thesis wind (Eq 3.26), with sigma_z = 0.14 m sensor noise and the
# camera in the loop over the realistic survey field. Each sample draws its
# survey point in a 1 m square, the stored-position error (up to 1.5 m), the
# true mass and inertia (+-10 %), the rotor speed limit (90-100 % of nominal)
# and the accelerometer bias. The longer descent (from 5 m, against 3 m in
# mc_mission_dryden_light_imu_aided) is where the landing margin is spent.
#   drake-quad montecarlo mc_mission_default_dryden_light_imu_aided --out out/mission_default_dryden
description: default missions, imu_aided landing controller, realistic field, light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: mission
n: 1000
seed: 61017
workers: 2
# The base mission: the sections of drake-quad mission (MissionScenario) at
# their defaults but for the integrator, the disturbances and the outputs.
scenario:
  landing_controller: imu_aided
  # RK3 with error control (accuracy 1e-3, steps <= 10 ms), as in every
  # mission campaign: rough touchdowns in hard skid contact need it.
  simulator: {integration_scheme: runge_kutta3, max_step_size: 0.01,
              use_error_control: true, accuracy: 1.0e-3}
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
  # [m/s^2] accelerometer white noise per 10 ms sample, per axis.
  imu: {sigma: [0.1, 0.1, 0.1]}
  faults:
    # Dryden turbulence: [m/s] W20 = 15 kt (light); [m] the cruise altitude.
    turbulence: {wind_speed_20ft: 7.716666, altitude: 5.0}
  # The realistic survey field of drake-quad mission, its ground textures at
  # 256 px per 2 m tile (7.8 mm a texel) as in mc_mission_dryden_light_imu_aided:
  # each sample's render engine holds its own ~34 textures, 0.7 MB each at
  # 256 px against 10.4 MB at 1024 px, and the detector finds the same caps
  # with the same false positives at 0.5-5 m at either size.
  field: {realistic: true, texture_px: 256}
  # A campaign's samples record no replay.
  meshcat_period: 0.0
  save_frames: false
draws:
  capsule_x: [14.5, 15.5]    # [m] survey point
  capsule_y: [19.5, 20.5]    # [m]
  position_error_max: 1.5    # [m]
  mass_variation: 0.1
  inertia_variation: 0.1
  rotor_limit: [0.9, 1.0]
  imu_bias_max: 0.1          # [m/s^2]
