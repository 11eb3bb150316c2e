"""Chapter 6 controller figures (Figs 6.2-6.59) for ``drake-quad reproduce``.

Runs every closed-loop scenario of ``drake_quad/scenarios``, draws the thesis figures
it lists and attaches to each the thesis's claim and the number that checks
it (computed from the log, against the thesis's number or a closed form).
``quick`` shortens every run (for tests); the checks then describe the
shortened run.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from drake_quad.reproduce.claims import (
    AGREE, DISAGREE, NO_BOUNCE, PARTLY, SOFT_TOUCHDOWN)
from drake_quad.reproduce.landing_study import landing_numbers
from drake_quad.analysis.logging import SimulationLog
from drake_quad.analysis.metrics import closed_loop_metrics, rms
from drake_quad.experiments import (
    figure_file, list_scenarios, load_scenario, plant_config)
from drake_quad.scenario.catalog import scenario_file
from drake_quad.experiments.scenario import controller_gains

# [s] durations of the quick mode.
QUICK_DURATION = {"capsule_drop": 3.0, "capsule_pickup": 3.0,
                  "adrc_landing": 3.0, "arm_pd": 3.0}
QUICK_DEFAULT = 3.0

CLAIMS = {
    "backstepping_plant_a": "6.3.1: the backstepping controller tracks "
    "z = x = y = 5 m and yaw 5 deg very well; roll/pitch control drives x-y.",
    "backstepping_plant_b": "6.3.2: with Plant B's disturbances the "
    "optimised backstepping controller still tracks the set-points.",
    "capsule_drop": "6.3.3: dropping the capsule at t = 5 s leaves a kink "
    "and the altitude does not recover its set-point.",
    "capsule_pickup": "6.3.3: the backstepping controller lifts off from "
    "0.15 m, overcoming ground effect and the 0.98 N coupling (Eq 6.1).",
    "adrc_plant_a": "6.4.1: ADRC tracks all channels; the altitude total "
    "disturbance equals the effect of gravity; the yaw estimate is zero "
    "because a5 = 0.",
    "adrc_plant_b_wind": "6.4.2: ADRC attenuates the sinusoidal wind; the "
    "ESO's total-disturbance estimate follows wind, ground effect, drag and "
    "CoM effects.",
    "adrc_landing": "6.4.3: the noise-modified ADRC lands on the Eq 4.85 "
    "profile with sigma_z = 0.14 m noise; the noise is not amplified.",
    "arm_pd": "6.4.4: the PD controller extends the end effector 10 cm.",
}


def _num(v, fmt=".3g") -> str:
    return "n/a" if v is None or (isinstance(v, float) and not
                                  math.isfinite(v)) else format(v, fmt)


def scenario_checks(name: str, scenario, log: SimulationLog,
                    metrics: dict) -> dict[str, str]:
    """Check strings by figure kind ('*' for every figure)."""
    ch, t = metrics["channels"], log.t
    z_err = log.channel("state", "z") - log.reference_value("z")
    late = t >= t[-1] - 1.0
    checks = {}
    if not np.all(np.isfinite(log["state"])):
        return {"*": "run diverged (non-finite state)"}
    track = ", ".join(
        f"{c}: final error {_num(float(log.reference_value(c)[-1] - log.channel('state', c)[-1]))}"
        f", settling {_num(ch[c]['settling_time'])} s"
        for c in ("z", "x", "y", "psi"))
    checks["*"] = track
    if name == "capsule_drop":
        cfg = plant_config(scenario)
        g = controller_gains(scenario)
        # Closed form: the controller's model keeps m = 2.0 kg while the
        # plant weighs 1.8 kg: excess acceleration g (m_model/m - 1) against
        # the altitude error stiffness p7 p8 + 1 (Eq 4.38 error dynamics).
        excess = cfg.quad.gravity * (cfg.mass(True) / cfg.mass(False) - 1.0)
        predicted = excess / (g.p7 * g.p8 + 1.0)
        checks["*"] = (f"altitude offset after the drop, mean(z - z_r) "
                       f"over the last 1 s = "
                       f"{_num(float(np.mean(z_err[late])))} m; "
                       f"closed form g(m_model/m - 1)/(p7 p8 + 1) = "
                       f"{_num(predicted)} m")
    if name == "capsule_pickup":
        i1 = int(np.searchsorted(t, 1.0))
        checks["*"] = (f"z(1 s) = {_num(float(log.channel('state', 'z')[i1]))}"
                       f" m (start 0.15 m), G at lift-off = "
                       f"{_num(float(log['ground_effect'][0, 0]))}, z rise "
                       f"time {_num(ch['z']['rise_time'])} s, final z error "
                       f"{_num(float(-z_err[-1]))} m")
    if log.has("total_disturbance"):
        d = metrics["disturbance"]
        checks["disturbance"] = "; ".join(
            f"{c}: rms(estimate - true) = {_num(d[c]['rms_error'])}, "
            f"rms(true) = {_num(d[c]['rms_true'])}" for c in d)
        Fz = log.channel("total_disturbance", "z")
        Fpsi = log.channel("total_disturbance", "psi")
        if name == "adrc_plant_a":
            checks["disturbance"] += (
                f"; late mean altitude estimate {_num(float(np.mean(Fz[late])))}"
                f" m/s^2 vs -g = -9.81; max |yaw estimate| "
                f"{_num(float(np.max(np.abs(Fpsi))))} rad/s^2 (a5 = "
                f"{_num(_a5(scenario))} with Table 6.1's Ixx != Iyy)")
    if name == "adrc_landing":
        zhat = log.channel("estimated_state", "z")
        zt = log.channel("state", "z")
        sig = scenario.noise.sigma.get("z", 0.0)
        ztrack = zt - log.reference_value("z")
        n = landing_numbers(log, plant_config(scenario).quad.skid_height)
        checks["*"] = (
            f"touchdown at {_num(n.touchdown_time)} s at "
            f"{_num(n.touchdown_speed)} m/s (peak descent "
            f"{_num(n.peak_descent_speed)} m/s), bounce "
            f"{_num(n.bounce_height)} m above the skids; "
            f"std(z_hat - z) = {_num(float(np.std(zhat - zt)))} m vs sigma = "
            f"{sig} m; rms(z - z_L) = {_num(rms(ztrack))} m; final z = "
            f"{_num(float(zt[-1]))} m (profile end 0.150 m); max G = "
            f"{_num(float(np.max(log['ground_effect'])))}")
    if name == "arm_pd" and log.has("arm_state"):
        q = log["arm_state"][:, 0]
        a = metrics.get("arm", {})
        checks["*"] = (f"final extension {_num(100 * float(q[-1]))} cm of "
                       f"{100 * scenario.arm.reference:g} cm; overshoot "
                       f"{_num(a.get('overshoot_percent'))} %; 2% settling "
                       f"{_num(a.get('settling_time'))} s (closed form "
                       f"poles: see control.arm_pd)")
    return checks


# Tracking thresholds of the verdicts (the claims tests use the same):
# z and psi within 0.01 m / 0.05 deg, x and y within 2 % of the 5 m step.
_TRACK_TOL = {"z": 0.01, "x": 0.1, "y": 0.1, "psi": math.radians(0.05)}
# [rad/s^2 | m/s^2] disturbance-estimate error counted as zero.
_DIST_FLOOR = 1e-3


def _final_error(log, c) -> float:
    return float(log.reference_value(c)[-1] - log.channel("state", c)[-1])


def scenario_verdicts(name: str, scenario, log: SimulationLog,
                      metrics: dict) -> dict[str, tuple[str, str]]:
    """(verdict, threshold) by figure kind ('*' for every figure), the
    verdict being 'agree', 'disagree' or 'partly'."""

    def v(ok, partly=False):
        return AGREE if ok else (PARTLY if partly else DISAGREE)
    if not np.all(np.isfinite(log["state"])):
        return {"*": (DISAGREE, "agree if the run stays finite")}
    t = log.t
    late = t >= t[-1] - 1.0
    e = {c: abs(_final_error(log, c)) for c in _TRACK_TOL}
    tracks = all(e[c] < _TRACK_TOL[c] for c in _TRACK_TOL)
    track_rule = ("agree if the final |error| is below z 0.01 m, x/y 0.1 m "
                  "(2 %), psi 0.05 deg")
    out = {"*": (v(tracks, all(x < 0.2 for x in e.values())),
                 track_rule + "; partly if all below 0.2")}
    z_err = log.channel("state", "z") - log.reference_value("z")
    if name == "backstepping_plant_b":
        out["*"] = (v(all(x < 0.2 for x in e.values())),
                    "agree if every final |error| < 0.2 (m, rad)")
    if name == "capsule_drop":
        from drake_quad.experiments.scenario import controller_gains
        cfg, g = plant_config(scenario), controller_gains(scenario)
        excess = cfg.quad.gravity * (cfg.mass(True) / cfg.mass(False) - 1.0)
        predicted = excess / (g.p7 * g.p8 + 1.0)
        off = float(np.mean(z_err[late]))
        rel = abs(off / predicted - 1.0)
        out["*"] = (v(rel <= 0.15 and off > 0.05, off > 0.05),
                    "agree if the offset is > 0.05 m and within 15 % of the "
                    "closed form; partly if only > 0.05 m")
    if name == "capsule_pickup":
        z1 = float(log.channel("state", "z")[int(np.searchsorted(t, 1.0))])
        out["*"] = (v(z1 > 1.0 and abs(z_err[-1]) < 0.2, z1 > 1.0),
                    "agree if z(1 s) > 1 m and the final |z error| < 0.2 m")
    if log.has("total_disturbance"):
        d = metrics["disturbance"]
        # A channel with (almost) nothing to estimate counts by an absolute
        # floor: 1e-3 (rad/s^2 or m/s^2).
        ratio = max(0.0 if d[c]["rms_error"] < _DIST_FLOOR else
                    d[c]["rms_error"] / max(d[c]["rms_true"], 1e-12)
                    for c in d)
        out["disturbance"] = (
            v(ratio <= 0.2, ratio <= 0.5),
            "agree if rms(estimate - true) <= 0.2 rms(true) (or < 1e-3) on "
            "every channel over the last 1 s; partly if <= 0.5")
        if name == "adrc_plant_a":
            Fz = log.channel("total_disturbance", "z")
            ok = abs(float(np.mean(Fz[late])) + 9.81) < 0.1
            out["disturbance"] = (
                v(ok and ratio <= 0.2, ok),
                "agree if the late altitude estimate is within 0.1 m/s^2 of "
                "-g and every channel's rms error <= 0.2 rms(true); partly "
                "if only the first (the yaw estimate is not zero with Table "
                "6.1's Ixx != Iyy)")
    if name == "adrc_landing":
        n = landing_numbers(log, plant_config(scenario).quad.skid_height)
        soft = (n.touchdown_speed <= SOFT_TOUCHDOWN
                and n.bounce_height <= NO_BOUNCE)
        out["*"] = (v(soft), f"agree if touchdown <= {SOFT_TOUCHDOWN} m/s "
                    f"and bounce <= {NO_BOUNCE} m (see the landing claims "
                    f"for why it fails and the landing that agrees)")
    if name == "arm_pd" and log.has("arm_state"):
        q = float(log["arm_state"][-1, 0])
        ref = scenario.arm.reference
        out["*"] = (v(abs(q - ref) <= 0.02 * ref),
                    "agree if the final extension is within 2 % of the "
                    "reference")
    return out


def _a5(scenario) -> float:
    q = plant_config(scenario).quad
    return (q.Ixx - q.Iyy) / q.Izz if scenario.plant.model == "A" else (
        q.Ixx_bar - q.Iyy_bar) / q.Izz_bar


def reproduce(out_dir: pathlib.Path, quick: bool) -> list[dict]:
    """Writes the Chapter 6 controller figures under out_dir/chapter6."""
    from drake_quad.analysis.plots import plot_figures
    from drake_quad.analysis.simulation import run_scenario
    out_dir = pathlib.Path(out_dir)
    entries = []
    for name, _ in list_scenarios():
        path = scenario_file(name)
        text = None
        if quick:
            text = f"{{duration: {QUICK_DURATION.get(name, QUICK_DEFAULT)}}}"
            if name == "capsule_drop":
                text = "{duration: 3.0, payload: {drop_time: 1.5}}"
        scenario = load_scenario(path, scenario_text=text)
        sub = out_dir / "chapter6" / name
        sub.mkdir(parents=True, exist_ok=True)
        try:
            result = run_scenario(scenario)
        except (RuntimeError, ValueError) as e:
            for fig in scenario.figures:
                entries.append({"figure": f"Fig {fig.number}", "file": "",
                                "claim": CLAIMS.get(name, ""),
                                "check": f"run failed: {e}",
                                "verdict": "disagree",
                                "threshold": "agree if the run completes"})
            continue
        log = result.log
        if scenario.arm is not None:
            log.meta["arm_reference"] = scenario.arm.reference
        metrics = closed_loop_metrics(log)
        checks = scenario_checks(name, scenario, log, metrics)
        verdicts = scenario_verdicts(name, scenario, log, metrics)
        ok = np.all(np.isfinite(log["state"]))
        if ok:
            plot_figures(scenario.figures, log, sub)
        for fig in scenario.figures:
            entries.append({
                "figure": f"Fig {fig.number}",
                "file": (str((sub / f"{figure_file(fig)}.png")
                             .relative_to(out_dir)) if ok else ""),
                "claim": CLAIMS.get(name, ""),
                "check": checks.get(fig.kind, checks["*"]),
                "verdict": verdicts.get(fig.kind, verdicts["*"])[0],
                "threshold": verdicts.get(fig.kind, verdicts["*"])[1],
                "scenario": name,
            })
    return entries
