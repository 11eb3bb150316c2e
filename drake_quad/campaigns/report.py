"""Monte Carlo outputs: the per-sample CSV (one row per sample, with its
seed), the summary (Clopper-Pearson 95 % intervals, landing error and
touchdown speed percentiles, failure reasons), its Markdown, the histograms
and scatter plot, and the YAML mission scenario of every failed mission row
(``failed/<index>_seed<seed>.yaml``, the resolved scenario of
``drake-quad mission --print-config``: ``drake-quad mission FILE``
replays it)."""

from __future__ import annotations

import csv
import math
import pathlib
import re

import numpy as np

from drake_quad.campaigns.mc_schema import MonteCarloConfig
from drake_quad.campaigns.sampling import (
    draw_sample, fault_scenario, mission_scenario_for)
from drake_quad.campaigns.statistics import distribution_summary, rate_summary
from drake_quad.mission.resolve import print_config_yaml

CSV_COLUMNS = (
    "index", "seed", "outcome", "failure_reason", "landing_error",
    "landing_error_align_end", "landing_error_at_1m",
    "landing_dx", "landing_dy", "touchdown_speed", "touchdown_time",
    "release_error", "capsule_x", "capsule_y", "eps_x", "eps_y",
    "vision_dx", "vision_dy", "mass_factor", "inertia_factor_x",
    "inertia_factor_y", "inertia_factor_z", "rotor_limit_factor",
    "dryden_heading", "drake_seed", "dryden_state_seed", "imu_bias_x",
    "imu_bias_y", "imu_bias_z", "sim_time", "camera_frames",
    "wall_time", "cpu_time", "batch_size", "final_mode", "mission_reason",
    "retries", "fault", "min_clearance", "collisions", "planner_failures",
    "expected_final_mode", "fault_ok", "scenario_yaml", "replay")


def summarize(config: MonteCarloConfig, rows: list[dict]) -> dict:
    n = len(rows)
    outcomes = [r.get("outcome") or "error" for r in rows]
    reasons: dict = {}
    for r in rows:
        reason = r.get("failure_reason") or r.get("failure")
        if reason:
            # Group by kind: sample-specific numbers become '#'.
            reason = re.sub(r"-?\d+\.\d+", "#", str(reason))
            reasons[reason] = reasons.get(reason, 0) + 1
    success = sum(o == "success" for o in outcomes)
    crashes = sum(o == "crash" for o in outcomes)
    landed_err = [r.get("landing_error", math.nan) for r in rows]
    inside = sum(1 for e in landed_err
                 if e is not None and math.isfinite(e)
                 and e <= config.zone_radius)
    extra = {}
    if config.kind == "faults":
        extra["faults"] = [
            {"fault": r.get("fault"), "expected": r.get("expected_final_mode"),
             "final_mode": r.get("final_mode"), "ok": bool(r.get("fault_ok")),
             "reason": r.get("failure_reason") or ""} for r in rows]
    return {
        **extra,
        "inside_zone": rate_summary(inside, n),
        "description": config.description,
        "kind": config.kind,
        "samples": n,
        "base_seed": config.seed,
        "success": rate_summary(success, n),
        "crashes": rate_summary(crashes, n),
        "outcomes": {k: outcomes.count(k) for k in sorted(set(outcomes))},
        "failure_reasons": reasons,
        "zone_radius": config.zone_radius,
        "landing_error": distribution_summary(landed_err),
        # Mission kinds: the same distance at the end of ALIGN and 1 m up
        # in the descent (drake_quad.mission.run.LANDING_PHASES).
        "landing_error_by_phase": {
            k: distribution_summary([r.get(f"landing_error_{k}", math.nan)
                                     for r in rows])
            for k in ("align_end", "at_1m")},
        "touchdown_speed": distribution_summary(
            [r.get("touchdown_speed", math.nan) for r in rows]),
        "release_error": distribution_summary(
            [r.get("release_error", math.nan) for r in rows]),
        "min_clearance": distribution_summary(
            [r.get("min_clearance", math.nan) for r in rows],
            percentiles=(5, 50)),
        "collisions": sum(int(r.get("collisions") or 0) for r in rows),
        "failed_seeds": [r["seed"] for r in rows
                         if r.get("outcome") != "success" and "seed" in r],
    }


