"""A claim row: the thesis phrase, the rule written for it before the run,
the values the run produced and the verdict the rule gives them.

The verdict is not stored: :attr:`Claim.verdict` is ``rule.judge(values)``
each time it is read, so a row cannot carry a verdict its own numbers
contradict. ``values`` None means the values were not produced here (a
campaign not run): the verdict is then "not run".

Every rule of the report is registered in :data:`RULEBOOK` under the key of
its claim when its module is imported (the rules are module constants,
fixed before any run); :func:`all_rules` imports every claim module and
returns the book.
"""

from __future__ import annotations

import dataclasses
import importlib
import math
import types
from collections.abc import Mapping

from drake_quad.reproduce.rules import Rule, ThesisPhrase, Verdict, values_text

RULEBOOK: dict[str, Rule] = {}

# The modules whose rules make up the report (in report order).
CLAIM_MODULES = (
    "drake_quad.reproduce.claims_tracking",
    "drake_quad.reproduce.claims_payload",
    "drake_quad.reproduce.claims_landing",
    "drake_quad.reproduce.claims_comparisons",
    "drake_quad.reproduce.claims_system",
)


def register(key: str, rule: Rule) -> Rule:
    """Adds ``rule`` to the book under ``key`` (once)."""
    if key in RULEBOOK and RULEBOOK[key] is not rule:
        raise ValueError(f"rule {key!r} registered twice")
    RULEBOOK[key] = rule
    return rule


def all_rules() -> dict[str, Rule]:
    for m in CLAIM_MODULES:
        importlib.import_module(m)
    return dict(RULEBOOK)


@dataclasses.dataclass(frozen=True)
class Claim:
    key: str            # the rule's key in RULEBOOK
    section: str        # thesis section and figures, e.g. "6.3.3 (Fig 6.20)"
    claim: str          # what the thesis says, in short
    values: Mapping | None
    measured: str       # the run in words (what was flown, the causes)
    # "" or which of two flights of one claim this row judges ("as
    # written", "as the thesis describes").
    variant: str = ""

    def __post_init__(self):
        if self.key not in RULEBOOK:
            raise ValueError(f"claim {self.key!r}: no rule registered")
        if self.values is not None:
            missing = [n for n in self.rule.names if n not in self.values]
            if missing:
                raise ValueError(f"claim {self.key!r}: values {missing} "
                                 f"missing")
            object.__setattr__(self, "values",
                               types.MappingProxyType(dict(self.values)))

    @property
    def rule(self) -> Rule:
        return RULEBOOK[self.key]

    @property
    def phrase(self) -> ThesisPhrase:
        return self.rule.phrase

    @property
    def verdict(self) -> str:
        if self.values is None:
            return Verdict.NOT_RUN.value
        return self.rule.judge(self.values).value

    @property
    def threshold(self) -> str:
        return self.rule.threshold()

    def values_text(self) -> str:
        if self.values is None:
            return "not produced here"
        return values_text(self.values, self.rule.names)

    def entry(self) -> dict:
        """The fields a figure entry takes from the claim it shows."""
        return {"claim_key": self.key, "rule": self.rule,
                "values": self.values, "claim": self.claim,
                "check": self.measured, "variant": self.variant}


def fmt(x, spec: str = ".3g") -> str:
    """A number for a row's text ('n/a' if missing or not finite)."""
    if x is None:
        return "n/a"
    if isinstance(x, bool):
        return str(x)
    try:
        v = float(x)
    except (TypeError, ValueError):
        return str(x)
    return format(v, spec) if math.isfinite(v) else "n/a"
