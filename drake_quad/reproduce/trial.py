"""The thesis's controllers on trial: the campaign table of the reproduce
report, read from the ``drake-quad montecarlo`` outputs of the campaigns of
:data:`~drake_quad.reproduce.trial_store.CAMPAIGNS`.

Four campaigns under the thesis's own conditions (wind of Eq 3.26 with
Section 6.4.2's numbers, sigma_z = 0.14 m of Table 6.1), each the same
seeds for both landing controllers::

    drake-quad montecarlo diagrams/mc_landing_thesis_conditions_thesis_controller.yaml --out DIR/thesis_landing
    drake-quad montecarlo diagrams/mc_landing_thesis_conditions_imu_aided.yaml --out DIR/imu_landing
    drake-quad montecarlo diagrams/mc_mission_thesis_conditions_thesis_controller.yaml --out DIR/thesis_mission
    drake-quad montecarlo diagrams/mc_mission_thesis_conditions_imu_aided.yaml --out DIR/imu_mission

The report reads each campaign from ``--campaigns DIR`` when DIR holds it
(a refresh) and else from the results committed with the package
(:mod:`~drake_quad.reproduce.trial_store`), naming the source, the command
and the versions that made it.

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

from drake_quad.reproduce import trial_store as ts

CAMPAIGNS = tuple(c[:3] for c in ts.CAMPAIGNS)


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
                p95=p95, raw=s, speeds=speeds)


def find_campaign(folder: str, directory: pathlib.Path | None,
                  store: pathlib.Path = ts.STORE):
    """(row, source text, provenance) of one campaign: from ``directory``
    if it holds it, else the committed store; (None, why, None) if
    neither."""
    if directory is not None:
        r = campaign_row(pathlib.Path(directory) / folder)
        if r is not None:
            return r, f"`{pathlib.Path(directory) / folder}` (refreshed)", \
                ts.provenance(pathlib.Path(directory) / folder)
    r = campaign_row(store / folder)
    if r is None:
        return None, f"not run: `{ts.command(folder)}`", None
    prov = ts.provenance(store / folder)
    stale = " (STALE: the campaign file changed since)" if ts.is_stale(
        folder, prov) else ""
    return r, f"committed results{stale}", prov


def trial_table(directory: pathlib.Path | None, *,
                store: pathlib.Path = ts.STORE) -> tuple[str, dict]:
    """(Markdown table, rows by folder) of the campaigns found."""
    lines = ["| campaign | landing controller | n | inside the zone of reach "
             "(CP 95 %) | crashes (CP 95 %) | landing error P50 / P95 / max "
             "[m] | touchdown speed mean (95 %) [m/s] | P95 (95 %) [m/s] | "
             "max [m/s] | source |", "|---|---|---|---|---|---|---|---|---|"
             "---|"]
    rows = {}
    for folder, label, ctrl in CAMPAIGNS:
        r, source, prov = find_campaign(folder, directory, store)
        if r is None:
            lines.append(f"| {label} | `{ctrl}` | not run | - | - | - | - | "
                         f"- | - | {source} |")
            continue
        r = dict(r, source=source, provenance=prov)
        rows[folder] = r
        lines.append(f"| {label} | `{ctrl}` | {r['n']} | {r['inside']} | "
                     f"{r['crashes']} | {r['error']} | {r['speed_mean']} | "
                     f"{r['speed_p95']} | {r['speed_max']} | {source} |")
    return "\n".join(lines), rows


def _provenance_lines(rows: dict) -> list[str]:
    out = []
    for folder, r in rows.items():
        p = r.get("provenance")
        if not p:
            continue
        v = ", ".join(f"{k} {x}" for k, x in p["versions"].items() if x)
        wall = p.get("wall_time_s")
        out.append(f"- {folder}: `{p['command']}` ({v}"
                   + (f"; {wall:.0f} s wall" if wall else "") + ")")
    return out


def trial_section(directory: pathlib.Path | None) -> tuple[str, str]:
    """(heading, Markdown) for the reproduce report."""
    table, rows = trial_table(directory)
    text = ("Thesis wind (Eq 3.26, Section 6.4.2) and sigma_z = 0.14 m "
            "(Table 6.1), the same seeds for both controllers. Each "
            "campaign is read from `--campaigns DIR` when DIR holds it, "
            "else from the results committed with the package "
            "(`drake_quad/reproduce/trial_results/`; refresh with `python "
            "-m drake_quad.reproduce.trial_store <campaign>`).\n\n" + table)
    prov = _provenance_lines(rows)
    if prov:
        text += "\n\nMade by:\n" + "\n".join(prov)
    return "The thesis's controllers on trial", text