def write_rows_csv(rows: list[dict], path) -> None:
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(CSV_COLUMNS) + ["failure"],
                           extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: r.get(k, "") for k in list(CSV_COLUMNS)
                        + ["failure"]})


def plot_campaign(config: MonteCarloConfig, rows: list[dict], out_dir) -> list:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out_dir = pathlib.Path(out_dir)
    files = []
    err = np.array([r.get("landing_error", math.nan) for r in rows], float)
    spd = np.array([r.get("touchdown_speed", math.nan) for r in rows], float)
    fig, ax = plt.subplots(1, 2, figsize=(10, 4))
    e = err[np.isfinite(err)]
    ax[0].hist(e, bins=max(5, min(40, len(e) // 3 + 1)), color="tab:blue")
    ax[0].axvline(config.zone_radius, color="tab:red",
                  label=f"zone of reach {config.zone_radius} m")
    ax[0].set_xlabel("landing error [m]")
    ax[0].set_ylabel("samples")
    ax[0].legend(fontsize=8)
    s = spd[np.isfinite(spd)]
    ax[1].hist(s, bins=max(5, min(40, len(s) // 3 + 1)), color="tab:green")
    ax[1].axvline(0.3, color="tab:red", label="target 0.3 m/s")
    ax[1].set_xlabel("touchdown speed [m/s]")
    ax[1].legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(out_dir / "histograms.png", dpi=110)
    plt.close(fig)
    files.append("histograms.png")
    fig, ax = plt.subplots(figsize=(5, 5))
    th = np.linspace(0, 2 * np.pi, 200)
    ax.plot(config.zone_radius * np.cos(th), config.zone_radius * np.sin(th),
            "r-", label="zone of reach")
    colors = {"success": "tab:blue", "miss": "tab:orange",
              "crash": "tab:red", "timeout": "tab:gray"}
    for outcome, c in colors.items():
        pts = [(r["landing_dx"], r["landing_dy"]) for r in rows
               if r.get("outcome") == outcome
               and np.isfinite(r.get("landing_dx", math.nan))]
        if pts:
            p = np.array(pts)
            ax.scatter(p[:, 0], p[:, 1], s=10, c=c, label=outcome)
    ax.set_aspect("equal")
    lim = max(0.2, float(np.nanmax(np.abs(err))) if np.isfinite(err).any()
              else 0.2) * 1.1
    ax.set_xlim(-lim, lim)
    ax.set_ylim(-lim, lim)
    ax.set_xlabel("landing dx [m]")
    ax.set_ylabel("landing dy [m]")
    ax.legend(fontsize=8)
    ax.set_title("touchdown relative to the capsule")
    fig.tight_layout()
    fig.savefig(out_dir / "landing_scatter.png", dpi=110)
    plt.close(fig)
    files.append("landing_scatter.png")
    return files


def _journal_lines(summary: dict) -> list:
    j = summary.get("journal")
    if not j:
        return []
    lines = [f"- journal: {j['rows']} of {j['planned']} planned samples"
             + ("" if j["complete"] else
                f" (PARTIAL: {j['missing']} not flown yet; resume with "
                f"{j.get('resume')})")]
    for e in summary.get("errors", [])[:20]:
        lines.append(f"- error row {e['index']} (seed {e['seed']}): "
                     f"{e['failure']}; replay: {e['replay']}")
    return lines


def _phase_lines(summary: dict) -> list:
    """The landing error at the end of ALIGN and at 1 m (mission kinds)."""
    by = summary.get("landing_error_by_phase") or {}
    words = dict(align_end="at the end of ALIGN", at_1m="at 1 m")
    return [f"- landing error {words[k]} [m]: P50 {d['p50']:.4f}, P95 "
            f"{d['p95']:.4f}, max {d['max']:.4f}"
            for k, d in by.items() if d.get("count")]


def summary_markdown(summary: dict) -> str:
    if not summary.get("samples"):
        return "\n".join([f"# Monte Carlo: {summary['description']}", "",
                          "- no sample has finished yet",
                          *_journal_lines(summary), ""])
    s, le, ts = summary["success"], summary["landing_error"], \
        summary["touchdown_speed"]
    lines = [
        f"# Monte Carlo: {summary['description']}", "",
        *_journal_lines(summary),
        f"- samples: {summary['samples']} (base seed {summary['base_seed']},"
        f" kind {summary['kind']})",
        f"- success: {s['successes']}/{s['trials']} = {100 * s['rate']:.1f} %"
        f" (Clopper-Pearson 95 %: {100 * s['ci_low']:.1f}-"
        f"{100 * s['ci_high']:.1f} %)",
        f"- touched down inside the zone of reach: "
        f"{summary['inside_zone']['successes']}/{s['trials']} "
        f"(95 %: {100 * summary['inside_zone']['ci_low']:.1f}-"
        f"{100 * summary['inside_zone']['ci_high']:.1f} %)",
        f"- crashes: {summary['crashes']['successes']}",
        f"- outcomes: {summary['outcomes']}",
        f"- failure reasons: {summary['failure_reasons'] or 'none'}",
        f"- landing error [m]: P50 {le['p50']:.4f}, P95 {le['p95']:.4f}, "
        f"max {le['max']:.4f} (zone of reach {summary['zone_radius']} m)",
        *_phase_lines(summary),
        f"- touchdown speed [m/s]: P50 {ts['p50']:.3f}, P95 {ts['p95']:.3f},"
        f" max {ts['max']:.3f}",
        ("- release error [m]: n/a (no deployment in this kind)"
         if summary["release_error"]["count"] == 0 else
         f"- release error [m] (capsule impact point vs survey point): "
         f"P50 {summary['release_error']['p50']:.4f}, P95 "
         f"{summary['release_error']['p95']:.4f}, max "
         f"{summary['release_error']['max']:.4f}"),
        *([] if summary.get("min_clearance", {}).get("count", 0) == 0 else [
            f"- obstacles: {summary['collisions']} collisions; minimum "
            f"clearance of the body sphere [m]: P5 "
            f"{summary['min_clearance']['p5']:.3f}, P50 "
            f"{summary['min_clearance']['p50']:.3f}"]),
        f"- failed seeds (replay with --replay SEED): "
        f"{summary['failed_seeds'][:20]}", ""]
    if summary.get("failed_scenarios"):
        lines.append(f"- failed rows' mission scenarios (replay with "
                     f"drake-quad mission FILE): "
                     f"{summary['failed_scenarios'][:20]}")
    for f in summary.get("faults", []):
        lines.append(f"- fault {f['fault']}: expected {f['expected']}, got "
                     f"{f['final_mode']} -> {'OK' if f['ok'] else 'FAIL'}"
                     f" ({f['reason']})")
    return "\n".join(lines)


def failed_row_scenario(config: MonteCarloConfig, row: dict):
    """The MissionScenario that flew a mission/faults row (rebuilt from its
    seed or fault name), or None for a landing row."""
    if config.kind == "faults":
        return fault_scenario(config, row["fault"])
    if config.kind == "mission":
        return mission_scenario_for(config, draw_sample(config, row["seed"]))
    return None


def write_failed_scenarios(config: MonteCarloConfig, rows: list[dict],
                           out_dir) -> list:
    """Writes ``failed/<index>_seed<seed>.yaml`` for every non-success
    mission/faults row (sets the row's ``scenario_yaml``); returns the
    relative paths."""
    out_dir = pathlib.Path(out_dir)
    files = []
    for r in rows:
        if r.get("outcome") == "success" or config.kind == "landing" or \
                r.get("seed") is None:
            continue
        scenario = failed_row_scenario(config, r)
        name = f"failed/{r['index']:04d}_seed{r['seed']}" + (
            f"_{r['fault']}" if r.get("fault") else "") + ".yaml"
        (out_dir / "failed").mkdir(exist_ok=True)
        (out_dir / name).write_text(
            f"# {config.description}: row {r['index']}, outcome "
            f"{r.get('outcome')} ({r.get('failure_reason') or ''}).\n"
            f"# Replay: drake-quad mission {name}\n"
            + print_config_yaml(scenario))
        r["scenario_yaml"] = name
        files.append(name)
    return files
