"""``drake-quad vision-campaign``: cap detection measured over random realistic field scenes.

Renders ``--frames`` frames per altitude (real RgbdSensor + RenderEngineVtk renders of
``--scenes`` different fields, drake_quad.vision.campaign) and reports per altitude: the
detection rate (frames with the cap in view where the detector reported the cap), the
false-positive rate per frame (any report that is not the cap, cap in view or not), both
with Clopper-Pearson 95 % intervals, and P50/P95 of the centroid error [px] and of the
ground-position error [m] (projection plane at the cap's true height, and at the height
the burial model expects from the impact energy). Writes ``vision_campaign.json``,
``table.md``, ``detection.png`` (rates and errors against altitude),
``altitudes.png`` (one panel per altitude: the ground-error distribution) and
``examples.png`` (scene 0's first degraded frame with the cap per altitude). Every frame
also shows two plates of the cap's blue that differ from it in shape only (rectangles, a
square, strips, rings, half-discs; drake_quad.vision.shape_decoys); the table counts, per
plate, the frames it was in view and the false reports on it. Targets: detection >= 99 %
at 5 m and below with no false positive; ground error P95 <= 5 mm at 2 m (the cap's height
known).
"""

from __future__ import annotations

import argparse
import json
import pathlib

from drake_quad.cli.grammar import add_out, flag_errors

EXAMPLES = """
drake-quad vision-campaign --out out/vision_campaign
drake-quad vision-campaign --quick
drake-quad vision-campaign --altitudes 1,2,5 --frames 50 --scenes 4 --seed 3
"""

TARGETS = {"detection_rate_min": 0.99, "detection_max_altitude": 5.0,
           "ground_error_p95_max": 0.005, "ground_error_altitude": 2.0}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out(parser, "out/vision_campaign")
    parser.add_argument("--frames", type=int, default=200,
                        help="frames per altitude (default: 200, i.e. 1000 at 0.5-5 m)")
    parser.add_argument("--scenes", type=int, default=10,
                        help="distinct random fields (default: 10)")
    parser.add_argument("--altitudes", type=str, default="0.5,1,2,3,5,7.5,10",
                        help="comma-separated body heights [m] (default: 0.5,1,2,3,5,7.5,10)")
    parser.add_argument("--seed", type=int, default=0, help="campaign seed (default: 0)")
    parser.add_argument("--shape-decoys", type=int, default=2,
                        help="shape decoys in view per frame (default: 2; 0: none)")
    parser.add_argument("--workers", type=int, default=2, help="processes (default: 2)")
    parser.add_argument("--quick", action="store_true",
                        help="a smoke run: 4 frames at 2 and 5 m, 2 scenes, 1 worker")


def _config(args):
    from drake_quad.vision.campaign import VisionCampaignConfig

    if args.quick:
        return VisionCampaignConfig(altitudes=(2.0, 5.0), frames_per_altitude=4, scenes=2,
                                    seed=args.seed, shape_decoys_per_frame=args.shape_decoys)
    try:
        alts = tuple(float(a) for a in args.altitudes.split(",") if a.strip())
    except ValueError:
        raise ValueError(f"--altitudes = {args.altitudes!r}; must be "
                         "comma-separated numbers in metres") from None
    with flag_errors({"vision_campaign.altitudes": "--altitudes",
                      "vision_campaign.frames_per_altitude": "--frames",
                      "vision_campaign.scenes": "--scenes",
                      "vision_campaign.seed": "--seed",
                      "vision_campaign.shape_decoys_per_frame": "--shape-decoys"}):
        return VisionCampaignConfig(altitudes=alts, frames_per_altitude=args.frames,
                                    scenes=args.scenes, seed=args.seed,
                                    shape_decoys_per_frame=args.shape_decoys)


def _scene_job(job):
    """Runs one scene; scene 0 also keeps its first frame with the cap in view per altitude."""
    from drake_quad.vision.campaign import run_scene

    cfg, scene, cache = job
    examples = {}

    def keep(rec, rgb):
        if scene == 0 and rec["present"] and rec["altitude"] not in examples:
            examples[rec["altitude"]] = rgb  # a new array (the degraded copy)
    return run_scene(cfg, scene, cache_dir=cache, on_frame=keep), examples


