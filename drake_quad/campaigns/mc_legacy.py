"""The flat Monte Carlo files of earlier releases, read for one release.

Earlier campaign files re-declared mission settings as flat keys
(``noise_sigma_z``, ``imu_sigma``, ``landing_controller``, ``field``,
``mission_integrator``, ``wind: {sinusoid, dryden}``, ...) beside the draw
ranges and the landing loop's settings. :func:`migrate_flat_file` moves
each to its place in the sectioned format of
:mod:`~drake_quad.campaigns.mc_schema` (``scenario``, ``draws``,
``landing``) with a :class:`~drake_quad.scenario.deprecated.
DeprecatedKeyWarning` naming the new key, so an old file flies what it
flew. A key the old file's kind never read is dropped with a warning.
"""

from __future__ import annotations

import copy
import warnings

from drake_quad.scenario.deprecated import (DeprecatedKeyWarning, set_path,
                                            warn_deprecated)

# Old key -> its key in the draws section.
_DRAWS = ("capsule_x", "capsule_y", "position_error_max", "vision_sigma",
          "mass_variation", "inertia_variation", "rotor_limit",
          "imu_bias_max")
# Old key -> its key in the landing section (landing kind).
_LANDING = {"duration": "duration", "altitude": "altitude",
            "transfer_time": "transfer_time", "landing_start": "descent_start",
            "time_step": "simulator.max_step_size"}
# Old keys that keep their name in the scenario section.
_SCENARIO = ("landing_controller", "landing_beta", "landing_c",
             "landing_final_height")
FLAT_KEYS = frozenset(_DRAWS) | frozenset(_LANDING) | frozenset(_SCENARIO) \
    | {"noise_sigma_z", "imu_sigma", "field", "mission_integrator", "wind",
       "mission_batch_size", "mission"}
#: The integrator ``mission_integrator: rk3_error_controlled`` named.
RK3_ERROR_CONTROLLED = {"integration_scheme": "runge_kutta3",
                        "max_step_size": 0.01, "use_error_control": True,
                        "accuracy": 1e-3}
#: What the old mission kinds set on their base mission.
CAMPAIGN_RUN = {"meshcat_period": 0.0, "save_frames": False}


def _base_mission(name) -> dict:
    """The scenario data of the old ``mission: short`` / ``default``."""
    from drake_quad.mission.scenario import MissionScenario, short_scenario
    from drake_quad.scenario.loading import dump_data
    if name not in ("short", "default"):
        raise ValueError(f"montecarlo.mission = {name!r}; allowed values: "
                         "'short', 'default'")
    base = short_scenario() if name == "short" else MissionScenario()
    return dict(dump_data(base, MissionScenario, defaults=MissionScenario()),
                **CAMPAIGN_RUN)


def _wind(old, path: str, scenario: dict) -> None:
    """The old ``wind: {sinusoid, alpha, beta, frequency, dryden}``."""
    old = dict(old or {})
    warn_deprecated(f"{path}.wind", f"{path}.scenario.wind and "
                    f"{path}.scenario.faults.turbulence",
                    how="the Eq 3.26 sinusoid and the Dryden turbulence; "
                    "null: none")
    dryden = dict(old.pop("dryden", None) or {})
    if old.pop("sinusoid", True):
        if old:
            set_path(scenario, "wind", old, f"{path}.scenario")
    else:
        set_path(scenario, "wind", None, f"{path}.scenario")
    if dryden.pop("enabled", False):
        set_path(scenario, "faults.turbulence", dryden, f"{path}.scenario")


