# The default mission (deploy one capsule at the survey point of Fig 5.22,
# x = 15, y = 20, then retrieve it) with two cylinders standing on the
# straight line base -> survey point (as trajopt_transit.yaml) and
# the optimised transit legs on (thesis Section 7.3): each leg planned by
# Hermite-Simpson collocation with mesh refinement around the keep-outs
# (radius + keep_out_margin) before the flight, tracked by TV-LQR under the
# mission's wind and noise, re-planned from the current state when the
# horizontal tracking error exceeds replan_error.
#   drake-quad mission mission_transit --out DIR
#   ... --transit-comparison   (also with transit off: set-point legs)
# Units: SI (m, s, rad). Unknown keys are errors.
description: Deploy and retrieve at (15, 20) around two obstacles, optimised transit legs
seed: 0
duration: 260.0
base: [0.0, 0.0]
survey_points: [[15.0, 20.0]]
cruise_altitude: 5.0
release_height: 3.0
required_impact_energy: 4.0
position_error: [0.6, -0.4]
cruise_speed: 3.0
climb_speed: 1.5
# The flat field of 5.4 (a realistic frame renders ~15x slower).
field: {realistic: false}
transit:
  enabled: true
  obstacles:
    - {center: [6.0, 8.0], radius: 1.5, height: 8.0}
    - {center: [11.0, 14.9], radius: 1.0, height: 6.0}
  keep_out_margin: 1.0        # [m] vehicle half-size + tracking margin
  num_segments: 30
  duration_bounds: [1.0, 60.0]
  max_tilt: 0.4363323         # [rad] 25 deg on |phi| and on |theta| (a constraint of the plan)
  position_tolerance: 1.0e-3  # [m] per segment
  attitude_tolerance: 1.0e-3  # [rad] per segment
  replan_error: 0.5           # [m] horizontal
  check_interval: 0.1         # [s]
  max_replans: 3
  min_replan_horizon: 1.0     # [s]
  match_radius: 1.5           # [m]
