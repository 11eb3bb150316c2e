"""The mission of thesis Chapter 5: a hybrid supervisor (Figs 5.1-5.3) that
deploys sensor capsules (5.2.1) and retrieves them (5.2.2) with the camera in
the loop (5.4.5), the capsule as a physical object, and the mission diagram.

- :mod:`drake_quad.mission.modes`: the finite-state automaton's modes and the
  controller-mode codes of the ``controller_mode`` port.
- :mod:`drake_quad.mission.mode_spec`: ``MODE_SPEC``, the automaton as one
  table (per mode: controller, camera, arm, gripper, ceiling, guards);
  :mod:`drake_quad.mission.guards` its conditions and reset maps;
  :mod:`drake_quad.mission.automaton` draws it (Figs 5.2/5.3).
- :mod:`drake_quad.mission.supervisor`: :class:`Supervisor` (a Diagram of
  :mod:`~drake_quad.mission.monitor`, :mod:`~drake_quad.mission.logic` and
  :mod:`~drake_quad.mission.setpoints`); :mod:`drake_quad.mission.params`:
  :class:`SupervisorParams`, :class:`MissionPlan`.
- :mod:`drake_quad.mission.controller_selector`: :class:`ControllerSelector`
  (its rule: :mod:`drake_quad.mission.selection`).
- :mod:`drake_quad.mission.capsule`: :class:`SensorCapsules` (LeafSystem;
  its physics: :mod:`drake_quad.mission.capsule_physics`).

Every block is one system with a batch width ``n`` (default 1): a width-n
block runs n samples side by side on component-major ports.
- :mod:`drake_quad.mission.planning`: visiting order of survey points.
- :mod:`drake_quad.mission.diagram`: ``MakeMissionDiagram(scenario)``, or
  of a list of n missions: the same diagram at width n.
- :mod:`drake_quad.mission.scenario`: the YAML schema (``MissionScenario``).
- :mod:`drake_quad.mission.fly`: fly one mission or a batch of n through
  the one guarded run loop (``fly_missions``, ``MissionRun``).
- :mod:`drake_quad.mission.run`: run a mission (frames, progress, Meshcat)
  and write its report.
"""

from drake_quad.mission.modes import ControllerMode, Mode  # noqa: F401
from drake_quad.mission.params import (  # noqa: F401
    MissionPlan, SupervisorParams, landing_gamma, quintic)
from drake_quad.mission.supervisor import Supervisor  # noqa: F401
from drake_quad.mission.capsule import SensorCapsules  # noqa: F401
from drake_quad.mission.capsule_physics import (  # noqa: F401
    CapsuleStatus, capsule_fall_derivatives, in_zone_of_reach)
from drake_quad.mission.planning import plan_order  # noqa: F401
