# The deterministic fault scenarios of drake_quad.campaigns.fault_catalog
# (FAULTS: a capsule missing, a landing beside it, a heavier payload, the
# camera blind for a while or for good, a gust during the descent, one
# rotor limited), each merged onto the short mission with the imu_aided
# landing controller, the thesis wind (Eq 3.26) and sigma_z = 0.14 m noise;
# each must end in its safe mode (DONE or ABORTED).
#   drake-quad montecarlo drake_quad/scenarios/mc_mission_faults.yaml --out out/mission_faults
description: fault scenarios on the short mission, imu_aided landing controller (each deterministic, each ends in its safe mode)
kind: faults
faults: []   # empty: all of FAULTS
workers: 2
# The base mission: the sections of drake-quad mission (MissionScenario),
# the short mission (survey point (2, 1.5), 3 m cruise, short dwells) at its
# fixed-step RK2 10 ms integrator; each fault overlays its own sections.
scenario:
  description: shortened deploy-and-retrieve mission
  duration: 150.0
  survey_points: [[2.0, 1.5]]
  position_error: [0.4, -0.3]
  cruise_altitude: 3.0
  release_height: 2.0
  required_impact_energy: 2.0
  landing_beta: 1.5
  supervisor: {arrive_dwell: 0.5, hover_dwell: 1.0, ground_dwell: 0.5,
               release_dwell: 0.5, camera_timeout: 1.5, search_look_dwell: 0.5}
  landing_controller: imu_aided
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
  # [m/s^2] accelerometer white noise per 10 ms sample, per axis.
  imu: {sigma: [0.1, 0.1, 0.1]}
  # The survey field the camera sees: realistic (textured ground, clutter,
  # blue decoys, the sun and its shadows, image effects, buried caps).
  field: {realistic: true}
  # A campaign's samples record no replay.
  meshcat_period: 0.0
  save_frames: false
