"""The committed results of the thesis-controller trial (the campaigns of
:data:`CAMPAIGNS`), so the default report carries them.

Each campaign folder under ``trial_results/`` holds the campaign's
``summary.json``, ``samples.csv`` cut to the columns the report reads, and
``provenance.json``: the command that made it, the versions of every
package it ran with, the SHA-256 of the campaign file and the wall time.
The report marks a stored result stale when the campaign file has changed
since.

Refresh (runs the campaign here and stores it; a mission campaign takes
about an hour on two cores)::

    python -m drake_quad.reproduce.trial_store thesis_landing imu_landing
    python -m drake_quad.reproduce.trial_store thesis_mission imu_mission
"""

from __future__ import annotations

import argparse
import csv
import hashlib
import json
import pathlib
import platform
import shutil
import subprocess
import sys
import tempfile
import time
from importlib import metadata

from drake_quad.experiments import diagrams_dir

STORE = pathlib.Path(__file__).resolve().parent / "trial_results"

# (folder, campaign label, landing controller, campaign file) in table
# order.
CAMPAIGNS = (
    ("thesis_landing", "retrieval landings (mc_landing_thesis_conditions_thesis_controller)",
     "thesis", "mc_landing_thesis_conditions_thesis_controller.yaml"),
    ("imu_landing", "retrieval landings (mc_landing_thesis_conditions_imu_aided)", "imu_aided",
     "mc_landing_thesis_conditions_imu_aided.yaml"),
    ("thesis_mission", "whole missions (mc_mission_thesis_conditions_thesis_controller)",
     "thesis", "mc_mission_thesis_conditions_thesis_controller.yaml"),
    ("imu_mission", "whole missions (mc_mission_thesis_conditions_imu_aided)",
     "imu_aided", "mc_mission_thesis_conditions_imu_aided.yaml"),
)
FOLDERS = tuple(c[0] for c in CAMPAIGNS)
# The samples.csv columns the report reads.
COLUMNS = ("index", "seed", "outcome", "landing_error", "touchdown_speed")
_PACKAGES = ("drake_quad", "drake", "numpy", "scipy", "casadi",
             "opencv-python-headless", "dask", "distributed")


def campaign_file(folder: str) -> pathlib.Path:
    for f, _, _, name in CAMPAIGNS:
        if f == folder:
            return diagrams_dir() / name
    raise ValueError(f"campaign {folder!r}: one of {FOLDERS}")


def command(folder: str) -> str:
    return (f"drake-quad montecarlo diagrams/{campaign_file(folder).name} "
            f"--out DIR/{folder}")


def file_digest(path: pathlib.Path) -> str:
    return hashlib.sha256(pathlib.Path(path).read_bytes()).hexdigest()


def versions() -> dict:
    out = {"python": platform.python_version()}
    for p in _PACKAGES:
        try:
            out[p] = metadata.version(p)
        except metadata.PackageNotFoundError:
            out[p] = None
    return out


def store(src: pathlib.Path, folder: str, *, wall_time: float | None = None,
          dest: pathlib.Path = STORE) -> pathlib.Path:
    """Copies campaign output ``src`` (a ``drake-quad montecarlo --out``
    folder) into ``dest/folder`` with its provenance."""
    src = pathlib.Path(src)
    if not (src / "summary.json").is_file():
        raise ValueError(f"{src}: no summary.json (not a campaign output)")
    out = pathlib.Path(dest) / folder
    out.mkdir(parents=True, exist_ok=True)
    shutil.copyfile(src / "summary.json", out / "summary.json")
    with open(src / "samples.csv", newline="") as f_in, \
            open(out / "samples.csv", "w", newline="") as f_out:
        w = csv.DictWriter(f_out, fieldnames=COLUMNS)
        w.writeheader()
        for row in csv.DictReader(f_in):
            w.writerow({k: row.get(k, "") for k in COLUMNS})
    path = campaign_file(folder)
    (out / "provenance.json").write_text(json.dumps({
        "command": command(folder), "campaign_file": f"diagrams/{path.name}",
        "campaign_sha256": file_digest(path), "versions": versions(),
        "wall_time_s": wall_time}, indent=2) + "\n")
    return out


def provenance(folder_path: pathlib.Path) -> dict | None:
    p = pathlib.Path(folder_path) / "provenance.json"
    return json.loads(p.read_text()) if p.is_file() else None


def is_stale(folder: str, prov: dict | None) -> bool:
    """The campaign file changed since the stored result was made."""
    return prov is not None and prov.get("campaign_sha256") != file_digest(
        campaign_file(folder))


def run_and_store(folder: str, *, dest: pathlib.Path = STORE) -> pathlib.Path:
    """Runs the campaign with this environment's ``drake-quad`` and stores
    it."""
    exe = pathlib.Path(sys.executable).with_name("drake-quad")
    with tempfile.TemporaryDirectory() as tmp:
        out = pathlib.Path(tmp) / folder
        start = time.perf_counter()
        subprocess.run([str(exe), "montecarlo", str(campaign_file(folder)),
                        "--out", str(out), "--no-progress"], check=True)
        return store(out, folder, wall_time=time.perf_counter() - start,
                     dest=dest)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m drake_quad.reproduce.trial_store",
        description="run thesis-trial campaigns and store their results "
                    "for the reproduce report")
    p.add_argument("campaigns", nargs="+", choices=FOLDERS)
    p.add_argument("--from-dir", type=pathlib.Path, default=None,
                   help="store the outputs already in DIR/<campaign> "
                        "instead of running them")
    args = p.parse_args(argv)
    for folder in args.campaigns:
        if args.from_dir is not None:
            out = store(args.from_dir / folder, folder)
        else:
            out = run_and_store(folder)
        print(f"stored {folder} -> {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
