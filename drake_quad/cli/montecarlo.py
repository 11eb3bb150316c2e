"""``drake-quad montecarlo SCENARIO --n N --out DIR``: a seeded Monte Carlo
robustness campaign.

The scenario is validated before anything is created; samples run in
worker processes (``--workers``; Dask with ``--scheduler ADDRESS`` or
``--scheduler local``); DIR receives ``samples.csv`` (one row per sample,
with its seed), ``summary.json`` / ``summary.md`` (success rate with its
Clopper-Pearson 95 % interval, landing error P50/P95/max against the zone of
reach, touchdown speed, failure reasons), ``histograms.png`` and
``landing_scatter.png``, and for mission kinds ``failed/*.yaml``: the mission
scenario of every non-success row (``drake-quad mission --scenario FILE``
replays it); written to a temporary folder and renamed at the end.
``--replay SEED`` (or ``--replay-index I``) re-runs one sample exactly, in
this process, and writes ``replay.json``.

Landing and mission campaigns fly their samples in batches of the file's
``batch_size`` (one batched diagram per batch, campaigns.landing_batch and
campaigns.mission_batch; null: the kind's default), the batches spread
over the workers; a size of 1 or ``--single`` flies each sample alone. A replay always flies the single loop, which gives the batch row of
the same seed (to the tolerance of tests/test_campaigns_landing_batch.py
and tests/test_campaigns_mission_batch.py).
"""

from __future__ import annotations

import dataclasses
import json
import math
import pathlib


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="diagrams/mc_<name>.yaml")
    parser.add_argument("--first-index", type=int, default=0, metavar="I",
                        help="run samples I .. I+n-1 (extends a campaign "
                             "already run for 0 .. I-1; default 0)")
    parser.add_argument("--n", type=int, default=None,
                        help="number of samples (default: the scenario's n)")
    parser.add_argument("--out", default="out/montecarlo",
                        help="output folder (replaced atomically)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes (default: the scenario's)")
    parser.add_argument("--scheduler", default=None,
                        help="Dask scheduler address, or 'local' for a "
                             "LocalCluster (default: process pool)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--replay", type=int, default=None, metavar="SEED",
                       help="re-run the sample with this seed")
    group.add_argument("--replay-index", type=int, default=None,
                       metavar="I", help="re-run sample I of the campaign")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar")
    parser.add_argument("--single", action="store_true",
                        help="landing and mission kinds: fly every sample "
                             "alone (the single loop), as a batch size of 1")


def _jsonable(v):
    if isinstance(v, dict):
        return {k: _jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_jsonable(x) for x in v]
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def run(args) -> int:
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.batching import (
        batch_payloads, batch_rows, batch_size_of, batch_task)
    from drake_quad.campaigns.output import atomic_output_dir
    from drake_quad.campaigns.runner import run_tasks, validate_backend
    from drake_quad.checks.ranges import check_int

    config = mc.load_montecarlo(args.scenario)
    if args.n is not None:
        check_int("--n", args.n, 1, 100000)
        config = dataclasses.replace(config, n=args.n)
    workers = config.workers if args.workers is None else args.workers
    validate_backend(workers, args.scheduler)
    out = pathlib.Path(args.out)

    if args.replay is not None or args.replay_index is not None:
        if args.replay_index is not None:
            check_int("--replay-index", args.replay_index, 0, 10**6)
            seed = mc.sample_seed(config.seed, args.replay_index)
        else:
            check_int("--replay", args.replay, 0, 2**32 - 1)
            seed = args.replay
        if config.kind == "faults":
            names = mc.fault_names(config)
            if args.replay_index is None or args.replay_index >= len(names):
                raise ValueError(f"kind 'faults': use --replay-index in "
                                 f"[0, {len(names) - 1}] ({names})")
            row = mc.run_fault(config, names[args.replay_index])
        else:
            row = mc.run_sample(config, mc.draw_sample(config, seed))
        row["index"] = args.replay_index
        with atomic_output_dir(out) as tmp:
            (tmp / "replay.json").write_text(
                json.dumps(_jsonable(row), indent=2))
        print(f"[montecarlo] replay seed {seed}: {row['outcome']} "
              f"{row['failure_reason']} landing error "
              f"{row['landing_error']:.4f} m -> {out / 'replay.json'}")
        return 0

    check_int("--first-index", args.first_index, 0, 10**6)
    payloads = mc.campaign_payloads(config, start=args.first_index)
    batched = batch_size_of(config) is not None and not args.single
    if batched:
        batches = batch_payloads(config, payloads, workers=workers)
        rows = batch_rows(batches, run_tasks(
            batch_task, batches, workers=workers,
            scheduler=args.scheduler, progress=not args.no_progress,
            desc="montecarlo batches"))
    else:
        rows = run_tasks(mc.sample_task, payloads, workers=workers,
                         scheduler=args.scheduler,
                         progress=not args.no_progress, desc="montecarlo")
    for p, r in zip(payloads, rows):
        r.setdefault("seed", p["seed"])
        if r.get("failure") and not r.get("outcome"):
            r["outcome"], r["failure_reason"] = "error", r["failure"]
    summary = mc.summarize(config, rows)
    summary["backend"] = {"workers": workers, "scheduler": args.scheduler,
                          "batch_size": batch_size_of(config) if batched
                          else 1}
    with atomic_output_dir(out) as tmp:
        summary["failed_scenarios"] = mc.write_failed_scenarios(
            config, rows, tmp)
        mc.write_rows_csv(rows, tmp / "samples.csv")
        (tmp / "summary.json").write_text(
            json.dumps(_jsonable(summary), indent=2))
        (tmp / "summary.md").write_text(mc.summary_markdown(summary))
        (tmp / "config.json").write_text(json.dumps(
            mc.config_to_dict(config), indent=2))
        mc.plot_campaign(config, rows, tmp)
    s = summary["success"]
    for f in summary.get("faults", []):
        print(f"[montecarlo] fault {f['fault']}: expected {f['expected']}, "
              f"got {f['final_mode']} -> {'OK' if f['ok'] else 'FAIL'}")
    print(f"[montecarlo] {s['successes']}/{s['trials']} success "
          f"({100 * s['rate']:.1f} %, 95 % CI {100 * s['ci_low']:.1f}-"
          f"{100 * s['ci_high']:.1f} %), outcomes {summary['outcomes']} "
          f"-> {out}")
    if config.kind == "faults":
        return 0 if all(f["ok"] for f in summary["faults"]) else 1
    return 0
