"""The ``drake-quad`` command line.

Each subcommand lives in its own module of this package and exposes
``add_arguments(parser)`` and ``run(args) -> int``. ``main()`` only parses;
the modules do the work (the hardware_sim.py pattern: main parses, run works).
"""

from __future__ import annotations

import argparse
import importlib
import sys

# subcommand -> (module, one-line help)
COMMANDS: dict[str, tuple[str, str]] = {
    "bench": ("drake_quad.cli.bench", "measure speed; writes out/bench/bench.json"),
    "simulate": ("drake_quad.cli.simulate", "simulate a scenario of diagrams/"),
    "compare": ("drake_quad.cli.compare", "compare controllers across cases"),
    "reproduce": ("drake_quad.cli.reproduce", "regenerate the Chapter 6 figures with a report"),
    "trajopt": ("drake_quad.cli.trajopt", "Hermite-Simpson trajectory optimisation"),
    "calibrate": ("drake_quad.cli.calibrate", "calibrate the rendered camera"),
    "mission": ("drake_quad.cli.mission", "run the deploy-and-retrieve mission"),
    "tune": ("drake_quad.cli.tune", "tune controller gains by SQP"),
    "montecarlo": ("drake_quad.cli.montecarlo", "Monte Carlo robustness campaign"),
    "vision-campaign": ("drake_quad.cli.vision_campaign",
                        "cap detection over random realistic field scenes"),
}


def _available() -> dict[str, tuple[str, str]]:
    found = {}
    for name, (module, help_text) in COMMANDS.items():
        if importlib.util.find_spec(module) is not None:
            found[name] = (module, help_text)
    return found


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="drake-quad",
        description="Quadrotor sensor deployment and retrieval, as Drake systems.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    for name, (module, help_text) in _available().items():
        p = sub.add_parser(name, help=help_text, description=help_text)
        importlib.import_module(module).add_arguments(p)
        p.set_defaults(_module=module)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    module = importlib.import_module(args._module)
    try:
        return int(module.run(args) or 0)
    except ValueError as e:
        # Bad input: a clear message naming the field, no traceback.
        print(f"drake-quad {args.command}: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
