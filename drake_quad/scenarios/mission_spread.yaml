# Beyond the thesis (1.4: "multiple sensor deployments at single mission"):
# a line of four geophones 4 m apart, deployed and retrieved in one mission.
# The hand holds one capsule, so the mission flies one sortie per capsule:
# four deployment sorties (load at base, fly to the point, release from h,
# return, land), then four retrieval sorties (fly to the stored point, find
# the capsule with the camera, land on it, grasp inside the zone of reach,
# return, land, unload into the rack). The plant's and the controller's mass
# are exact every leg (payload 0 or 1). The sorties follow the exact
# travelling-salesman order (order: auto), so the spread grows and shrinks
# along the line; mission.json has per-capsule results and a summary.
description: Geophone spread of 4 capsules, deployed and retrieved in one mission
seed: 0
duration: 900.0
base: [0.0, 0.0]
survey_points: [[12.0, 4.0], [4.0, 4.0], [16.0, 4.0], [8.0, 4.0]]
order: auto
cruise_altitude: 5.0
release_height: 3.0
position_error: [0.5, -0.3]
