"""Scenarios: strict YAML -> typed dataclasses (the hardware_sim.py pattern).

Public API (reusable by other sub-packages):

- :func:`load_typed` (``drake_quad.scenario.loading``): ``defaults <- file <-
  overrides`` into any dataclass schema; unknown keys and wrong types raise
  ValueError naming the field path.
- :class:`Scenario` and :func:`load_scenario` (``drake_quad.scenario.scenario``):
  the closed-loop experiment format of ``diagrams/*.yaml``, validated
  (ranges, plant/controller consistency) before any work starts.
- :func:`diagrams_dir`, :func:`list_scenarios`, :func:`scenario_path`: the
  scenario catalogue of ``diagrams/``.
"""

from drake_quad.scenario.loading import check_keys, load_typed  # noqa: F401
from drake_quad.scenario.scenario import (  # noqa: F401
    CHANNELS, ArmSection, ControllerSection, FigureSpec,
    LandingProfileSection, NoiseSection, PayloadEvents, PlantSection,
    ReferenceSection, Scenario, WindSection, figure_file, initial_state,
    load_scenario, noise_params, plant_config, reference_values, validate,
    wind_params)
from drake_quad.scenario.catalog import (  # noqa: F401
    diagrams_dir, list_scenarios, scenario_path)
