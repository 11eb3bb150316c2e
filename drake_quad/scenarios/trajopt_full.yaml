# Plant A (12 states): rest on the pad at the skid height, to the survey
# point (5, 5, 5) m where it stops (knot 25), and back to the pad. Free final
# time, equal segments, rotor limits through the mixer (Eq 3.7), altitude
# above the skids, |roll|, |pitch| <= 45 deg, one keep-out cylinder.
model: plant_a
#      phi  phi' th  th'  psi psi' z     z'   x    x'   y    y'
start: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.15, 0.0, 0.0, 0.0, 0.0, 0.0]
goal:  [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.15, 0.0, 0.0, 0.0, 0.0, 0.0]
num_segments: 50
duration_bounds: [1.0, 30.0]
min_altitude: 0.15
max_tilt: 0.7853982
waypoints:
  - {knot: 25, position: [5.0, 5.0, 5.0], at_rest: true}
cylinders:
  - {center: [3.5, 1.0], radius: 0.6}
solver: casadi_ipopt   # IPOPT, exact Hessian, through CasADi
position_tolerance: 1.0e-3   # [m] per segment
attitude_tolerance: 1.0e-3   # [rad] per segment
initial_guess: flat
tracking: [open_loop, lqr, backstepping]
