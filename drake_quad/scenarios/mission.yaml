# The default mission (the same as the embedded default, MissionScenario()):
# deploy one capsule at the survey point of thesis Fig 5.22 (x = 15, y = 20),
# return and land; then fly to the stored point (off by epsilon), find the
# capsule with the camera, land on it along Eq 4.85 under the landing ADRC,
# grasp it inside the zone of reach (Eq 5.1) and bring it back.
# Units: SI (m, s, J). Unknown keys are errors.
description: Deploy one capsule at (15, 20) and retrieve it (thesis 5.2.1, 5.2.2)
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
controller_rate: 100.0
camera_rate: 10.0
landing_beta: 1.0
landing_c: 5.0
landing_final_height: 0.05
