# Fig 6.62/6.63: yaw channel, rest at 0 to rest at the thesis's 5 degree
# (0.0872665 rad) reference, free final time, Hermite-Simpson, 50 segments,
# cost = integral of (u^2 + 1) dt, u within the rotor limits with U1 at hover.
model: yaw
start: [0.0, 0.0]
goal: [0.0872665, 0.0]
num_segments: 50
duration_bounds: [0.05, 5.0]
solver: casadi_ipopt
tracking: [open_loop, lqr]
