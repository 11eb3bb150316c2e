# Gain tuning of the backstepping altitude channel (Eq 4.62, Table 6.2 rows 7-8)
# by SQP against step-response bounds (thesis 4.6). Plant B with the capsule
# (2.0 kg), hover at 4 m, reference step to 5 m.
problem: altitude_backstepping
# [s] simulated duration; the integrator (Drake's SimulatorConfig: fixed-step
# RK3 at 4 ms); [s] constraint sample spacing
duration: 6.0
simulator: {integration_scheme: runge_kutta3, max_step_size: 0.004, use_error_control: false}
sample_interval: 0.05
# [m] step from / to
initial: 4.0
final: 5.0
step:
  rise_time: 1.5          # [s] to reach rise_percent
  rise_percent: 80.0      # [%]
  settling_time: 3.0      # [s] then within settling_percent
  settling_percent: 2.0   # [%]
  overshoot_percent: 5.0  # [%]
  undershoot_percent: 1.0 # [%]
effort:
  # [N] U1 between 0 and the maximum thrust 4 k_f w_max^2 = 58.8 N
  upper: [[0.0, 6.0, 58.8, 58.8]]
  lower: [[0.0, 6.0, 0.0, 0.0]]
gains:
  # poor start; table = Table 6.2
  p7: {initial: 0.5, lower: 0.05, upper: 50.0, table: 2.54}
  p8: {initial: 0.5, lower: 0.05, upper: 50.0, table: 5.49}
solver:
  max_iterations: 25
  tolerance: 1.0e-5
  finite_difference_step: 0.002
workers: 2
