# Retrieval landings (Section 5.2.2 after the visual refinement, the landing
# loop of drake_quad.campaigns.landing_loop) flown by the thesis's own
# landing design, landing_controller: thesis (Table 6.3 on roll, pitch and
# yaw, Table 6.4's noise-modified altitude ESO with b0 = G, as printed),
# under the thesis's conditions: the wind of Eq 3.26 with Section 6.4.2's
# numbers and sigma_z = 0.14 m sensor noise (Table 6.1), nominal mass and
# inertia. Each sample draws the capsule position in a 4 m x 4 m square, the
# stored-position error (up to 1.5 m) and the camera's estimate error (2 cm
# per axis). Paired with mc_landing_thesis_conditions_imu_aided.yaml (the
# same seeds).
#   drake-quad montecarlo diagrams/mc_landing_thesis_conditions_thesis_controller.yaml --out out/landing_thesis
description: retrieval landings, thesis landing controller (Tables 6.3/6.4 as printed), thesis wind + sigma_z 0.14 m
kind: landing
n: 300
seed: 2026
workers: 2
# The sections the landing loop flies, as drake-quad mission reads them.
scenario:
  landing_controller: thesis
  # Eq 4.85 descent: beta [1/s], c [-], final height [m].
  landing_beta: 1.0
  landing_c: 5.0
  landing_final_height: 0.05
  wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}
  noise: {sigma: {z: 0.14}, sampling_interval: 0.01}
draws:
  capsule_x: [-2.0, 2.0]     # [m]
  capsule_y: [-2.0, 2.0]     # [m]
  position_error_max: 1.5    # [m]
  vision_sigma: 0.02         # [m]
  mass_variation: 0.0
  inertia_variation: 0.0
  rotor_limit: [1.0, 1.0]
landing:
  altitude: 5.0              # [m] hover over the stored point
  transfer_time: 4.0         # [s] minimum-jerk transfer to the estimate
  descent_start: 6.0         # [s]
  duration: 20.0             # [s]
  simulator: {integration_scheme: runge_kutta2, max_step_size: 0.005, use_error_control: false}
