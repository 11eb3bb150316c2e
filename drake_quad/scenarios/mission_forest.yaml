# Deploy a capsule at (25, 15) and retrieve it through a seeded random
# forest of poles and trees (thesis Section 7.3: trajectory optimisation
# online, in the presence of obstacles). The transit legs are flown by the
# online planner: a route through the trunks it knows and, at 10 Hz, a
# convex receding-horizon problem on the double integrator (drag and the
# attitude lag of the flight controller included) with the trunks as
# convex corridors and the thrust and body-axis tilt as a cone; the
# backstepping flight controller tracks its plan. One trunk is not on the
# map: it stands on the first leg's route and becomes known within the
# sensing range (8 m). A contact of the body sphere (0.64 m) with a trunk
# ends the run as a crash.
#   drake-quad mission mission_forest --out DIR
# Units: SI (m, s, rad). Unknown keys are errors.
description: Deploy and retrieve at (25, 15) through a random forest, online planner
seed: 7
duration: 240.0
base: [0.0, 0.0]
survey_points: [[25.0, 15.0]]
cruise_altitude: 5.0
release_height: 3.0
required_impact_energy: 4.0
position_error: [0.6, -0.4]
cruise_speed: 3.0
climb_speed: 1.5
# The flat field of 5.4 (a realistic frame renders ~15x slower).
field: {realistic: false}
transit:
  end_on_collision: true
  forest:
    density: 2.0              # [1/(100 m^2)] mean trunks per 100 m^2
    radius: [0.1, 0.5]        # [m] poles to trees
    height: [6.0, 12.0]       # [m] all above the cruise altitude
    extent: 4.0               # [m] the field's box: the sites' box grown by this
    clear_radius: 4.0         # [m] no trunk this close to a site
    min_gap: 0.5              # [m] between trunk surfaces
    popups:
      - {radius: 0.4, height: 10.0, along: 0.5}
  online_planner:
    enabled: true
    period: 0.1               # [s] re-plan period = knot spacing
    steps: 25                 # 2.5 s horizon
    max_tilt: 0.3490659       # [rad] 20 deg, body axis (a cone)
    keep_out_margin: 0.3      # [m] body sphere to trunk surface in the plan
    sensing_range: 8.0        # [m] an unmapped trunk becomes known this close
