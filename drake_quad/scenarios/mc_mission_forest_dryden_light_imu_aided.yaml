# Whole deploy-and-retrieve missions through random forests (the mission of
# mission_forest: the online planner flies the transit legs; each sample its
# own forest, drawn from its seed, with one trunk not on the map) in light
# Dryden turbulence (MIL-F-8785C low altitude, W20 = 15 kt) on top of the
# thesis wind, sigma_z = 0.14 m, mass and inertia +-10 %, rotor speed limit
# 90-100 %, stored-position error up to 1.5 m. A contact of the body sphere
# with a trunk ends the sample as a crash; the body sphere's minimum
# clearance is a column of every row.
# Targets: >= 99 % success, no collision, every miss safe (an abort or
# return, never a crash); minimum clearance P5 > 0.
#   drake-quad montecarlo mc_mission_forest_dryden_light_imu_aided --out out/forest
description: forest missions (online planner), imu_aided landing controller, light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: mission
n: 100
seed: 5151
workers: 2
# Obstacles and the online planner fly one mission at a time.
batch_size: 1
# The base mission: mission_forest's sections, with the campaign's
# conditions. Each sample's draw replaces its survey point, stored-position
# error, seed, accelerometer bias and the true vehicle's factors.
scenario:
  description: Deploy and retrieve at (25, 15) through a random forest, online planner
  duration: 240.0
  base: [0.0, 0.0]
  cruise_altitude: 5.0
  release_height: 3.0
  required_impact_energy: 4.0
  cruise_speed: 3.0
  climb_speed: 1.5
  field: {realistic: false}
  transit:
    end_on_collision: true
    forest:
      density: 2.0              # [1/(100 m^2)] mean trunks per 100 m^2
      radius: [0.1, 0.5]        # [m] poles to trees
      height: [6.0, 12.0]       # [m] all above the cruise altitude
      extent: 4.0               # [m] the field's box: the sites' box grown by this
      clear_radius: 4.0         # [m] no trunk this close to a site
      min_gap: 0.5              # [m] between trunk surfaces
      popups:
        - {radius: 0.4, height: 10.0, along: 0.5}
    online_planner:
      enabled: true
      period: 0.1               # [s] re-plan period = knot spacing
      steps: 25                 # 2.5 s horizon
      max_tilt: 0.3490659       # [rad] 20 deg, body axis (a cone)
      keep_out_margin: 0.3      # [m] body sphere to trunk surface in the plan
      sensing_range: 8.0        # [m] an unmapped trunk becomes known this close
  # RK3 with error control (hard skid contact in turbulence).
  simulator: {integration_scheme: runge_kutta3, max_step_size: 0.01,
              use_error_control: true, accuracy: 1.0e-3}
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
  # [m/s^2] accelerometer white noise per 10 ms sample, per axis.
  imu: {sigma: [0.1, 0.1, 0.1]}
  faults:
    # Dryden turbulence: [m/s] W20 = 15 kt (light); [m] the cruise altitude.
    turbulence: {wind_speed_20ft: 7.716666, altitude: 5.0}
  # A campaign's samples record no replay.
  meshcat_period: 0.0
  save_frames: false
draws:
  capsule_x: [20.0, 26.0]    # [m] survey points 25-31 m from the base
  capsule_y: [12.0, 18.0]    # [m]
  position_error_max: 1.5    # [m]
  mass_variation: 0.1
  inertia_variation: 0.1
  rotor_limit: [0.9, 1.0]
  imu_bias_max: 0.1          # [m/s^2]
