# Fig 6.60/6.61: altitude channel, rest on the skids (0.15 m) to rest at the
# thesis's 5 m reference, free final time, Hermite-Simpson, 50 segments,
# cost = integral of (U1^2 + 1) dt, U1 within the rotor limits (Eq 3.7).
model: altitude
start: [0.15, 0.0]
goal: [5.0, 0.0]
num_segments: 50
duration_bounds: [0.5, 10.0]
min_altitude: 0.15
solver: casadi_ipopt
tracking: [open_loop, lqr]
