"""``drake-quad reproduce --out DIR``: regenerates every thesis figure that
exists so far and writes report.md / report.html / claims.json: the claims
of Sections 6.2-6.6 and 7.1-7.2 with their verdicts
(drake_quad.reproduce.claims), all 107 figures of Chapters 4-6 beside their
captions, and the thesis-controller campaign table (the committed results,
or those in ``--campaigns DIR`` when DIR holds them).

Entries come from the modules of drake_quad.reproduce.sections.MODULES,
each ``reproduce(out_dir, quick) -> list[dict]``.
"""

from __future__ import annotations

import argparse
import importlib
import pathlib
import sys


def reproduce_modules() -> list[str]:
    """Every module that contributes entries, Chapter 6 first."""
    from drake_quad.reproduce.sections import MODULES
    return list(MODULES)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--out", type=pathlib.Path,
                        default=pathlib.Path("out/reproduce"))
    parser.add_argument("--quick", action="store_true",
                        help="short runs (smoke test)")
    parser.add_argument("--only", default=None,
                        help="comma-separated module names to run, e.g. "
                             "drake_quad.reproduce.chapter6")
    parser.add_argument("--campaigns", type=pathlib.Path,
                        default=pathlib.Path("out/campaigns"),
                        help="folder of thesis-controller campaign outputs "
                             "that replace the committed results (see "
                             "drake_quad.reproduce.trial)")
    parser.add_argument("--no-claims", action="store_true",
                        help="skip the claim checks (figures only)")


def run(args) -> int:
    from drake_quad.reproduce.report import write_report
    modules = reproduce_modules()
    if args.only:
        wanted = [m.strip() for m in args.only.split(",") if m.strip()]
        unknown = [m for m in wanted if m not in modules]
        if unknown:
            raise ValueError(f"--only: unknown module(s) {unknown}; "
                             f"available: {modules}")
        modules = wanted
    args.out.mkdir(parents=True, exist_ok=True)
    entries = []
    for name in modules:
        fn = getattr(importlib.import_module(name), "reproduce", None)
        if fn is None:
            continue
        rows = fn(args.out, args.quick)
        print(f"{name}: {len(rows)} figures", file=sys.stderr)
        entries += rows
    from drake_quad.reproduce.claims import all_claims
    from drake_quad.reproduce.sections import report_sections
    sections, trial_rows = report_sections(args.campaigns)
    claims = [] if args.no_claims else all_claims(args.quick,
                                                  trial_rows=trial_rows)
    print(f"claims: {len(claims)}", file=sys.stderr)
    md, html = write_report(entries, args.out, claims=claims,
                            extra_sections=sections)
    print(f"wrote {md} and {html} ({len(entries)} figures, "
          f"{len(claims)} claims)")
    return 0
