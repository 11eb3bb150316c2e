"""Range checks with one error style, below every other floor.

:mod:`drake_quad.checks.ranges` imports nothing from drake_quad, so the
plants' parameter dataclasses, the gains, the scenario schemas and the
campaign files all check their values with it and fail the same way::

    mission.wind.frequency = -1.0 is outside [0.0, 1000.0] rad/s
"""
