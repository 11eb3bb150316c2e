"""The closed-loop runs the report reads, each flown once per process.

A run is named by its diagrams/ scenario, a scenario override text, the
ESO's starting disturbance and the model its controller is built with
(``controller_model``):

- ``"plant"``: the plant's own parameters (every scenario as written);
- ``"nominal"``: Table 6.1's parameters whatever the plant's overrides say
  (the model-mismatch runs: the plant is changed, the controller is not);
- ``"no_ground_effect"``: the plant's parameters with the ground effect
  capped at 1 + 1e-9 (:data:`NO_GROUND_EFFECT_CAP`), so the ADRC landing's
  b0 = G cos(phi) cos(theta) / m has G = 1 (the landing without
  ground-effect compensation; the plant keeps Eq 3.25).

Figures and claim rows that read the same run share it (the cache below
holds logs, never a System or a Context).
"""

from __future__ import annotations

import dataclasses
import functools

from drake_quad.analysis.simulation import run_scenario
from drake_quad.experiments import diagrams_dir, load_scenario, plant_config
from drake_quad.experiments.diagrams import default_controller

CONTROLLER_MODELS = ("plant", "nominal", "no_ground_effect")
# [-] the ground-effect cap of the "no_ground_effect" model: G = 1 to 1e-9
# at every height (the smallest cap above 1 that QuadrotorParams accepts
# is any value > 1).
NO_GROUND_EFFECT_CAP = 1.0 + 1e-9


def scenario(name: str, text: str | None = None, *, duration=None,
             seed=None):
    """The scenario ``diagrams/<name>.yaml`` with ``text`` applied."""
    s = load_scenario(diagrams_dir() / f"{name}.yaml", scenario_text=text)
    if duration is not None:
        s = dataclasses.replace(s, duration=float(duration))
    if seed is not None:
        s = dataclasses.replace(s, seed=int(seed))
    return s


def _factory(name: str, text, controller_model: str):
    if controller_model == "plant":
        return None
    if controller_model == "nominal":
        # The scenario without its plant overrides: Table 6.1's model.
        base = load_scenario(diagrams_dir() / f"{name}.yaml")
        nominal = dataclasses.replace(base, plant=dataclasses.replace(
            base.plant, quad={}))

        def build(s, config):
            cfg = plant_config(nominal)
            cfg = dataclasses.replace(
                cfg, payload_attached=config.payload_attached)
            return default_controller(s, cfg)
        return build

    def build_no_g(s, config):
        quad = dataclasses.replace(config.quad,
                                   ground_effect_max=NO_GROUND_EFFECT_CAP)
        return default_controller(s, dataclasses.replace(config, quad=quad))
    return build_no_g


@functools.lru_cache(maxsize=None)
def _run(name, text, duration, seed, initial_disturbance, controller_model):
    s = scenario(name, text, duration=duration, seed=seed)
    result = run_scenario(
        s, controller_factory=_factory(name, text, controller_model),
        initial_disturbance=(None if initial_disturbance is None
                             else list(initial_disturbance)))
    if s.arm is not None:
        result.log.meta["arm_reference"] = s.arm.reference
    return s, result.log


def run(name: str, text: str | None = None, *, duration=None, seed=None,
        initial_disturbance=None, controller_model: str = "plant"):
    """(scenario, SimulationLog) of one closed-loop run (cached)."""
    if controller_model not in CONTROLLER_MODELS:
        raise ValueError(f"controller_model {controller_model!r}: one of "
                         f"{CONTROLLER_MODELS}")
    dist = (None if initial_disturbance is None
            else tuple(float(v) for v in initial_disturbance))
    return _run(name, text, None if duration is None else float(duration),
                None if seed is None else int(seed), dist, controller_model)


def clear() -> None:
    """Forgets every cached run (tests that count runs)."""
    _run.cache_clear()
