"""Backstepping vs ADRC across cases (the comparison Section 6.6 describes in
words): Plant A and B under nominal, wind, capsule drop, pick-up and noise.

Each case is a YAML override of the Scenario defaults, so every run is an
ordinary scenario (``drake-quad simulate`` can replay any row with the same
text). A run that diverges is kept in the table with its status.
"""

from __future__ import annotations

import math
import pathlib

import numpy as np

from drake_quad.analysis.logging import SimulationLog
from drake_quad.analysis.metrics import closed_loop_metrics, rms
from drake_quad.experiments import load_scenario

_WIND = ("wind: {alpha: [0.1, 0.1, 0.1, 0.1, 0.1, 0.1], "
         "beta: [0.25, 0.25, 0.25, 0.25, 0.25, 0.25], frequency: 2.0}")

# case -> (plants it applies to, YAML override, what it disturbs)
CASES = {
    "nominal": (("A", "B"), "{reference: {z: 5.0, x: 5.0, y: 5.0, "
                "psi_deg: 5.0}}", "Section 6.2 steps from the skids"),
    "wind": (("B",), "{reference: {z: 5.0, x: 5.0, y: 5.0, psi_deg: 5.0}, "
             + _WIND + "}", "Section 6.2 steps with Eq 3.26 wind"),
    "drop": (("B",), "{initial_state: {z: 5.0}, reference: {z: 5.0, x: 0.0,"
             " y: 0.0, psi_deg: 0.0}, payload: {drop_time: DROP}}",
             "hover at 5 m, capsule dropped (6.3.3)"),
    "pickup": (("B",), "{plant: {payload_attached: false}, reference: "
               "{z: 5.0, x: 0.0, y: 0.0, psi_deg: 0.0}, payload: "
               "{attach_time: 1.0, coupling_force: 0.98}}",
               "lift-off from 0.15 m with Eq 6.1 coupling (6.3.3)"),
    "noise": (("A", "B"), "{reference: {z: 5.0, x: 5.0, y: 5.0, "
              "psi_deg: 5.0}, noise: {sigma: {z: 0.14}}}",
              "Section 6.2 steps, sigma_z = 0.14 m measurement noise"),
}
CONTROLLERS = ("backstepping", "adrc")

COLUMNS = ("case", "plant", "controller", "status", "z_rise_time",
           "z_settling_time", "z_overshoot_percent", "z_steady_state_error",
           "z_IAE", "z_ISE", "x_IAE", "y_IAE", "psi_IAE", "U1_effort_u2",
           "z_max_dev_after_event", "z_rms_late", "eso_z_rms_error",
           "saturation_fraction")


def case_scenario(case: str, plant: str, controller: str, *,
                  duration: float, drop_time: float):
    """The Scenario of one (case, plant, controller) cell."""
    plants, text, _ = CASES[case]
    if plant not in plants:
        raise ValueError(f"case {case!r} applies to plants {plants}, "
                         f"not {plant!r}")
    text = text.replace("DROP", repr(drop_time))
    scenario = load_scenario(scenario_text=text)
    return load_scenario(
        defaults=scenario,
        scenario_text=(f"{{duration: {duration!r}, plant: {{model: {plant}}},"
                       f" controller: {{type: {controller}}}}}"))


def _row(case, plant, controller, log: SimulationLog | None, status: str,
         event_time: float) -> dict:
    row = {k: None for k in COLUMNS}
    row.update(case=case, plant=plant, controller=controller, status=status)
    if log is None:
        return row
    m = closed_loop_metrics(log)
    z = m["channels"]["z"]
    row.update(z_rise_time=z["rise_time"], z_settling_time=z["settling_time"],
               z_overshoot_percent=z["overshoot_percent"],
               z_steady_state_error=z["steady_state_error"],
               z_IAE=z["IAE"], z_ISE=z["ISE"],
               x_IAE=m["channels"]["x"]["IAE"],
               y_IAE=m["channels"]["y"]["IAE"],
               psi_IAE=m["channels"]["psi"]["IAE"],
               U1_effort_u2=m["inputs"]["U1"]["effort_u2"],
               saturation_fraction=m.get("saturation_fraction"))
    err = log.channel("state", "z") - log.reference_value("z")
    after = log.t >= event_time
    row["z_max_dev_after_event"] = float(np.max(np.abs(err[after])))
    late = log.t >= log.t[-1] - 0.25 * (log.t[-1] - log.t[0])
    row["z_rms_late"] = rms(err[late])
    if "disturbance" in m:
        row["eso_z_rms_error"] = m["disturbance"]["z"]["rms_error"]
    return row


