"""``drake-quad montecarlo SCENARIO``: a seeded Monte Carlo campaign.

The scenario is validated before anything is created; samples run in
worker processes (``--workers``; Dask with ``--scheduler ADDRESS`` or
``--scheduler local``); DIR receives ``samples.csv`` (one row per sample,
with its seed), ``summary.json`` / ``summary.md`` (success rate with its
Clopper-Pearson 95 % interval, landing error P50/P95/max against the zone of
reach, touchdown speed, failure reasons), ``histograms.png`` and
``landing_scatter.png``, and for mission kinds ``failed/*.yaml``: the mission
scenario of every non-success row (``drake-quad mission FILE`` replays it).
Every finished sample is first appended to DIR/journal.jsonl
(campaigns.journal); the other files are built from the journal at the
end, or at any moment with ``--summarise DIR`` (a partial summary of an
unfinished campaign). ``--resume`` flies only the samples the journal
lacks; SIGINT or SIGTERM stops the campaign with the journal whole, the
partial summary written and the command that resumes it printed.
``--replay SEED`` (or ``--replay-index I``) re-runs one sample exactly, in
this process, and writes ``replay.json``.

Example: ``drake-quad montecarlo mc_mission_dryden_light_imu_aided
--out out/mission_dryden``, stopped with Ctrl-C, then the same with
``--resume``; ``--resume --n 1000`` extends it to 1000 samples.

Landing and mission campaigns fly their samples in batches of the file's
``batch_size`` (one batched diagram per batch, campaigns.landing_loop at
width n and mission.fly; null: the kind's default), the batches spread
over the workers; a size of 1 or ``--single`` flies each sample alone. A replay always flies the single loop, which gives the batch row of
the same seed (to the tolerance of tests/test_campaigns_landing_batch.py
and tests/test_campaigns_mission_batch.py).
"""

from __future__ import annotations

import dataclasses
import json
import pathlib
import sys

from drake_quad.cli.grammar import add_out, add_scenario, flag_errors

EXAMPLES = """
drake-quad montecarlo mc_landing_thesis_conditions_imu_aided --out out/mc_landing_thesis_conditions_imu_aided
drake-quad montecarlo mc_mission_dryden_light_imu_aided --n 40 --workers 2 --out out/mc_missions
drake-quad montecarlo mc_mission_dryden_light_imu_aided --first-index 40 --n 40 --out out/mc_more
drake-quad montecarlo mc_landing_dryden_light_imu_aided --replay-index 3 --out out/replay
drake-quad montecarlo mc_mission_faults --out out/mc_mission_faults
"""


def add_arguments(parser) -> None:
    add_scenario(parser, "montecarlo",
                 optional_text="left out with --summarise DIR")
    parser.add_argument("--first-index", type=int, default=0, metavar="I",
                        help="run samples I .. I+n-1 (extends a campaign "
                             "already run for 0 .. I-1; default 0)")
    parser.add_argument("--n", type=int, default=None,
                        help="number of samples (default: the scenario's n)")
    add_out(parser, "out/montecarlo",
            note="its journal.jsonl gets every finished sample, the other "
                 "files are built from it")
    parser.add_argument("--resume", action="store_true",
                        help="continue the campaign whose journal is in "
                             "--out: fly only the samples it lacks (refused "
                             "if the campaign file or the code differs); "
                             "with --n, extend it to n samples. Example: "
                             "drake-quad montecarlo FILE --out DIR --resume")
    parser.add_argument("--summarise", default=None, metavar="DIR",
                        help="build samples.csv, summary.json/md, plots "
                             "and failed/ of DIR from its journal (a "
                             "partial summary of a campaign not finished "
                             "or still running) and exit (default: none). "
                             "Example: drake-quad montecarlo --summarise DIR")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes, 0 = in this process "
                             "(default: the scenario's workers)")
    parser.add_argument("--scheduler", default=None,
                        help="Dask scheduler address, or 'local' for a "
                             "LocalCluster (default: process pool)")
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--replay", type=int, default=None, metavar="SEED",
                       help="re-run the sample with this seed (default: "
                            "run the campaign)")
    group.add_argument("--replay-index", type=int, default=None,
                       metavar="I", help="re-run sample I of the campaign "
                                         "(default: run the campaign)")
    parser.add_argument("--no-progress", action="store_true",
                        help="no progress bar")
    parser.add_argument("--single", action="store_true",
                        help="landing and mission kinds: fly every sample "
                             "alone (the single loop), as a batch size of 1")


