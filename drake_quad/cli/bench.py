"""``drake-quad bench``: every speed figure of the project, measured in one run.

Rows come from each sub-package's ``benchmarks.bench_rows(quick)``; ratios
are computed within a row provider so both sides are measured in the same
run on the same (shared, noisy) machine. Writes ``bench.json`` into the output folder and
prints a table.
"""

from __future__ import annotations

import importlib
import json
import math
import platform
import sys
import time
import traceback
from pathlib import Path

PROVIDERS = (
    "drake_quad.plants.benchmarks",
    "drake_quad.control.benchmarks",
    "drake_quad.planning.benchmarks",
    "drake_quad.vision.benchmarks",
    "drake_quad.mission.benchmarks",
    "drake_quad.campaigns.benchmarks",
)


EXAMPLES = """
drake-quad bench --out out/bench
drake-quad bench --only campaigns --quick
drake-quad bench --only plants --only control
"""


def add_arguments(parser):
    from drake_quad.cli.grammar import add_out
    add_out(parser, "out/bench")
    parser.add_argument("--quick", action="store_true",
                        help="short horizons (a smoke run, not a measurement)")
    parser.add_argument("--only", action="append", default=[],
                        metavar="SUBPACKAGE",
                        help="run only this provider, repeatable: plants, "
                             "control, planning, vision, mission, campaigns "
                             "(default: all)")


def _fmt(value: float) -> str:
    if not isinstance(value, (int, float)) or not math.isfinite(value):
        return str(value)
    if value == 0:
        return "0"
    if abs(value) >= 100:
        return f"{value:,.0f}"
    if abs(value) >= 1:
        return f"{value:.2f}"
    return f"{value:.3g}"


def run(args) -> int:
    known = {p.split(".")[1] for p in PROVIDERS}
    for name in args.only:
        if name not in known:
            raise ValueError(
                f"--only {name!r}: allowed values are {sorted(known)}")
    args.out = Path(args.out)
    args.out.mkdir(parents=True, exist_ok=True)
    rows, errors = [], []
    t_start = time.perf_counter()
    for module_name in PROVIDERS:
        short = module_name.split(".")[1]
        if args.only and short not in args.only:
            continue
        if importlib.util.find_spec(module_name) is None:
            continue
        print(f"[bench] {short} ...", file=sys.stderr, flush=True)
        try:
            module = importlib.import_module(module_name)
            for row in module.bench_rows(args.quick):
                row = dict(row)
                row["provider"] = short
                rows.append(row)
        except Exception as e:  # a failing provider is reported, not hidden
            errors.append({"provider": short, "error": repr(e),
                           "traceback": traceback.format_exc()})
            print(f"[bench] {short} FAILED: {e!r}", file=sys.stderr)
    report = {
        "machine": {"python": platform.python_version(),
                    "platform": platform.platform(),
                    "processor": platform.processor()},
        "quick": bool(args.quick),
        "wall_time_s": time.perf_counter() - t_start,
        "rows": rows,
        "errors": errors,
    }
    (args.out / "bench.json").write_text(json.dumps(report, indent=2))
    width = max([len(r["name"]) for r in rows] + [10])
    print(f"{'benchmark'.ljust(width)}  {'value':>12}  unit          target")
    for r in rows:
        print(f"{r['name'].ljust(width)}  {_fmt(r['value']):>12}  "
              f"{r['unit']:<12}  {r.get('target') or ''}")
    print(f"wrote {args.out / 'bench.json'}")
    return 1 if errors else 0
