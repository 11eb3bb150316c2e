"""Analysis of closed-loop runs: metrics (metrics.py), logs (logging.py),
running a scenario (simulation.py), the run guard (guard.py), thesis-figure
plots (plots.py), reports (report.py) and the Chapter 6 reproduce entries
(reproduce_chapter6.py)."""