def summarise(records, altitudes) -> list[dict]:
    """One row per altitude: rates with Clopper-Pearson intervals and error percentiles."""
    import numpy as np

    from drake_quad.campaigns.statistics import distribution_summary, rate_summary

    rows = []
    for alt in altitudes:
        rs = [r for r in records if r["altitude"] == float(alt)]
        present = [r for r in rs if r["present"]]
        row = {"altitude": float(alt), "frames": len(rs), "cap_in_view": len(present),
               "detection": rate_summary(sum(r["correct"] for r in present), len(present))
               if present else None,
               "false_positive": rate_summary(sum(r["false_positive"] for r in rs), len(rs)),
               "centroid_error_px": distribution_summary(
                   [r["centroid_error_px"] for r in present if r["correct"]]),
               "ground_error": distribution_summary(
                   [r["ground_error"] for r in present if r["correct"]]),
               "ground_error_model": distribution_summary(
                   [r["ground_error_model"] for r in present if r["correct"]]),
               "detect_ms_median": float(1e3 * np.median([r["detect_s"] for r in rs])),
               "expected_diameter_px": float(np.median([r["expected_diameter_px"] for r in rs]))}
        rows.append(row)
    return rows


def decoy_rows(records, max_alt) -> list[dict]:
    """Per shape decoy, over the frames at or below ``max_alt``: frames with it in view and
    false reports on it."""
    from drake_quad.vision.shape_decoys import SHAPE_DECOYS

    rs = [r for r in records if r["altitude"] <= max_alt]
    return [{"decoy": d.name, "area_ratio": d.area_ratio,
             "frames_in_view": sum(d.name in r["decoys"] for r in rs),
             "false_reports": sum(r["taken_decoy"] == d.name for r in rs)}
            for d in SHAPE_DECOYS]


def _pooled(records, max_alt):
    from drake_quad.campaigns.statistics import rate_summary

    rs = [r for r in records if r["altitude"] <= max_alt]
    present = [r for r in rs if r["present"]]
    return {"max_altitude": max_alt,
            "detection": rate_summary(sum(r["correct"] for r in present), max(len(present), 1)),
            "false_positive": rate_summary(sum(r["false_positive"] for r in rs), max(len(rs), 1))}