def migrate_flat_file(data, path: str = "montecarlo"):
    """``data`` in the sectioned format (a copy) when it holds flat keys of
    earlier releases (warning once per key); otherwise ``data`` itself."""
    if not isinstance(data, dict):
        return data
    if isinstance(data.get("scenario"), dict):
        from drake_quad.mission.scenario import migrate_mission
        scenario = migrate_mission(data["scenario"], f"{path}.scenario")
        if scenario is not data["scenario"]:
            data = dict(data, scenario=scenario)
    flat = [k for k in data if k in FLAT_KEYS and not (
        k == "mission" and isinstance(data[k], dict))]
    if not flat:
        return data
    data = copy.deepcopy(data)
    kind = data.get("kind", "landing")
    out = {k: v for k, v in data.items() if k not in flat}
    scenario = out.setdefault("scenario", {})
    if kind != "landing":
        base = data.get("mission", "short")
        how = ("the shipped drake_quad/scenarios/mc_mission_*.yaml write the short "
               "mission's sections")
        warn_deprecated(f"{path}.mission = {base!r}",
                        f"{path}.scenario (the base mission's sections)",
                        how=how)
        for key, value in _base_mission(base).items():
            # The mission kind's samples draw their survey point and
            # stored-position error; the faults kind flies the base's.
            if kind == "faults" or key not in ("survey_points",
                                               "position_error"):
                scenario.setdefault(key, value)

    def unread(key):
        warnings.warn(f"{path}.{key} is deprecated and the {kind} kind "
                      "never read it; remove it", DeprecatedKeyWarning,
                      stacklevel=4)

    for key in flat:
        value = data[key]
        if key == "mission":
            if kind == "landing":
                unread(key)
        elif key in _DRAWS:
            if kind == "faults" or (kind == "mission"
                                    and key == "vision_sigma"):
                unread(key)
            else:
                warn_deprecated(f"{path}.{key}", f"{path}.draws.{key}")
                set_path(out, f"draws.{key}", value, path)
        elif key in _LANDING:
            if kind != "landing":
                unread(key)
            else:
                new = f"landing.{_LANDING[key]}"
                warn_deprecated(f"{path}.{key}", f"{path}.{new}")
                set_path(out, new, value, path)
        elif key in _SCENARIO:
            if kind != "landing" and key != "landing_controller":
                unread(key)    # the mission kinds flew their base's
            else:
                warn_deprecated(f"{path}.{key}", f"{path}.scenario.{key}")
                scenario[key] = value
        elif key == "noise_sigma_z":
            warn_deprecated(f"{path}.noise_sigma_z",
                            f"{path}.scenario.noise.sigma.z")
            if kind != "landing" and value == 0:
                scenario["noise"] = None
            else:
                set_path(scenario, "noise.sigma.z", value,
                         f"{path}.scenario")
        elif key == "imu_sigma":
            warn_deprecated(f"{path}.imu_sigma", f"{path}.scenario.imu.sigma",
                            how="one sigma per axis x, y, z")
            set_path(scenario, "imu.sigma", [value] * 3, f"{path}.scenario")
        elif key == "field":
            if kind == "landing":
                unread(key)
            else:
                if value not in ("realistic", "flat"):
                    raise ValueError(f"{path}.field = {value!r}; allowed "
                                     "values: 'realistic', 'flat'")
                warn_deprecated(f"{path}.field",
                                f"{path}.scenario.field.realistic",
                                how="realistic: true or false")
                set_path(scenario, "field.realistic", value != "flat",
                         f"{path}.scenario")
        elif key == "mission_integrator":
            if kind == "landing":
                unread(key)
            else:
                warn_deprecated(f"{path}.mission_integrator",
                                f"{path}.scenario.simulator",
                                how="Drake's SimulatorConfig")
                if value == "rk3_error_controlled":
                    scenario["simulator"] = dict(RK3_ERROR_CONTROLLED)
                elif value != "scenario":
                    raise ValueError(
                        f"{path}.mission_integrator = {value!r}; allowed "
                        "values: 'scenario', 'rk3_error_controlled'")
        elif key == "wind":
            _wind(value, path, scenario)
        elif key == "mission_batch_size":
            if kind != "mission":
                unread(key)
            else:
                warn_deprecated(f"{path}.mission_batch_size",
                                f"{path}.batch_size")
                out["batch_size"] = value
    if not scenario:
        out.pop("scenario")
    return out


__all__ = ["CAMPAIGN_RUN", "FLAT_KEYS", "RK3_ERROR_CONTROLLED",
           "migrate_flat_file"]
