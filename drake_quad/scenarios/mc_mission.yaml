# Whole deploy-and-retrieve missions (drake_quad.mission, short base mission:
# survey point near (2, 1.5), 3 m cruise) with the thesis wind (Eq 3.26,
# Section 6.4.2) and sigma_z = 0.14 m noise; survey point drawn in a 1 m
# square, stored-position error up to 1.5 m, nominal mass and inertia.
# Target: >= 99 % inside the zone of reach, 0 crashes.
description: short missions, thesis wind, sigma_z 0.14 m
kind: mission
mission: short
# The survey field the camera sees: realistic (textured ground, clutter, blue
# decoys, the sun and its shadows, image effects, buried caps; the default) or
# flat (thesis 5.4 plain scene, only on request).
field: realistic
n: 100
seed: 2028
workers: 2
# RK3 with error control (the mission's fixed 10 ms RK2 step blows up in hard
# skid contact: 51/300 diverged_velocity/below_ground with it, see report).
mission_integrator: rk3_error_controlled
capsule_x: [1.5, 2.5]
capsule_y: [1.0, 2.0]
position_error_max: 1.5
noise_sigma_z: 0.14
mass_variation: 0.0
inertia_variation: 0.0
wind:
  sinusoid: true
  dryden: {enabled: false}
