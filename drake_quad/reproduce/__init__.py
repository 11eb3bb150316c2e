"""The thesis reproduced: every figure of Chapters 4-6 beside its caption,
every claim of Sections 6.2-6.6 and Chapter 7 with its number, threshold
and verdict, and the thesis-controller campaign table (``drake-quad
reproduce``). The top floor below the CLI: it composes the experiments,
planning, vision, the mission and the campaigns, and nothing imports it
but the CLI.

- :mod:`~drake_quad.reproduce.chapter6`: the Chapter 6 closed-loop figures.
- :mod:`~drake_quad.reproduce.figures`: Chapters 4 and 5, diagrams, views.
- :mod:`~drake_quad.reproduce.claims`, :mod:`~drake_quad.reproduce.verdicts`:
  claims with their verdict rules.
- :mod:`~drake_quad.reproduce.figure_catalog`: the 107 figures and captions.
- :mod:`~drake_quad.reproduce.report`: ``report.md`` / ``report.html``.
- :mod:`~drake_quad.reproduce.trial`: the thesis controllers on trial.
- :mod:`~drake_quad.reproduce.landing_study`, ``mission_views``,
  ``scene_views``: the studies and rendered views behind the figures.
"""
