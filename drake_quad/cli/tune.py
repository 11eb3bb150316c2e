"""``drake-quad tune SCENARIO``: gain tuning by SQP (thesis 4.6).

Validates the scenario before anything is created, runs SLSQP with each
iteration's simulations in parallel workers, prints one progress line per
iteration, and writes ``result.json``, ``convergence.png`` and
``responses.png`` (before/after/table responses with the bounds) into the
output folder, replaced as a whole when done. Exit status 1 if the bounds
are not met.
"""

from __future__ import annotations

import json
import pathlib
import sys

from drake_quad.cli.grammar import (add_out, add_scenario, add_scenario_text,
                                    flag_errors)

EXAMPLES = """
drake-quad tune tune_altitude_backstepping --out out/tune_backstepping
drake-quad tune tune_altitude_adrc --workers 2 --max-iterations 10
drake-quad scenarios --kind tune
"""


def add_arguments(parser) -> None:
    add_scenario(parser, "tune")
    add_out(parser, "out/tune", note="replaced as a whole when done")
    add_scenario_text(parser, "{solver: {max_iterations: 5}}")
    parser.add_argument("--workers", type=int, default=None,
                        help="worker processes, 0 = in this process "
                             "(default: the scenario's workers)")
    parser.add_argument("--scheduler", default=None,
                        help="Dask scheduler address, or 'local' for a "
                             "LocalCluster (default: process pool)")
    parser.add_argument("--max-iterations", type=int, default=None,
                        help="SQP iterations at most (default: the "
                             "scenario's solver.max_iterations)")


def run(args) -> int:
    import dataclasses

    from drake_quad.campaigns.output import atomic_output_dir
    from drake_quad.campaigns.plots import plot_convergence, plot_responses
    from drake_quad.campaigns.runner import CampaignPool, validate_backend
    from drake_quad.campaigns.tune_scenario import load_tuning_problem
    from drake_quad.campaigns.tuning import tune

    from drake_quad.cli.kinds import check_kind
    path = check_kind(args.scenario, "tune")
    problem = load_tuning_problem(path, args.scenario_text)
    if args.max_iterations is not None:
        with flag_errors({"tune.solver.max_iterations": "--max-iterations",
                          "solver.max_iterations": "--max-iterations"}):
            problem = dataclasses.replace(problem, solver=dataclasses.replace(
                problem.solver, max_iterations=args.max_iterations))
    workers = problem.workers if args.workers is None else args.workers
    with flag_errors({"workers": "--workers", "scheduler": "--scheduler"}
                     if args.workers is not None else
                     {"scheduler": "--scheduler"}):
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
        doc["scenario"] = str(path)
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
