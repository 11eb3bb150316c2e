"""``drake-quad scenarios``: every shipped scenario file by kind, with the
command that reads it and its one-line description."""

from __future__ import annotations

import argparse

EXAMPLES = """
drake-quad scenarios
drake-quad scenarios --kind mission
"""


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from drake_quad.cli.kinds import KINDS
    parser.add_argument("--kind", choices=list(KINDS), default=None,
                        help="list only this kind (default: every kind)")


def run(args) -> int:
    from drake_quad.cli.kinds import KINDS, catalogue
    rows = catalogue(args.kind)
    width = max([len(name) for _, name, _ in rows] + [8])
    kind = None
    for k, name, text in rows:
        if k != kind:
            kind = k
            command, what = KINDS.get(k, ("", "no schema takes these files"))
            print(f"\n{k}: {what}" + (f"; read by `{command} SCENARIO`"
                                      if command else ""))
        print(f"  {name.ljust(width)}  {text}")
    return 0
