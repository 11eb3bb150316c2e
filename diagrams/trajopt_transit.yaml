# Transit legs (thesis Section 7.3): base -> survey point (Fig 5.22,
# x = 15, y = 20) -> base at the cruise altitude, around two cylinders that
# stand on the straight line, planned by Hermite-Simpson collocation with
# mesh refinement and flown by TV-LQR on Plant B under the mission's wind
# (Eq 3.26, Section 6.4.2) and sigma_z = 0.14 m noise; compared with the
# mission's quintic set-point legs along the straight line.
# drake-quad trajopt diagrams/trajopt_transit.yaml --transit --out DIR
description: Optimised transit around two obstacles vs the set-point legs
base: [0.0, 0.0]
survey_point: [15.0, 20.0]
cruise_altitude: 5.0
obstacles:
  - {center: [6.0, 8.0], radius: 1.5, height: 8.0}
  - {center: [11.0, 14.9], radius: 1.0, height: 6.0}
keep_out_margin: 1.0        # [m] vehicle half-size + tracking margin
num_segments: 30
duration_bounds: [1.0, 60.0]
max_tilt: 0.4363323         # [rad] 25 deg
position_tolerance: 1.0e-3  # [m] per segment
attitude_tolerance: 1.0e-3  # [rad] per segment
replan_error: 0.5           # [m]
check_interval: 0.1         # [s]
max_replans: 3
cruise_speed: 3.0           # [m/s] (mission.yaml)
min_segment_time: 2.0       # [s]
max_acceleration: 1.0       # [m/s^2]
wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
# [m] sigma by state name (Table 6.1: z 0.14 m), held for 10 ms
noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
seed: 0
