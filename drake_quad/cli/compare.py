"""``drake-quad compare``: backstepping against ADRC on Plants A and B
under nominal, wind, drop, pick-up and noise cases; writes
``comparison.md``, ``comparison.csv`` and disturbance-rejection figures
(PNG)."""

from __future__ import annotations

import argparse
import pathlib

from drake_quad.cli.grammar import add_out

EXAMPLES = """
drake-quad compare --out out/compare
drake-quad compare --duration 20
drake-quad compare --quick
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out(parser, "out/compare")
    parser.add_argument("--duration", type=float, default=10.0,
                        help="simulated time per run [s] (default: 10)")
    parser.add_argument("--quick", action="store_true",
                        help="2 s runs, drop at 1 s (smoke test)")


def run(args) -> int:
    from drake_quad.analysis.compare import (
        run_comparison, write_figures, write_table)
    duration, drop = (2.0, 1.0) if args.quick else (args.duration,
                                                    args.duration / 2)
    if not 0.0 < duration <= 600.0:
        raise ValueError(f"--duration = {duration!r} is outside (0, 600] s")
    rows, logs = run_comparison(duration=duration, drop_time=drop)
    csv_path, md_path = write_table(rows, pathlib.Path(args.out))
    figs = write_figures(rows, logs, pathlib.Path(args.out))
    print(md_path.read_text())
    print(f"wrote {csv_path}, {md_path} and {len(figs)} figures")
    return 0
