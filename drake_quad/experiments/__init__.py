"""The closed-loop experiments of Chapter 6: one YAML scenario of
:mod:`drake_quad.scenario.catalog` -> one Drake Diagram of the thesis's Simulink models.

- :mod:`drake_quad.experiments.scenario`: :class:`Scenario` (the YAML
  format) and :func:`load_scenario` (strict, validated before any work).
- :mod:`drake_quad.experiments.diagrams`: :func:`MakeClosedLoopDiagram`.
- :mod:`drake_quad.experiments.disturbance`: the true total disturbance
  monitor logged beside the ESO's estimate.
- :mod:`drake_quad.experiments.catalog`: the closed-loop scenarios among the
  shipped ones.

A floor above ``control`` (it wires plants and controllers); ``analysis``
runs and measures these experiments.
"""

from drake_quad.experiments.scenario import (  # noqa: F401
    CHANNELS, ArmSection, ControllerSection, FigureSpec,
    LandingProfileSection, PayloadEvents, PlantSection, ReferenceSection,
    Scenario, figure_file, initial_state, load_scenario, noise_params,
    plant_config, reference_values, validate, wind_params)
from drake_quad.experiments.catalog import (  # noqa: F401
    is_closed_loop_scenario, list_scenarios)
from drake_quad.experiments.diagrams import (  # noqa: F401
    LOGGERS, MakeClosedLoopDiagram)
