"""The one grammar of every ``drake-quad`` subcommand.

- the scenario is the positional ``SCENARIO`` (a YAML file or the name of a
  shipped one, :func:`add_scenario`), checked to be of the command's kind
  before it is loaded (:mod:`drake_quad.cli.kinds`);
- ``--scenario-text`` merges YAML over it (``--scenario_text`` is accepted
  too, not shown);
- ``--out DIR`` is the output folder, its default shown (:func:`add_out`);
- every default is shown (:class:`HelpFormatter`), and every subcommand ends
  its help with examples (the module's ``EXAMPLES``);
- an error names the flag the user typed (:func:`flag_errors`).
"""

from __future__ import annotations

import argparse
import contextlib
import re


class HelpFormatter(argparse.RawDescriptionHelpFormatter):
    """Keeps the description's and examples' line breaks and appends
    ``(default: X)`` to every option whose help does not say it already."""

    def _get_help_string(self, action):
        text = action.help or ""
        if "default" in text or action.nargs == 0 or action.default in (
                None, False, argparse.SUPPRESS):
            return text
        if action.option_strings or action.nargs in ("?", "*"):
            default = action.default
            if isinstance(default, (list, tuple)):
                default = ",".join(str(v) for v in default) or "none"
            text += f" (default: {default})"
        return text


def examples_epilog(lines: str) -> str:
    """The ``examples:`` block closing a subcommand's help."""
    body = "\n".join(f"  {line.strip()}" for line in lines.strip().splitlines())
    return f"examples:\n{body}"


def add_scenario(parser: argparse.ArgumentParser, kind: str, *,
                 optional_text: str | None = None) -> None:
    """The positional SCENARIO of a command of ``kind``. With
    ``optional_text`` it may be left out (the text says what flies then)."""
    text = (f"a {kind} scenario: a YAML file, or the name of a shipped one "
            f"(`drake-quad scenarios --kind {kind}` lists them)")
    if optional_text is None:
        parser.add_argument("scenario", metavar="SCENARIO", help=text)
    else:
        parser.add_argument("scenario", metavar="SCENARIO", nargs="?",
                            default=None, help=f"{text}; {optional_text}")


def add_scenario_text(parser: argparse.ArgumentParser, example: str) -> None:
    """``--scenario-text YAML``, merged last (the old spelling
    ``--scenario_text`` is accepted, not shown)."""
    parser.add_argument("--scenario-text", dest="scenario_text", default=None,
                        metavar="YAML",
                        help=f"YAML merged over the scenario, e.g. "
                             f"'{example}' (default: none)")
    parser.add_argument("--scenario_text", dest="scenario_text",
                        help=argparse.SUPPRESS)


def add_out(parser: argparse.ArgumentParser, default: str, *,
            note: str = "") -> None:
    """``--out DIR``, worded the same in every command."""
    extra = f"; {note}" if note else ""
    parser.add_argument("--out", metavar="DIR", default=default,
                        help=f"folder the outputs are written to{extra} "
                             f"(default: {default})")


@contextlib.contextmanager
def flag_errors(names: dict[str, str]):
    """Rewrites a ValueError raised inside so that it names the flag the
    user typed instead of the configuration field behind it:
    ``{"CalibrationConfig.n_views": "--views"}``."""
    try:
        yield
    except ValueError as e:
        text = str(e)
        for field, flag in names.items():
            # A list field's entry keeps its index: --altitudes[0] = 0.1.
            text = re.sub(rf"(?<![\w.-]){re.escape(field)}"
                          rf"(?=(\[\d+\])?\s*(=|:|must\b|is\b))", flag, text)
        if text == str(e):
            raise
        raise ValueError(text) from None


__all__ = ["HelpFormatter", "add_out", "add_scenario", "add_scenario_text",
           "examples_epilog", "flag_errors"]
