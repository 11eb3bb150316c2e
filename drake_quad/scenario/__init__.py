"""Scenarios: strict YAML -> typed dataclasses (the hardware_sim.py pattern),
shared by every kind of scenario (closed loop, mission, trajopt, tune,
Monte Carlo). A floor just above ``plants``.

- :mod:`drake_quad.scenario.loading`: :func:`load_typed` (``defaults <- file
  <- overrides`` into any dataclass schema with pydrake's typed YAML;
  unknown keys and wrong types raise ValueError naming the field path).
- :mod:`drake_quad.scenario.sections`: the sections every schema shares
  (wind, noise, IMU, Dryden), each with ``check(path)`` and ``params()``.
- :mod:`drake_quad.scenario.deprecated`: old keys read for one release
  with a warning naming the new key.

Range checks (errors naming the full field path, one style) are
:mod:`drake_quad.checks.ranges`, a floor below the plants.

Each schema lives with its floor: the closed-loop ``Scenario`` in
:mod:`drake_quad.experiments`, the ``MissionScenario`` in
:mod:`drake_quad.mission.scenario`, the trajopt one in
:mod:`drake_quad.planning.scenario`.
"""