def table_markdown(rows, pooled, decoys=()) -> str:
    def pct(s):
        return "-" if s is None else (f"{100 * s['rate']:.1f} % [{100 * s['ci_low']:.1f}, "
                                      f"{100 * s['ci_high']:.1f}]")

    def pp(d, scale=1.0, fmt="{:.2f}"):
        if not d["count"]:
            return "-"
        return f"{fmt.format(scale * d['p50'])} / {fmt.format(scale * d['p95'])}"
    lines = ["| altitude [m] | cap [px] | frames (cap in view) | detection [95 % CI] | "
             "false positives / frame [95 % CI] | centroid error P50 / P95 [px] | "
             "ground error P50 / P95 [mm] | same, burial unknown [mm] |",
             "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        fp = r["false_positive"]
        lines.append(
            f"| {r['altitude']:g} | {r['expected_diameter_px']:.1f} | {r['frames']} "
            f"({r['cap_in_view']}) | {pct(r['detection'])} | {fp['successes']}/{fp['trials']} "
            f"[{100 * fp['ci_low']:.2f}, {100 * fp['ci_high']:.2f} %] | "
            f"{pp(r['centroid_error_px'])} | "
            f"{pp(r['ground_error'], 1e3, '{:.1f}')} | "
            f"{pp(r['ground_error_model'], 1e3, '{:.1f}')} |")
    p = pooled
    lines.append(f"| <= {p['max_altitude']:g} pooled | | {p['false_positive']['trials']} "
                 f"({p['detection']['trials']}) | {pct(p['detection'])} | "
                 f"{p['false_positive']['successes']}/{p['false_positive']['trials']} "
                 f"[{100 * p['false_positive']['ci_low']:.2f}, "
                 f"{100 * p['false_positive']['ci_high']:.2f} %] | | | |")
    if decoys:
        lines += ["", f"| shape decoy (<= {p['max_altitude']:g} m) | area / cap's | frames in "
                  "view | false reports |", "|---|---|---|---|"]
        lines += [f"| {d['decoy']} | {d['area_ratio']:g} | {d['frames_in_view']} | "
                  f"{d['false_reports']} |" for d in decoys]
    return "\n".join(lines) + "\n"


def _plots(out, rows, records, examples):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    alts = [r["altitude"] for r in rows]
    fig, ax = plt.subplots(1, 2, figsize=(11, 4))
    det = [r["detection"] for r in rows]
    y = np.array([100 * d["rate"] if d else np.nan for d in det])
    lo = np.array([100 * (d["rate"] - d["ci_low"]) if d else 0 for d in det])
    hi = np.array([100 * (d["ci_high"] - d["rate"]) if d else 0 for d in det])
    ax[0].errorbar(alts, y, yerr=[lo, hi], fmt="o-", capsize=3, label="detection")
    fp = np.array([100 * r["false_positive"]["rate"] for r in rows])
    ax[0].plot(alts, fp, "s--", label="false positives per frame")
    ax[0].axhline(99, color="g", lw=0.8, ls=":", label="target 99 %")
    ax[0].set(xlabel="altitude [m]", ylabel="%", title="detection (Clopper-Pearson 95 %)")
    ax[0].legend(loc="center left")
    for key, mk in (("ground_error", "o-"), ("ground_error_model", "^--")):
        for p, a in (("p50", 0.5), ("p95", 1.0)):
            ax[1].plot(alts, [1e3 * r[key][p] if r[key]["count"] else np.nan for r in rows], mk,
                       alpha=a, label=f"{key.replace('_', ' ')} {p.upper()}")
    ax[1].axhline(1e3 * TARGETS["ground_error_p95_max"], color="g", lw=0.8, ls=":",
                  label="target P95 at 2 m")
    ax[1].set(xlabel="altitude [m]", ylabel="mm", title="ground-position error")
    ax[1].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(out / "detection.png", dpi=110)
    plt.close(fig)
    n = len(rows)
    fig, axs = plt.subplots(1, n, figsize=(2.6 * n, 2.6), squeeze=False)
    for a, r in zip(axs[0], rows):
        e = [1e3 * x["ground_error"] for x in records
             if x["altitude"] == r["altitude"] and x["ground_error"] is not None]
        a.hist(e, bins=20)
        a.set(title=f"{r['altitude']:g} m", xlabel="ground error [mm]")
    fig.tight_layout()
    fig.savefig(out / "altitudes.png", dpi=100)
    plt.close(fig)
    if examples:
        import cv2
        sheet = np.hstack([cv2.resize(im, (256, 256), interpolation=cv2.INTER_AREA)
                           for im in examples])
        cv2.imwrite(str(out / "examples.png"), cv2.cvtColor(sheet, cv2.COLOR_RGB2BGR))


def run(args: argparse.Namespace) -> int:
    import multiprocessing

    cfg = _config(args)  # validates before any work
    if not (1 <= args.workers <= 16):
        raise ValueError(f"--workers = {args.workers!r} is outside [1, 16]")
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    cache = str(out / "field_cache")
    jobs = [(cfg, k, cache) for k in range(cfg.scenes)]
    workers = 1 if args.quick else min(args.workers, cfg.scenes)
    if workers == 1:
        results = [_scene_job(j) for j in jobs]
    else:
        with multiprocessing.get_context("spawn").Pool(workers) as pool:
            results = pool.map(_scene_job, jobs, chunksize=1)
    records = [r for rs, _ in results for r in rs]
    examples = [results[0][1][a] for a in cfg.altitudes if a in results[0][1]]
    rows = summarise(records, cfg.altitudes)
    max_alt = max([a for a in cfg.altitudes if a <= TARGETS["detection_max_altitude"]],
                  default=min(cfg.altitudes))
    pooled = _pooled(records, max_alt)
    decoys = decoy_rows(records, max_alt)
    _plots(out, rows, records, examples)
    table = table_markdown(rows, pooled, decoys)
    (out / "table.md").write_text(table)
    data = {"config": {"altitudes": list(cfg.altitudes), "frames_per_altitude":
                       cfg.frames_per_altitude, "scenes": cfg.scenes, "seed": cfg.seed,
                       "absent_fraction": cfg.absent_fraction,
                       "shape_decoys_per_frame": cfg.shape_decoys_per_frame},
            "targets": TARGETS, "per_altitude": rows, "pooled": pooled,
            "shape_decoys": decoys, "records": records}
    (out / "vision_campaign.json").write_text(json.dumps(data, indent=1))
    print(table, end="")
    for name in ("vision_campaign.json", "table.md", "detection.png", "altitudes.png",
                 "examples.png"):
        print(f"wrote {out / name}")
    return 0
