"""drake_quad: the thesis *Autonomous Sensor Deployment using an Unmanned Aerial
Vehicle* as Drake systems.

Sub-packages, one per concept:

- :mod:`drake_quad.plants`   -- parameters, Plant A/B, rotor mixer, arm, disturbances
- :mod:`drake_quad.control`  -- backstepping, ADRC + ESOs, landing profile, arm PD
- :mod:`drake_quad.planning` -- Hermite-Simpson trajectory optimisation
- :mod:`drake_quad.vision`   -- scene, rendered camera, calibration, capsule detection
- :mod:`drake_quad.mission`  -- hybrid supervisor, capsule object, mission diagram
- :mod:`drake_quad.analysis` -- metrics, plots, benchmarks, reports
- :mod:`drake_quad.scenario` -- strict YAML loading, range checks, shared sections
- :mod:`drake_quad.experiments` -- the closed-loop experiments of Chapter 6 (scenario, MakeClosedLoopDiagram)
- :mod:`drake_quad.cli`      -- the ``drake-quad`` command line
"""

__version__ = "0.1.0"