def run(args) -> int:
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.campaign import (
        CampaignStopped, jsonable, run_campaign, stop_on_signals,
        write_outputs)
    from drake_quad.campaigns.output import atomic_output_dir
    from drake_quad.campaigns.runner import validate_backend
    from drake_quad.checks.ranges import check_int

    if args.summarise is not None:
        if args.scenario is not None or args.resume:
            raise ValueError("--summarise DIR reads the campaign from DIR's "
                             "journal: give no campaign file and no --resume")
        summary = write_outputs(args.summarise)
        _report(summary, args.summarise)
        return 0
    if args.scenario is None:
        raise ValueError("SCENARIO (a Monte Carlo file or the name of a "
                         "shipped one) or --summarise DIR is required")
    from drake_quad.cli.kinds import check_kind
    config = mc.load_montecarlo(check_kind(args.scenario, "montecarlo"))
    if args.n is not None:
        check_int("--n", args.n, 1, 100000)
        config = dataclasses.replace(config, n=args.n)
    workers = config.workers if args.workers is None else args.workers
    with flag_errors({"workers": "--workers", "scheduler": "--scheduler"}
                     if args.workers is not None else
                     {"scheduler": "--scheduler"}):
        validate_backend(workers, args.scheduler)
    out = pathlib.Path(args.out)

    if args.replay is not None or args.replay_index is not None:
        if args.resume:
            raise ValueError("--resume continues a campaign; --replay flies "
                             "one sample: give one of them")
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
                json.dumps(jsonable(row), indent=2))
        print(f"[montecarlo] replay seed {seed}: {row['outcome']} "
              f"{row['failure_reason']} landing error "
              f"{row['landing_error']:.4f} m -> {out / 'replay.json'}")
        return 0

    check_int("--first-index", args.first_index, 0, 10**6)
    indices = range(args.first_index, args.first_index + config.n)
    if args.resume and args.n is None and args.first_index == 0:
        indices = None  # what the journal planned
    try:
        with stop_on_signals() as stop:
            summary = run_campaign(
                config, out, workers=workers, scheduler=args.scheduler,
                single=args.single, indices=indices, resume=args.resume,
                source=args.scenario, progress=not args.no_progress,
                stop=stop)
    except CampaignStopped as e:
        print(f"[montecarlo] {e}", file=sys.stderr)
        if e.summary is not None:
            print(f"[montecarlo] partial summary: {out / 'summary.md'}",
                  file=sys.stderr)
        return 128 + e.signum if e.signum else 1
    _report(summary, out)
    if config.kind == "faults":
        return 0 if all(f["ok"] for f in summary["faults"]) else 1
    return 0


def _report(summary: dict, out) -> None:
    if not summary.get("samples"):
        print(f"[montecarlo] no sample in the journal yet -> {out}")
        return
    s = summary["success"]
    for f in summary.get("faults", []):
        print(f"[montecarlo] fault {f['fault']}: expected {f['expected']}, "
              f"got {f['final_mode']} -> {'OK' if f['ok'] else 'FAIL'}")
    j = summary["journal"]
    part = "" if j["complete"] else (
        f" PARTIAL ({j['rows']} of {j['planned']}; resume with "
        f"{j['resume']})")
    print(f"[montecarlo] {s['successes']}/{s['trials']} success "
          f"({100 * s['rate']:.1f} %, 95 % CI {100 * s['ci_low']:.1f}-"
          f"{100 * s['ci_high']:.1f} %), outcomes {summary['outcomes']} "
          f"-> {out}{part}")
