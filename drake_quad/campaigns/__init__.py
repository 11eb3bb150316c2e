"""Campaigns: many simulations at once.

- :mod:`~drake_quad.campaigns.turbulence`: Dryden turbulence (MIL-F-8785C low altitude).
- :mod:`~drake_quad.campaigns.statistics`: Clopper-Pearson intervals, percentiles.
- :mod:`~drake_quad.campaigns.runner`: parallel runner (processes by default, Dask on request),
  divergence/NaN guard.
- :mod:`~drake_quad.campaigns.tuning`: gain tuning by SQP against piecewise-linear bounds (thesis 4.6).
- :mod:`~drake_quad.campaigns.montecarlo`: seeded Monte Carlo sampling, replay, summaries.
"""
