"""Analysis of closed-loop runs: metrics (metrics.py), logs (logging.py),
the true total disturbance (disturbance.py), running a scenario
(simulation.py), thesis-figure plots (plots.py), reports (report.py) and the
Chapter 6 reproduce entries (reproduce_chapter6.py)."""