def run_comparison(*, duration: float = 10.0, drop_time: float = 5.0,
                   cases=None, plants=("A", "B"), controllers=CONTROLLERS):
    """Runs every cell; returns (rows, logs by (case, plant, controller))."""
    from drake_quad.analysis.simulation import run_scenario
    rows, logs = [], {}
    for case in (cases or CASES):
        applies, _, _ = CASES[case]
        for plant in plants:
            if plant not in applies:
                continue
            for controller in controllers:
                scenario = case_scenario(case, plant, controller,
                                         duration=duration,
                                         drop_time=drop_time)
                event = drop_time if case == "drop" else 0.0
                try:
                    log = run_scenario(scenario).log
                    finite = np.all(np.isfinite(log["state"]))
                    status = "ok" if finite else "diverged (non-finite)"
                    if finite and np.max(np.abs(log["state"][:, 0:6:2])) \
                            > math.radians(80):
                        status = "diverged (attitude > 80 deg)"
                except (ValueError, RuntimeError) as e:
                    log, status = None, f"diverged ({e})"
                rows.append(_row(case, plant, controller, log, status, event))
                if log is not None:
                    logs[(case, plant, controller)] = log
    return rows, logs


def _fmt(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return "" if not math.isfinite(v) else f"{v:.4g}"
    return str(v)


def write_table(rows, out_dir: pathlib.Path) -> tuple[pathlib.Path, ...]:
    """comparison.csv and comparison.md."""
    import csv
    out_dir.mkdir(parents=True, exist_ok=True)
    csv_path = out_dir / "comparison.csv"
    with open(csv_path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({k: _fmt(r[k]) for k in COLUMNS})
    md = ["| " + " | ".join(COLUMNS) + " |",
          "|" + "---|" * len(COLUMNS)]
    for r in rows:
        md.append("| " + " | ".join(_fmt(r[k]) for k in COLUMNS) + " |")
    md_path = out_dir / "comparison.md"
    legend = "\n".join(f"- **{c}**: {CASES[c][2]}" for c in CASES)
    md_path.write_text(
        "# Backstepping vs ADRC (Section 6.6, measured)\n\n"
        f"Cases:\n{legend}\n\nUnits: times [s], IAE [m s], ISE [m^2 s], "
        "effort [N^2 s], deviations [m]; psi IAE [rad s].\n\n"
        + "\n".join(md) + "\n")
    return csv_path, md_path


def write_figures(rows, logs, out_dir: pathlib.Path) -> list[pathlib.Path]:
    """Disturbance-rejection overlays and a bar chart of z IAE."""
    from drake_quad.analysis.plots import plot_bars, plot_overlay
    paths = [plot_bars(
        [dict(r, case=f"{r['case']} ({r['plant']})") for r in rows],
        "z_IAE", out_dir / "comparison_z_IAE.png",
        "Altitude IAE per case: backstepping vs ADRC")]
    for case in ("drop", "pickup", "wind", "noise"):
        runs = {c: logs[(case, "B", c)] for c in CONTROLLERS
                if (case, "B", c) in logs}
        if runs:
            paths.append(plot_overlay(
                runs, "state", 6, out_dir / f"rejection_{case}_altitude.png",
                f"Altitude, Plant B, case '{case}': {CASES[case][2]}",
                "z [m]", reference=True))
    return paths
