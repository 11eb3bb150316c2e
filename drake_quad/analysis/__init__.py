"""Analysis of closed-loop runs: metrics (metrics.py), logs (logging.py),
running a scenario (simulation.py), the run guard (guard.py), thesis-figure
plots (plots.py) and the controller comparison (compare.py). The thesis
report that composes them lives one floor up, in :mod:`drake_quad.reproduce`."""
