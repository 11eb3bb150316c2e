"""Campaigns: many simulations at once.

- Dryden turbulence lives in :mod:`drake_quad.plants.turbulence` (a plant disturbance).
- :mod:`~drake_quad.campaigns.statistics`: Clopper-Pearson intervals, percentiles.
- :mod:`~drake_quad.campaigns.runner`: parallel runner (processes by default, Dask on request),
  divergence/NaN guard.
- :mod:`~drake_quad.campaigns.tuning`: gain tuning by SQP against piecewise-linear bounds (thesis 4.6).
- :mod:`~drake_quad.campaigns.montecarlo`: seeded Monte Carlo sampling, replay, summaries.
- :mod:`~drake_quad.campaigns.campaign`: a campaign flown through its sample journal
  (:mod:`~drake_quad.campaigns.journal`), resumable; batches sized to the memory
  available (:mod:`~drake_quad.campaigns.memory`).
"""
