# The thesis's controllers on trial: the retrieval landings of
# mc_thesis_wind.yaml (same seeds, thesis wind of Eq 3.26 / Section 6.4.2,
# sigma_z = 0.14 m of Table 6.1) flown by the thesis's own landing design:
# landing_controller: thesis (Table 6.3 on roll/pitch/yaw, Table 6.4's
# noise-modified altitude ESO with b0 = G, as printed).
description: the thesis landing controller (Tables 6.3/6.4 as printed), thesis wind + sigma_z 0.14 m, 300 seeded retrieval landings
kind: landing
n: 300
seed: 2026
workers: 2
landing_controller: thesis
duration: 20.0
capsule_x: [-2.0, 2.0]
capsule_y: [-2.0, 2.0]
position_error_max: 1.5
vision_sigma: 0.02
noise_sigma_z: 0.14
mass_variation: 0.0
inertia_variation: 0.0
rotor_limit: [1.0, 1.0]
wind:
  sinusoid: true
  alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1]
  beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25]
  frequency: 2.0
  dryden: {enabled: false}
