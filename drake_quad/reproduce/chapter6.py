"""Chapter 6 controller figures (Figs 6.2-6.49, 6.57-6.59) for ``drake-quad
reproduce``; the landing's (Figs 6.50-6.56) are
:mod:`~drake_quad.reproduce.landing_figures`.

Each figure is drawn from the run its claim judges (the claim modules'
runs, shared through :mod:`~drake_quad.reproduce.runs`) and carries that
claim's rule and values, so a figure's verdict is the verdict of what it
shows. ``quick`` shortens every run (for tests).
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from drake_quad.analysis.logging import SimulationLog
from drake_quad.experiments import figure_file, plant_config
from drake_quad.experiments.scenario import controller_gains
from drake_quad.reproduce import claims_payload as cp
from drake_quad.reproduce import claims_tracking as ct
from drake_quad.reproduce import landing_figures
from drake_quad.reproduce.closed_forms import backstepping_altitude_offset
from drake_quad.reproduce.figure_catalog import figure_phrase
from drake_quad.reproduce.runs import run as run_scenario_cached

# scenario -> (quick -> (scenario, log)) of the run its figures show.
FIGURE_RUNS = {
    "backstepping_plant_a": lambda q: ct.tracking_run(
        "backstepping_plant_a", q),
    "backstepping_plant_b": lambda q: ct.tracking_run(
        "backstepping_plant_b", q),
    "capsule_drop": lambda q: cp.event_run("drop", "backstepping", q),
    "capsule_pickup": lambda q: cp.event_run("pickup", "backstepping", q),
    "adrc_plant_a": lambda q: ct.tracking_run("adrc_plant_a", q),
    "adrc_plant_b_wind": lambda q: ct.tracking_run("adrc_plant_b_wind", q),
    "arm_pd": lambda q: run_scenario_cached("arm_pd"),
}

# figure -> the claim (rule key) it shows; every figure of FIGURE_RUNS'
# scenarios not named here shows its scenario's default claim.
DEFAULT_CLAIM = {
    "backstepping_plant_a": "bs_plant_a_tracking",
    "backstepping_plant_b": "bs_plant_b_tracking",
    "capsule_drop": "bs_drop_kink",
    "capsule_pickup": "bs_pickup_liftoff",
    "adrc_plant_a": "adrc_plant_a_tracking",
    "adrc_plant_b_wind": "adrc_plant_b_tracking",
    "arm_pd": "arm_extends",
}
FIGURE_CLAIM = {
    "6.3": "bs_xy_by_attitude", "6.4": "bs_xy_by_attitude",
    "6.6": "bs_xy_by_attitude", "6.7": "bs_xy_by_attitude",
    "6.25": "adrc_altitude_gravity", "6.34": "adrc_yaw_zero",
    "6.38": "adrc_wind_attenuation", "6.39": "eso_follows_wind",
}


def _num(v, fmt=".3g") -> str:
    return "n/a" if v is None or (isinstance(v, float) and not
                                  math.isfinite(v)) else format(v, fmt)


def scenario_checks(name: str, scenario, log: SimulationLog,
                    metrics: dict) -> dict[str, str]:
    """Check strings by figure kind ('*' for every figure): what a run of
    ``name`` shows, in words (the verdicts come from the claims' rules)."""
    ch, t = metrics["channels"], log.t
    z_err = log.channel("state", "z") - log.reference_value("z")
    late = t >= t[-1] - 1.0
    if not np.all(np.isfinite(log["state"])):
        return {"*": "run diverged (non-finite state)"}
    checks = {"*": ", ".join(
        f"{c}: final error "
        f"{_num(float(log.reference_value(c)[-1] - log.channel('state', c)[-1]))}"
        f", settling {_num(ch[c]['settling_time'])} s"
        for c in ("z", "x", "y", "psi"))}
    if name == "capsule_drop":
        cfg, g = plant_config(scenario), controller_gains(scenario)
        predicted = backstepping_altitude_offset(
            gravity=cfg.quad.gravity, plant_mass=cfg.mass(False),
            model_mass=cfg.mass(True), pa=g.p7, pb=g.p8)
        checks["*"] = (f"altitude offset after the drop, mean(z - z_r) over "
                       f"the last 1 s = {_num(float(np.mean(z_err[late])))} "
                       f"m; closed form -g (m/m_model - 1)/(p7 p8 + 1) = "
                       f"{_num(predicted)} m")
    if name == "arm_pd" and log.has("arm_state"):
        q = log["arm_state"][:, 0]
        a = metrics.get("arm", {})
        checks["*"] = (f"final extension {_num(100 * float(q[-1]))} cm of "
                       f"{100 * scenario.arm.reference:g} cm; overshoot "
                       f"{_num(a.get('overshoot_percent'))} %; 2% settling "
                       f"{_num(a.get('settling_time'))} s")
    return checks


def claims_by_key(quick: bool) -> dict:
    """rule key -> [Claim] of the claim modules this module's figures
    read."""
    out = {}
    for c in (ct.all_tracking_claims(quick)
              + list(cp.payload_claims(quick))):
        out.setdefault(c.key, []).append(c)
    return out


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes the Chapter 6 controller figures under out_dir/chapter6."""
    from drake_quad.analysis.plots import plot_figures
    out_dir = pathlib.Path(out_dir)
    claims = claims_by_key(quick)
    entries = []
    for name, run in FIGURE_RUNS.items():
        scenario, log = run(quick)
        sub = out_dir / "chapter6" / name
        sub.mkdir(parents=True, exist_ok=True)
        ok = bool(np.all(np.isfinite(log["state"])))
        if ok:
            plot_figures(scenario.figures, log, sub)
        for fig in scenario.figures:
            key = FIGURE_CLAIM.get(fig.number, DEFAULT_CLAIM[name])
            for c in claims[key]:
                entries.append(dict(
                    c.entry(), figure=f"Fig {fig.number}",
                    file=(str((sub / f"{figure_file(fig)}.png")
                              .relative_to(out_dir)) if ok else ""),
                    scenario=name, phrase=figure_phrase(fig.number)))
    entries += landing_figures.reproduce(out_dir, quick)
    return entries
