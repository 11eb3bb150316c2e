"""The manual's results pages, generated from the outputs of the commands
(``make results``; nothing on these pages is typed by hand).

    python docs/make_results.py --outputs out --pages docs/results

Reads, under ``--outputs``:

- ``campaigns/<name>/summary.json`` (+ ``config.json``): every Monte Carlo
  campaign (reliability; the four trial folders give the thesis's
  controllers on trial, :mod:`drake_quad.reproduce.trial`);
- ``vision_campaign/vision_campaign.json`` and ``table.md`` (detection);
- ``bench/bench.json`` (speed);
- ``reproduce/report.md`` (claims and verdicts).

A page whose outputs are missing says which command makes them.
"""

from __future__ import annotations

import argparse
import datetime
import json
import pathlib
import sys

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# The campaigns the reliability page asks for: (folder, command).
CAMPAIGNS = (
    ("mc_landing_thesis_conditions_imu_aided", "drake-quad montecarlo mc_landing_thesis_conditions_imu_aided"),
    ("mc_landing_dryden_light_imu_aided", "drake-quad montecarlo mc_landing_dryden_light_imu_aided"),
    ("mc_mission_thesis_conditions_imu_aided", "drake-quad montecarlo mc_mission_thesis_conditions_imu_aided"),
    ("mc_mission_thesis_wind_imu_aided", "drake-quad montecarlo mc_mission_thesis_wind_imu_aided"),
    ("mc_mission_dryden_light_imu_aided", "drake-quad montecarlo mc_mission_dryden_light_imu_aided"),
    ("mc_mission_default_dryden_light_imu_aided", "drake-quad montecarlo mc_mission_default_dryden_light_imu_aided"),
    ("mc_mission_faults", "drake-quad montecarlo mc_mission_faults"),
    ("mc_mission_forest_dryden_light_imu_aided", "drake-quad montecarlo mc_mission_forest_dryden_light_imu_aided"),
)
# The landing-precision target of a campaign (touchdown error P95 and max
# [m]): the default mission under light Dryden lands with room to spare in
# the 0.12 m zone of reach.
PRECISION_TARGETS = {"mc_mission_default_dryden_light_imu_aided": (0.06, 0.09)}
# The reliability target of the whole missions under light Dryden: at least
# 1000 missions, at least 99.5 % of them inside the zone of reach with the
# rate's lower Clopper-Pearson 95 % bound at least 99 %, and no crash.
RELIABILITY_TARGET = {"samples": 1000, "rate": 0.995, "ci_low": 0.99}
RELIABILITY_TARGETS = ("mc_mission_dryden_light_imu_aided",
                       "mc_mission_default_dryden_light_imu_aided")
PAGES = (("reliability", "Reliability"), ("detection", "Detection"),
         ("speed", "Speed"), ("transit", "Transit legs and the online planner"),
         ("trial", "The thesis's controllers on trial"),
         ("claims", "Claims and verdicts"))


def _stamp(path: pathlib.Path, outputs: pathlib.Path) -> str:
    when = datetime.datetime.fromtimestamp(path.stat().st_mtime,
                                           datetime.timezone.utc)
    return (f"`{path.relative_to(outputs)}` of {when:%Y-%m-%d %H:%M} UTC")


def _missing(commands) -> list[str]:
    lines = ["Not measured yet: these outputs are missing. Make them with",
             "", "```sh"]
    lines += list(commands) + ["make results", "```", ""]
    return lines


def _pct(r) -> str:
    return (f"{r['successes']}/{r['trials']} = {100 * r['rate']:.1f} % "
            f"({100 * r['ci_low']:.1f}-{100 * r['ci_high']:.1f})")


def _dist(d, fmt="{:.3f}") -> str:
    if not d or not d.get("count"):
        return "-"
    return " / ".join(fmt.format(d[k]) for k in ("p50", "p95", "max"))


