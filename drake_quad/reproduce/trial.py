"""The thesis's controllers on trial: the campaign table of the reproduce
report and of the manual's results, read from the ``drake-quad montecarlo``
outputs.

Four campaigns under the thesis's own conditions (wind of Eq 3.26 with
Section 6.4.2's numbers, sigma_z = 0.14 m of Table 6.1), each the same
seeds for both landing controllers:

    drake-quad montecarlo mc_thesis_controller --out DIR/thesis_landing
    drake-quad montecarlo mc_thesis_wind --out DIR/imu_landing
    drake-quad montecarlo mc_thesis_controller_mission --out DIR/thesis_mission
    drake-quad montecarlo mc_thesis_conditions_mission --out DIR/imu_mission

Rates carry their Clopper-Pearson 95 % interval; the touchdown speed its
mean with a 95 % interval (bootstrap over the samples, fixed seed) and the
P95 with a distribution-free 95 % interval (binomial order statistics).
"""

from __future__ import annotations

import csv
import json
import math
import pathlib

import numpy as np
from scipy import stats

# (folder, campaign label, landing controller) in table order.
CAMPAIGNS = (
    ("thesis_landing", "retrieval landings (mc_thesis_controller)",
     "thesis"),
    ("imu_landing", "retrieval landings (mc_thesis_wind)", "imu_aided"),
    ("thesis_mission", "whole missions (mc_thesis_controller_mission)",
     "thesis"),
    ("imu_mission", "whole missions (mc_thesis_conditions_mission)",
     "imu_aided"),
)


def quantile_interval(values, q: float, confidence: float = 0.95):
    """Distribution-free interval (lo, hi) for the q-quantile: order
    statistics k_lo, k_hi with Binomial(n, q) covering ``confidence``."""
    x = np.sort(np.asarray(values, float))
    n = x.size
    if n == 0:
        return math.nan, math.nan
    a = (1.0 - confidence) / 2.0
    lo = int(stats.binom.ppf(a, n, q))
    hi = int(stats.binom.ppf(1.0 - a, n, q)) + 1
    return float(x[max(lo - 1, 0)]), float(x[min(hi - 1, n - 1)])


def mean_interval(values, confidence: float = 0.95, *, resamples=2000,
                  seed=16):
    """Bootstrap percentile interval of the mean."""
    x = np.asarray(values, float)
    if x.size == 0:
        return math.nan, math.nan, math.nan
    rng = np.random.default_rng(seed)
    means = rng.choice(x, size=(resamples, x.size)).mean(axis=1)
    a = (1.0 - confidence) / 2.0
    return float(x.mean()), float(np.quantile(means, a)), \
        float(np.quantile(means, 1.0 - a))


def _pct(r: dict) -> str:
    return (f"{r['successes']}/{r['trials']} = {100 * r['rate']:.1f} % "
            f"({100 * r['ci_low']:.1f}-{100 * r['ci_high']:.1f})")


def campaign_row(folder: pathlib.Path) -> dict | None:
    """The table's numbers of one campaign output folder (None: absent)."""
    summ = folder / "summary.json"
    if not summ.is_file():
        return None
    s = json.loads(summ.read_text())
    speeds = []
    with open(folder / "samples.csv", newline="") as f:
        for row in csv.DictReader(f):
            v = float(row["touchdown_speed"] or "nan")
            if math.isfinite(v):
                speeds.append(v)
    m, mlo, mhi = mean_interval(speeds)
    p95 = float(np.percentile(speeds, 95)) if speeds else math.nan
    qlo, qhi = quantile_interval(speeds, 0.95)
    e = s["landing_error"]
    return dict(n=s["samples"], inside=_pct(s["inside_zone"]),
                crashes=_pct(s["crashes"]),
                error=f"{e['p50']:.3f} / {e['p95']:.3f} / {e['max']:.3f}"
                if e["count"] else "-",
                speed_mean=f"{m:.3f} ({mlo:.3f}-{mhi:.3f})",
                speed_p95=f"{p95:.3f} ({qlo:.3f}-{qhi:.3f})",
                speed_max=f"{max(speeds):.3f}" if speeds else "-",
                raw=s, speeds=speeds)


def trial_table(directory: pathlib.Path) -> tuple[str, dict]:
    """(Markdown table, rows by folder) of the campaigns found."""
    directory = pathlib.Path(directory)
    lines = ["| campaign | landing controller | n | inside the zone of reach "
             "(CP 95 %) | crashes (CP 95 %) | landing error P50 / P95 / max "
             "[m] | touchdown speed mean (95 %) [m/s] | P95 (95 %) [m/s] | "
             "max [m/s] |", "|---|---|---|---|---|---|---|---|---|"]
    rows = {}
    for folder, label, ctrl in CAMPAIGNS:
        r = campaign_row(directory / folder)
        if r is None:
            lines.append(f"| {label} | `{ctrl}` | not run | - | - | - | - | "
                         f"- | - |")
            continue
        rows[folder] = r
        lines.append(f"| {label} | `{ctrl}` | {r['n']} | {r['inside']} | "
                     f"{r['crashes']} | {r['error']} | {r['speed_mean']} | "
                     f"{r['speed_p95']} | {r['speed_max']} |")
    return "\n".join(lines), rows


def trial_section(directory: pathlib.Path) -> tuple[str, str]:
    """(heading, Markdown) for the reproduce report."""
    table, rows = trial_table(directory)
    text = (f"Read from `{directory}` (the commands are in "
            "drake_quad/reproduce/trial.py). Thesis wind (Eq 3.26, Section "
            "6.4.2) and sigma_z = 0.14 m (Table 6.1), the same seeds for "
            "both controllers.\n\n" + table)
    return "The thesis's controllers on trial", text
