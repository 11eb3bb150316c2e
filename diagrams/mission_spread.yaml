# Beyond the thesis (1.4: "multiple sensor deployments at single mission"):
# a line of four geophones 4 m apart, deployed and retrieved in one mission.
# The vehicle carries a magazine (released one capsule per point) and visits
# the points in the exact travelling-salesman order from the base and back;
# retrieved capsules go back into the magazine.
description: Geophone spread of 4 capsules, deployed and retrieved in one mission
seed: 0
duration: 600.0
base: [0.0, 0.0]
survey_points: [[12.0, 4.0], [4.0, 4.0], [16.0, 4.0], [8.0, 4.0]]
order: auto
cruise_altitude: 5.0
release_height: 3.0
position_error: [0.5, -0.3]
