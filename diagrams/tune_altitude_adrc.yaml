# Gain tuning of the ADRC altitude PD (Eq 4.83, Table 6.3 rows 10-11) with the
# ESO of Eq 4.66 held at Table 6.3 (p1, p2, p3), by SQP against step-response
# bounds (thesis 4.6). Plant B with the capsule, hover at 4 m, step to 5 m.
problem: altitude_adrc
duration: 6.0
# The integrator (Drake's SimulatorConfig): fixed-step RK3 at 4 ms.
simulator: {integration_scheme: runge_kutta3, max_step_size: 0.004, use_error_control: false}
sample_interval: 0.05
initial: 4.0
final: 5.0
step:
  rise_time: 1.5
  rise_percent: 80.0
  settling_time: 3.0
  settling_percent: 2.0
  overshoot_percent: 5.0
  undershoot_percent: 1.0
effort:
  upper: [[0.0, 6.0, 58.8, 58.8]]
  lower: [[0.0, 6.0, 0.0, 0.0]]
gains:
  k1z: {initial: 1.0, lower: 0.1, upper: 100.0, table: 10.5246}
  k2z: {initial: 1.0, lower: 0.1, upper: 100.0, table: 9.5557}
fixed: {p1: 29.5659, p2: 2907.0, p3: 3000.0}
solver:
  max_iterations: 25
  tolerance: 1.0e-5
  finite_difference_step: 0.002
workers: 2
