"""``drake-quad tune SCENARIO --out DIR``: gain tuning by SQP (thesis 4.6).

Validates the scenario before anything is created, runs SLSQP with each
iteration's simulations in parallel workers, prints one progress line per
iteration, and writes ``result.json``, ``convergence.png`` and
``responses.png`` (before/after/table responses with the bounds) into DIR
atomically.
"""

from __future__ import annotations

import json
import pathlib
import sys


def add_arguments(parser) -> None:
    parser.add_argument("scenario", help="diagrams/tune_<name>.yaml")
    parser.add_argument("--out", default="out/tune",
                        help="output folder (replaced atomically)")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes (default: the scenario's)")
    parser.add_argument("--scheduler", default=None,
                        help="Dask scheduler address, or 'local' for a "
                             "LocalCluster (default: process pool)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="override solver.max_iterations")


def run(args) -> int:
    import dataclasses

    from drake_quad.campaigns.output import atomic_output_dir
    from drake_quad.campaigns.plots import plot_convergence, plot_responses
    from drake_quad.campaigns.runner import CampaignPool, validate_backend
    from drake_quad.campaigns.tune_scenario import load_tuning_problem
    from drake_quad.campaigns.tuning import tune

    problem = load_tuning_problem(args.scenario)
    if args.max_iterations is not None:
        problem = dataclasses.replace(problem, solver=dataclasses.replace(
            problem.solver, max_iterations=args.max_iterations))
    workers = problem.workers if args.workers is None else args.workers
    validate_backend(workers, args.scheduler)
    table = {n: g.table for n, g in problem.gains.items() if g.table}
    out = pathlib.Path(args.out)

    def progress(it, J, worst, gains):
        g = ", ".join(f"{k}={v:.4g}" for k, v in gains.items())
        print(f"[tune] iter {it:3d}  objective {J:.5g}  worst margin "
              f"{worst:+.4f}  {g}", file=sys.stderr, flush=True)

    with CampaignPool(workers=workers, scheduler=args.scheduler) as pool:
        result = tune(problem, pool=pool, progress=progress,
                      table_gains=table or None)
    with atomic_output_dir(out) as tmp:
        doc = result.to_json()
        doc["scenario"] = str(args.scenario)
        doc["problem"] = problem.problem
        doc["table_gains"] = table
        doc["backend"] = {"workers": workers, "scheduler": args.scheduler}
        (tmp / "result.json").write_text(json.dumps(doc, indent=2))
        plot_convergence(result, tmp / "convergence.png")
        plot_responses(problem, result, tmp / "responses.png",
                       labels=("z [m]", "U1 [N]") if "altitude" in
                       problem.problem else ("y", "u"))
    print(f"[tune] {'met' if result.success else 'NOT met'}: "
          f"{result.solver_message}; gains "
          + ", ".join(f"{k}={v:.4g}" for k, v in result.gains.items())
          + f"; {result.simulations} simulations in {result.wall_time:.1f} s"
          f" -> {out}")
    return 0 if result.success else 1
