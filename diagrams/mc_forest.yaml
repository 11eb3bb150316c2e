# Whole deploy-and-retrieve missions through random forests (the mission of
# diagrams/mission_forest.yaml: the online planner flies the transit legs;
# each sample its own forest, drawn from its seed, with one trunk not on
# the map) in light Dryden turbulence (MIL-F-8785C low altitude, W20 =
# 15 kt) on top of the thesis wind, sigma_z = 0.14 m, mass and inertia
# +-10 %, rotor speed limit 90-100 %, stored-position error up to 1.5 m.
# A contact of the body sphere with a trunk ends the sample as a crash; the
# body sphere's minimum clearance is a column of every row.
# Targets: >= 99 % success, no collision, every miss safe (an abort or
# return, never a crash); minimum clearance P5 > 0.
description: forest missions (online planner), light Dryden + thesis wind, mass/inertia +-10 %, rotor limits
kind: mission
mission: diagrams/mission_forest.yaml
# The flat field of 5.4: the forest, not the survey field, is under test.
field: flat
n: 100
seed: 5151
workers: 2
# Obstacles and the online planner fly the single path.
mission_batch_size: 1
# RK3 with error control, as mc_mission_dryden (hard skid contact in
# turbulence).
mission_integrator: rk3_error_controlled
# Survey points 25-31 m from the base, through the forest.
capsule_x: [20.0, 26.0]
capsule_y: [12.0, 18.0]
position_error_max: 1.5
noise_sigma_z: 0.14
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
    altitude: 5.0   # [m] the forest mission's cruise altitude
