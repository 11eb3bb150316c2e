"""The trajopt scenario files (strict), the CLI, reproduce() and the
notebook, run for real with shortened problems."""

import json
import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

from drake_quad.cli import main
from drake_quad.planning.reproduce import reproduce
from drake_quad.planning.scenario import load_scenario, to_problem
from drake_quad.scenario.catalog import scenario_file

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.parametrize("name", ["altitude", "roll", "pitch", "yaw", "full"])
def test_scenarios_load(name):
    s = load_scenario(scenario_file(f"trajopt_{name}"))
    assert to_problem(s).num_segments == 50


def test_misspelt_key_and_bad_value_are_named():
    f = scenario_file("trajopt_full")
    with pytest.raises(ValueError, match="trajopt.solvr"):
        load_scenario(f, "{solvr: ipopt}")
    with pytest.raises(ValueError, match="rotor_limit_fraction"):
        load_scenario(f, "{rotor_limit_fraction: 1.5}")
    with pytest.raises(ValueError, match=r"tracking\[0\]"):
        load_scenario(f, "{tracking: [feedback]}")


def test_cli_writes_solution_and_plots(tmp_path):
    rc = main(["trajopt", str(scenario_file("trajopt_altitude")),
               "--scenario-text", "{num_segments: 20}",
               "--out", str(tmp_path)])
    assert rc == 0
    sol = json.loads((tmp_path / "solution.json").read_text())
    assert len(sol["knot_times"]) == 21 and len(sol["states"]) == 21
    assert sol["solver"] == "casadi_ipopt"
    assert sol["status"] == "Solve_Succeeded"
    assert sol["states"][-1][0] == pytest.approx(5.0, abs=1e-6)
    # Every output carries its per-segment error estimate and tolerance.
    acc = sol["accuracy"]
    assert len(acc["position_error_m"]) == sol["num_segments"] == 20
    assert acc["tolerance_met"] and acc["position_tolerance_m"] == 1e-3
    assert acc["max_position_error_m"] == max(acc["position_error_m"])
    assert sol["refinements"] == 0 and len(sol["refinement_history"]) == 1
    assert (tmp_path / "altitude_accuracy.png").stat().st_size > 1000
    modes = {t["mode"]: t for t in sol["tracking"]}
    assert modes["lqr"]["rms_error"] < 1e-3
    assert (tmp_path / "altitude_dynamics.png").stat().st_size > 1000
    assert (tmp_path / "altitude_input.png").stat().st_size > 1000
    assert main(["trajopt", str(scenario_file("trajopt_altitude")),
                 "--scenario-text", "{num_segmnts: 20}",
                 "--out", str(tmp_path)]) == 2


def test_reproduce_quick(tmp_path):
    entries = reproduce(tmp_path, quick=True)
    figs = {e["figure"] for e in entries}
    assert figs == {f"Fig 6.{n}" for n in range(60, 68)}
    for e in entries:
        assert (tmp_path / e["file"]).is_file()


@pytest.mark.slow
def test_notebook_executes(tmp_path, monkeypatch):
    nb = nbformat.read(ROOT / "notebooks/trajopt.ipynb", as_version=4)
    for cell in nb.cells:
        assert not cell.get("outputs"), "commit the notebook with outputs cleared"
    monkeypatch.setenv("DRAKE_QUAD_QUICK", "1")
    monkeypatch.setenv("DRAKE_QUAD_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    NotebookClient(nb, timeout=300, kernel_name="python3").execute()
    assert list((tmp_path / "notebooks" / "trajopt").glob("*.png"))