def reliability(outputs: pathlib.Path) -> list[str]:
    base = outputs / "campaigns"
    found = sorted(base.glob("*/summary.json")) if base.is_dir() else []
    lines = ["Seeded Monte Carlo campaigns (`drake-quad montecarlo`): every "
             "sample's seed is in its `samples.csv`, `--replay SEED` repeats "
             "it. Rates carry their Clopper-Pearson 95 % interval.", ""]
    if found:
        lines += ["| campaign | kind | n | base seed | success (95 %) | "
                  "inside the zone of reach (95 %) | crashes | landing error "
                  "P50 / P95 / max [m] | touchdown speed P50 / P95 / max "
                  "[m/s] | release error P50 / P95 / max [m] | from |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        for f in found:
            s = json.loads(f.read_text())
            lines.append(
                f"| `{f.parent.name}`: {s.get('description', '')} | "
                f"{s.get('kind')} | {_n(s)} | {s.get('base_seed')} "
                f"| {_pct(s['success'])} | {_pct(s['inside_zone'])} | "
                f"{s['crashes']['successes']} | {_dist(s['landing_error'])} | "
                f"{_dist(s['touchdown_speed'])} | "
                f"{_dist(s.get('release_error'))} | {_stamp(f, outputs)} |")
            for fault in s.get("faults", []):
                lines.append(
                    f"| &nbsp;&nbsp;fault `{fault['fault']}` | | | | expected "
                    f"{fault['expected']}, got {fault['final_mode']}: "
                    f"{'ok' if fault['ok'] else 'FAILED'} | | | | | | |")
        lines.append("")
        lines += _targets(found)
        lines += _phases(found)
    have = {f.parent.name for f in found}
    absent = [cmd + f" --out {outputs}/campaigns/{name}"
              for name, cmd in CAMPAIGNS if name not in have]
    if absent:
        lines += _missing(absent)
    return lines


def _n(summary) -> str:
    """The sample count, and the planned one of a campaign still partial
    (its journal lacks samples: resumable with ``--resume``)."""
    j = summary.get("journal") or {}
    if j and not j.get("complete", True):
        return f"{summary['samples']} (partial: of {j['planned']} planned)"
    return str(summary.get("samples"))


def _targets(found) -> list[str]:
    """The light-Dryden whole-mission campaigns against the reliability
    target, each clause with its verdict."""
    t = RELIABILITY_TARGET
    rows = []
    for f in found:
        if f.parent.name not in RELIABILITY_TARGETS:
            continue
        s = json.loads(f.read_text())
        z, crashes = s["inside_zone"], s["crashes"]["successes"]
        checks = [(f"n >= {t['samples']}", s["samples"] >= t["samples"]),
                  (f"inside >= {100 * t['rate']:g} %", z["rate"] >= t["rate"]),
                  (f"lower bound >= {100 * t['ci_low']:g} %",
                   z["ci_low"] >= t["ci_low"]),
                  ("0 crashes", crashes == 0)]
        verdict = "; ".join(f"{c}: {'met' if ok else 'not met'}"
                            for c, ok in checks)
        rows.append(f"| `{f.parent.name}` | {_n(s)} | {_pct(z)} | {crashes} "
                    f"| {verdict} |")
    if not rows:
        return []
    return (["The reliability target of the whole missions under light "
             "Dryden:", "",
             "| campaign | n | inside the zone of reach (95 %) | crashes | "
             "target |", "|---|---|---|---|---|"] + rows + [""])


def _phases(found) -> list[str]:
    """Mission campaigns: the landing error at the end of ALIGN, 1 m up and
    at touchdown, with the precision target's verdict where one is set."""
    rows = []
    for f in found:
        s = json.loads(f.read_text())
        by = s.get("landing_error_by_phase") or {}
        if not any(d.get("count") for d in by.values()):
            continue
        le = s["landing_error"]
        target = PRECISION_TARGETS.get(f.parent.name)
        verdict = "-" if target is None else "; ".join(
            f"{name} <= {limit:g}: " + ("met" if le[key] <= limit else "not met")
            for name, key, limit in (("P95", "p95", target[0]), ("max", "max", target[1])))
        rows.append(f"| `{f.parent.name}` | {_n(s)} | "
                    f"{_dist(by.get('align_end'))} | {_dist(by.get('at_1m'))} "
                    f"| {_dist(le)} | {verdict} |")
    if not rows:
        return []
    return ["Where the landing error is spent (mission kinds): the "
            "horizontal distance from the capsule's cap at the end of ALIGN, 1 m "
            "up in the descent and at touchdown (`mission.json`: "
            "`landing_error_by_phase`).", "",
            "| campaign | n | end of ALIGN P50 / P95 / max [m] | at 1 m "
            "[m] | touchdown [m] | target |", "|---|---|---|---|---|---|",
            *rows, ""]


def detection(outputs: pathlib.Path) -> list[str]:
    f = outputs / "vision_campaign" / "vision_campaign.json"
    lines = ["Cap detection over random realistic field scenes "
             "(`drake-quad vision-campaign`): real `RgbdSensor` + VTK renders "
             "with textures, clutter, blue decoys, shadows, exposure, noise, "
             "motion blur and lens distortion; rates with Clopper-Pearson "
             "95 % intervals.", ""]
    if not f.is_file():
        return lines + _missing(
            [f"drake-quad vision-campaign --out {outputs}/vision_campaign"])
    data = json.loads(f.read_text())
    cfg = data["config"]
    lines += [f"From {_stamp(f, outputs)}: {cfg['frames_per_altitude']} "
              f"frames per altitude over {cfg['scenes']} fields, seed "
              f"{cfg['seed']}, {100 * cfg['absent_fraction']:.0f} % of the "
              "frames without the capsule in view.", ""]
    table = f.parent / "table.md"
    if table.is_file():
        lines += table.read_text().strip().splitlines() + [""]
    t = data.get("targets", {})
    if t:
        lines += [f"Targets: detection >= {100 * t['detection_rate_min']:.0f} "
                  f"% at {t['detection_max_altitude']:g} m and below with no "
                  f"false positive; ground error P95 <= "
                  f"{1e3 * t['ground_error_p95_max']:.0f} mm at "
                  f"{t['ground_error_altitude']:g} m.", ""]
    return lines


def transit(outputs: pathlib.Path) -> list[str]:
    f = outputs / "transit_comparison" / "transit_comparison.md"
    lines = ["The forest mission (`mission_forest`: deploy and retrieve "
             "through a seeded random forest with a pop-up trunk) flown three "
             "ways on the same seed by `drake-quad mission mission_forest "
             "--transit-comparison`: the online receding-horizon planner, the "
             "legs optimised before the flight (TV-LQR, re-planned when "
             "pushed off), and straight set-point legs. The forest campaign's "
             "figures are on the reliability page.", ""]
    if not f.is_file():
        return lines + _missing(
            [f"drake-quad mission mission_forest --transit-comparison --out "
             f"{outputs}/transit_comparison"])
    lines += [f"From {_stamp(f, outputs)}:", ""]
    return lines + f.read_text().strip().splitlines() + [""]


def speed(outputs: pathlib.Path) -> list[str]:
    f = outputs / "bench" / "bench.json"
    lines = ["Every speed figure, measured in one run of `drake-quad bench` "
             "(ratios are taken between two things measured in the same "
             "run: the machines are shared and noisy).", ""]
    if not f.is_file():
        return lines + _missing([f"drake-quad bench --out {outputs}/bench"])
    data = json.loads(f.read_text())
    m = data.get("machine", {})
    lines += [f"From {_stamp(f, outputs)}"
              + (" (**a quick smoke run, not a measurement**)"
                 if data.get("quick") else "")
              + f"; Python {m.get('python')}, {m.get('platform')}; "
              f"{data.get('wall_time_s', 0):.0f} s wall.", "",
              "| provider | benchmark | value | unit | target | note |",
              "|---|---|---|---|---|---|"]
    for r in data.get("rows", []):
        v = r.get("value")
        v = f"{v:.4g}" if isinstance(v, (int, float)) else str(v)
        lines.append(f"| {r.get('provider', '')} | {_cell(r['name'])} | {v} "
                     f"| {_cell(r.get('unit', ''))} | "
                     f"{_cell(r.get('target') or '')} | "
                     f"{_cell(r.get('note') or '')} |")
    for e in data.get("errors", []):
        lines.append(f"| {e['provider']} | FAILED: {_cell(e['error'])} | | | "
                     "| |")
    return lines + [""]


def trial(outputs: pathlib.Path) -> list[str]:
    from drake_quad.reproduce.trial import CAMPAIGNS as TRIAL, trial_table
    base = outputs / "campaigns"
    lines = ["The thesis's own landing design (`landing_controller: "
             "thesis`: Table 6.3 on roll/pitch/yaw, Table 6.4's "
             "noise-modified altitude ESO with b0 = G, as printed) beside the "
             "default `imu_aided`, on the same seeds, under the thesis's own "
             "conditions (wind of Eq 3.26 with Section 6.4.2's numbers, "
             "sigma_z = 0.14 m of Table 6.1).", ""]
    names = {"thesis_landing": "mc_landing_thesis_conditions_thesis_controller",
             "imu_landing": "mc_landing_thesis_conditions_imu_aided",
             "thesis_mission": "mc_mission_thesis_conditions_thesis_controller",
             "imu_mission": "mc_mission_thesis_conditions_imu_aided"}
    absent = [f"drake-quad montecarlo {names[d]} --out {base}/{d}"
              for d, _, _ in TRIAL if not (base / d / "samples.csv").is_file()]
    if len(absent) < len(TRIAL):
        table, _ = trial_table(base)
        lines += table.strip().splitlines() + [""]
    if absent:
        lines += _missing(absent)
    return lines


def claims(outputs: pathlib.Path) -> list[str]:
    f = outputs / "reproduce" / "report.md"
    lines = ["Every claim of Sections 6.2-6.5 and Chapter 7 checked by a "
             "number (`drake-quad reproduce`): what was measured, the "
             "threshold and the verdict. The report beside it "
             "(`report.html`) pairs all 107 figures of Chapters 4-6 with "
             "their captions.", ""]
    if not f.is_file():
        return lines + _missing(
            [f"drake-quad reproduce --campaigns {outputs}/campaigns "
             f"--out {outputs}/reproduce"])
    text = f.read_text().splitlines()
    start = next((i for i, x in enumerate(text)
                  if x.startswith("## Claims")), None)
    if start is None:
        return lines + [f"`{f}` holds no claims section.", ""]
    end = next((i for i in range(start + 1, len(text))
                if text[i].startswith("## ")), len(text))
    lines += [f"From {_stamp(f, outputs)}.", ""]
    return lines + text[start + 1:end] + [""]


def _cell(text) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def write_pages(outputs: pathlib.Path, pages: pathlib.Path) -> list:
    import drake_quad
    pages.mkdir(parents=True, exist_ok=True)
    makers = {"reliability": reliability, "detection": detection,
              "speed": speed, "transit": transit, "trial": trial,
              "claims": claims}
    written = []
    for name, title in PAGES:
        body = makers[name](outputs)
        text = "\n".join([f"# {title}", "",
                          f"*Generated by `make results` (drake_quad "
                          f"{drake_quad.__version__}) from `{outputs}`.*",
                          ""] + body).rstrip() + "\n"
        (pages / f"{name}.md").write_text(text)
        written.append(pages / f"{name}.md")
    index = ["# Results", "",
             "Generated from the outputs of the commands by `make results` "
             "(`docs/make_results.py`); a page whose outputs are missing "
             "names the command that makes them. To refresh every page:", "",
             "```sh"]
    index += [f"{cmd} --out out/campaigns/{n}" for n, cmd in CAMPAIGNS]
    index += ["drake-quad montecarlo mc_landing_thesis_conditions_thesis_controller --out "
              "out/campaigns/thesis_landing",
              "drake-quad montecarlo mc_landing_thesis_conditions_imu_aided --out "
              "out/campaigns/imu_landing",
              "drake-quad montecarlo mc_mission_thesis_conditions_thesis_controller --out "
              "out/campaigns/thesis_mission",
              "drake-quad montecarlo mc_mission_thesis_conditions_imu_aided --out "
              "out/campaigns/imu_mission",
              "drake-quad vision-campaign --out out/vision_campaign",
              "drake-quad mission mission_forest --transit-comparison --out "
              "out/transit_comparison",
              "drake-quad bench --out out/bench",
              "drake-quad reproduce --campaigns out/campaigns --out "
              "out/reproduce",
              "make results", "```", "", "```{toctree}", ":maxdepth: 1", ""]
    index += [n for n, _ in PAGES] + ["```", ""]
    (pages / "index.md").write_text("\n".join(index))
    return written


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--outputs", default="out",
                   help="folder of the commands' outputs (default: out)")
    p.add_argument("--pages", default=str(ROOT / "docs" / "results"),
                   help="folder of the pages (default: docs/results)")
    args = p.parse_args(argv)
    for f in write_pages(pathlib.Path(args.outputs), pathlib.Path(args.pages)):
        print(f"wrote {f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
