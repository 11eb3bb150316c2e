"""The ``drake-quad`` command line.

Each subcommand lives in its own module of this package and exposes
``add_arguments(parser)``, ``run(args) -> int`` and ``EXAMPLES`` (the lines
closing its ``--help``). ``main()`` only parses; the modules do the work (the
hardware_sim.py pattern: main parses, run works). The grammar every
subcommand shares is :mod:`drake_quad.cli.grammar`.

Exit codes: 0 done, 1 done but a target or tolerance missed, 2 bad input
(nothing written), 3 a run stopped by a numerical fault.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from drake_quad.cli.grammar import HelpFormatter, examples_epilog

# subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "mission": ("drake_quad.cli.mission",
                "fly the deploy-and-retrieve mission of Chapter 5"),
    "simulate": ("drake_quad.cli.simulate",
                 "fly one closed-loop scenario of Chapter 6"),
    "scenarios": ("drake_quad.cli.scenarios",
                  "list every shipped scenario by kind"),
    "compare": ("drake_quad.cli.compare",
                "backstepping against ADRC on Plants A and B"),
    "reproduce": ("drake_quad.cli.reproduce",
                  "the thesis report: every figure of Chapters 4-6 beside its "
                  "caption, every claim with its verdict"),
    "trajopt": ("drake_quad.cli.trajopt",
                "Hermite-Simpson trajectory optimisation"),
    "calibrate": ("drake_quad.cli.calibrate",
                  "calibrate the rendered camera"),
    "tune": ("drake_quad.cli.tune", "tune controller gains by SQP"),
    "montecarlo": ("drake_quad.cli.montecarlo",
                   "a seeded Monte Carlo campaign"),
    "vision-campaign": ("drake_quad.cli.vision_campaign",
                        "cap detection over random realistic field scenes"),
    "bench": ("drake_quad.cli.bench", "every speed figure, measured in one run"),
}


def version_text() -> str:
    """``drake-quad X (drake Y)``."""
    from importlib.metadata import PackageNotFoundError, version

    import drake_quad
    try:
        drake = version("drake")
    except PackageNotFoundError:
        drake = "unknown"
    return f"drake-quad {drake_quad.__version__} (drake {drake})"


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-quad", formatter_class=HelpFormatter,
        description="Quadrotor sensor deployment and retrieval, as Drake "
                    "systems.",
        epilog=examples_epilog("""
            drake-quad mission --out out/mission
            drake-quad scenarios
            drake-quad simulate adrc_plant_b_wind --out out/adrc_wind
            drake-quad <command> --help"""))
    parser.add_argument("--version", action="version", version=version_text())
    sub = parser.add_subparsers(dest="command", required=True,
                                metavar="COMMAND")
    for name, (module_name, help_text) in COMMANDS.items():
        module = importlib.import_module(module_name)
        p = sub.add_parser(
            name, help=help_text,
            description=(module.__doc__ or help_text).replace("``", ""),
            formatter_class=HelpFormatter,
            epilog=examples_epilog(module.EXAMPLES))
        module.add_arguments(p)
        p.set_defaults(_module=module_name)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    module = importlib.import_module(args._module)
    try:
        return int(module.run(args) or 0)
    except ValueError as e:
        # Bad input: a clear message naming the field or flag, no traceback.
        print(f"drake-quad {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
