"""The mission of thesis Chapter 5: a hybrid supervisor (Figs 5.1-5.3) that
deploys sensor capsules (5.2.1) and retrieves them (5.2.2) with the camera in
the loop (5.4.5), the capsule as a physical object, and the mission diagram.

Sub-packages, by concept (import from the module where a name lives):

- :mod:`drake_quad.mission.supervisor`: the automaton (``modes``, the mode
  table ``mode_spec`` with its pure ``transition`` in ``logic``, ``guards``,
  ``resets``, ``automaton`` drawing Figs 5.2/5.3), the ``monitor``, the
  ``setpoints``, the ``controller_selector`` and its rule ``selection``,
  their ``params`` and the ``Supervisor`` diagram (``system``).
- :mod:`drake_quad.mission.capsules`: the capsules' ``physics`` and the
  ``SensorCapsules`` system (``sensor_capsules``).
- :mod:`drake_quad.mission.transit`: transit legs (``section`` of the
  scenario, the TV-LQR ``controller``, its ``report``, the ``comparison`` of
  leg kinds).

Modules:

- :mod:`drake_quad.mission.scenario`: the YAML schema (``MissionScenario``);
  :mod:`drake_quad.mission.resolve`: its one resolved configuration.
- :mod:`drake_quad.mission.visiting_order`: the order of the survey points.
- :mod:`drake_quad.mission.diagram`: ``MakeMissionDiagram`` (of one mission,
  or of a list of n: the same diagram at width n), wired by
  :mod:`drake_quad.mission.wiring`; :mod:`drake_quad.mission.faults`: the
  fault injections.
- :mod:`drake_quad.mission.fly`: fly one mission or a batch of n through
  the one guarded run loop (``fly_missions``, ``MissionRun``).
- :mod:`drake_quad.mission.run`: fly a mission (frames, progress, Meshcat)
  and write its report.

Every block is one system with a batch width ``n`` (default 1): a width-n
block runs n samples side by side on component-major ports.
"""
