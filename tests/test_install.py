"""The package installs anywhere: ``pip install .`` (not editable) into a
fresh venv outside the repository, then the installed ``drake-quad`` flies
a shipped scenario by name and a short mission, from a folder that has no
checkout in it (so the shipped scenarios can only come from the installed
package data)."""

import os
import pathlib
import subprocess
import sys

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

pytestmark = pytest.mark.slow


def _run(cmd, cwd, timeout):
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "VIRTUAL_ENV", "PYTHONHOME")}
    env["MPLBACKEND"] = "Agg"
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True,
                       timeout=timeout)
    assert r.returncode == 0, (f"{' '.join(map(str, cmd))}: exit "
                               f"{r.returncode}\n{r.stdout[-3000:]}\n"
                               f"{r.stderr[-3000:]}")
    return r


def test_a_non_editable_install_outside_the_repository_flies(tmp_path):
    from drake_quad.mission.resolve import print_config_yaml
    from drake_quad.mission.scenario import short_scenario

    venv, work = tmp_path / "venv", tmp_path / "work"
    work.mkdir()
    _run([sys.executable, "-m", "venv", str(venv)], work, 300)
    py = venv / "bin" / "python"
    _run([py, "-m", "pip", "install", "-q", "-c", str(ROOT / "constraints.txt"),
          str(ROOT)], work, 3000)
    where = _run([py, "-c", "import drake_quad; print(drake_quad.__file__)"],
                 work, 120).stdout.strip()
    assert pathlib.Path(where).is_relative_to(venv), where
    exe = venv / "bin" / "drake-quad"
    assert "adrc_plant_b_wind" in _run([exe, "scenarios"], work, 300).stdout
    _run([exe, "simulate", "adrc_plant_b_wind", "--out", "X"], work, 900)
    m = (work / "X" / "metrics.json").read_text()
    assert '"scenario": "adrc_plant_b_wind"' in m
    (work / "short.yaml").write_text(print_config_yaml(
        short_scenario(meshcat_period=0.0)))
    r = _run([exe, "mission", "short.yaml", "--out", "M", "--no-progress",
              "--no-meshcat"], work, 1800)
    assert "mission succeeded" in r.stdout, r.stdout
    assert (work / "M" / "mission.json").is_file()
