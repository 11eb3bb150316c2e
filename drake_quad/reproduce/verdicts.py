"""The verdict of a figure entry: its rule applied to its values.

An entry (a dict from a reproduce module) carries the ``rule``
(:class:`~drake_quad.reproduce.rules.Rule`) that judges it and the typed
``values`` it produced; its verdict is ``rule.judge(values)``, nothing is
read from its ``check`` text. An entry without a rule gets "not judged",
so a figure nobody wrote a rule for shows in the report instead of passing.
"""

from __future__ import annotations

from drake_quad.reproduce.rules import Rule, Verdict


def figure_number(entry: dict) -> str:
    """'6.50' from an entry's 'Fig 6.50'."""
    return str(entry.get("figure", "")).replace("Fig", "").strip()


def judge(entry: dict) -> tuple[str, str]:
    """(verdict, threshold) of an entry."""
    rule = entry.get("rule")
    if not isinstance(rule, Rule):
        return "not judged", "no rule for this figure"
    values = entry.get("values")
    if values is None:
        return Verdict.NOT_RUN.value, rule.threshold()
    return rule.judge(values).value, rule.threshold()
