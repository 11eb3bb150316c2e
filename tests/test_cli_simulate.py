"""The real CLI on short runs: simulate (files written, bad input -> exit 2,
nothing written), the scenario list, compare and reproduce smoke runs."""

import json
import subprocess
import sys

import numpy as np

from drake_quad.analysis.logging import SimulationLog
from drake_quad.cli import main
from drake_quad.scenario.catalog import scenario_file


def test_simulate_writes_every_artefact(tmp_path):
    out = tmp_path / "landing"
    rc = main(["simulate", str(scenario_file("adrc_landing")),
               "--out", str(out), "--scenario-text", "{duration: 0.5}"])
    assert rc == 0
    for name in ("log.npz", "log.csv", "metrics.json", "diagram.dot",
                 "diagram.svg", "scenario.yaml",
                 "fig6_52_altitude_landing.png", "fig6_55_disturbance_landing.png",
                 "fig6_50_noise_integrator.png"):
        assert (out / name).is_file(), name
    log = SimulationLog.load_npz(out / "log.npz")
    assert log.t[-1] == 0.5 and log["state"].shape == (51, 12)
    for sig in ("estimated_state", "total_disturbance", "true_disturbance",
                "U", "rotor_speeds", "saturated"):
        assert log.has(sig), sig
    header = (out / "log.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["t", "state.phi"] and "true_disturbance.z" in header
    m = json.loads((out / "metrics.json").read_text())
    assert set(m["channels"]) == {"phi", "theta", "psi", "z", "x", "y"}
    assert {"rise_time", "settling_time", "overshoot_percent",
            "steady_state_error", "IAE", "ISE"} <= set(m["channels"]["z"])
    assert "effort_u2" in m["inputs"]["U1"]
    dot = (out / "diagram.dot").read_text()
    for name in ("plant", "controller", "mixer", "reference", "sensor_noise",
                 "true_disturbance", "logger_state"):
        assert f"name={name}" in dot, name


def test_bad_scenario_exits_2_and_writes_nothing(tmp_path, capsys):
    out = tmp_path / "bad"
    rc = main(["simulate", str(scenario_file("adrc_plant_a")),
               "--out", str(out), "--scenario-text",
               "{controller: {gainz: {p1: 3}}}"])
    assert rc == 2 and not out.exists()
    assert "scenario.controller.gainz" in capsys.readouterr().err
    rc = main(["simulate", str(scenario_file("adrc_plant_a")),
               "--out", str(out), "--scenario-text", "{duration: 0}"])
    assert rc == 2 and not out.exists()


def test_diverged_run_exits_3_with_the_named_cause(tmp_path, capsys):
    # A 60 m/s^2 gale on the x row (inside WindParams' range) blows the
    # vehicle away: the guard stops the run with a named cause, the outputs
    # up to then are written and the exit code says "run failed", not
    # "bad input".
    out = tmp_path / "gale"
    rc = main(["simulate", str(scenario_file("adrc_plant_b_wind")),
               "--out", str(out), "--scenario-text",
               "{duration: 10.0, wind: {alpha: [0, 0, 0, 0, 60, 0], "
               "beta: [0, 0, 0, 0, 0, 0], frequency: 2.0}}"])
    assert rc == 3
    m = json.loads((out / "metrics.json").read_text())
    assert m["run"]["fault"] in ("diverged_position", "diverged_velocity",
                                 "diverged_attitude")
    assert 0 < m["run"]["fault_time"] < 10.0
    assert m["run"]["fault"] in capsys.readouterr().err


def test_list_names_every_closed_loop_scenario():
    r = subprocess.run(
        [sys.executable, "-m", "drake_quad.cli", "scenarios", "--kind",
         "closed-loop"], capture_output=True, text=True, check=True)
    names = [line.split()[0] for line in r.stdout.splitlines()
             if line.startswith("  ")]
    assert {"backstepping_plant_a", "adrc_landing", "capsule_pickup",
            "arm_pd"} <= set(names)


def test_compare_quick_writes_table_and_figures(tmp_path):
    from drake_quad.analysis.compare import (
        COLUMNS, run_comparison, write_figures, write_table)
    rows, logs = run_comparison(duration=0.3, drop_time=0.15,
                                cases=("nominal", "drop"))
    assert {(r["case"], r["plant"], r["controller"]) for r in rows} == {
        ("nominal", p, c) for p in "AB" for c in ("backstepping", "adrc")
    } | {("drop", "B", c) for c in ("backstepping", "adrc")}
    csv_path, md_path = write_table(rows, tmp_path)
    lines = csv_path.read_text().splitlines()
    assert lines[0].split(",") == list(COLUMNS) and len(lines) == 7
    assert "| drop | B | adrc |" in md_path.read_text()
    figs = write_figures(rows, logs, tmp_path)
    assert all(p.is_file() for p in figs) and len(figs) >= 2


def test_reproduce_report_pairs_figures_with_claims(tmp_path):
    from drake_quad.reproduce.report import write_report
    from drake_quad.reproduce.chapter6 import scenario_checks
    from drake_quad.analysis.metrics import closed_loop_metrics
    from drake_quad.analysis.plots import plot_figures
    from drake_quad.analysis.simulation import run_scenario
    from drake_quad.experiments import load_scenario
    s = load_scenario(scenario_file("arm_pd"),
                      scenario_text="{duration: 3.0}")
    log = run_scenario(s).log
    log.meta["arm_reference"] = 0.10
    checks = scenario_checks("arm_pd", s, log, closed_loop_metrics(log))
    paths = plot_figures(s.figures, log, tmp_path)
    entries = [{"figure": f"Fig {f.number}", "file": p.name,
                "claim": "extends 10 cm", "check": checks["*"]}
               for f, p in zip(s.figures, paths)]
    md, html = write_report(entries, tmp_path)
    assert "Fig 6.57" in md.read_text() and "final extension" in md.read_text()
    assert html.read_text().count("data:image/png;base64") == 3
    q = log["arm_state"][:, 0]
    assert abs(q[-1] - 0.10) < 0.005     # 6.4.4: extends 10 cm
    assert np.all(q <= 0.15 + 1e-3)
