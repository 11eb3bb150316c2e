"""Verdict rules: a thesis phrase, the numbers that judge it and the limits
written before any run.

A :class:`Rule` is data: the phrase of the thesis it reads
(:class:`ThesisPhrase`: the quote, its section, pages and line of the
thesis text), the interval it judges (the whole interval the thesis's figure
shows), the bounds that must all hold for "agree" and the groups of bounds
of which one must hold for "partly". :meth:`Rule.judge` decides from typed
values only (floats, ints, bools, enum members): never from a message's
text. A value that is missing raises; a value that is not finite fails
every bound it meets, so a run that produced no number cannot agree.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import numbers
from collections.abc import Mapping


class Verdict(str, enum.Enum):
    """What a rule says of its values."""
    AGREE = "agree"
    PARTLY = "partly"
    DISAGREE = "disagree"
    # The values were not produced (a campaign not run here).
    NOT_RUN = "not run"


# Thesis pages of the sections the rules read (its table of contents).
SECTION_PAGES = {
    "4.3": "66-77", "4.3.3": "75-77", "4.4.1": "79-82", "4.4": "77-79", "4.4.5": "86-89", "4.6": "90-91",
    "5.1": "92-94", "5.2": "94-96", "5.2.1": "96-97", "5.2.2": "97-99",
    "5.3": "99-100", "5.4.1": "101", "5.4.2": "101-105",
    "5.4.3": "105-109", "5.4.4": "109-112", "5.4.5": "112-114",
    "6.2": "115-117", "6.2.2": "116", "6.2.3": "116-117", "6.3": "117-118", "6.3.1": "118-122",
    "6.3.2": "122-125", "6.3.3": "125-128", "6.4.1": "129-134",
    "6.4.2": "134-139", "6.4.3": "139-142", "6.4.4": "142-144",
    "6.5.1": "144-149", "6.6.1": "149-150", "6.6.2": "150",
    "6.6.3": "150-151", "6.7": "151-156", "7.1": "157-158", "7.2": "158",
}


@dataclasses.dataclass(frozen=True)
class ThesisPhrase:
    """Words of the thesis, verbatim, and where they are."""
    quote: str          # the thesis's own words (a substring of one line)
    section: str        # e.g. "6.4.2"
    line: int           # line of the thesis text that holds the quote
    # The printed page where known (a figure's, from the list of figures);
    # else the section's pages.
    page: int | None = None

    def __post_init__(self):
        if self.section not in SECTION_PAGES:
            raise ValueError(f"ThesisPhrase.section {self.section!r}: not "
                             f"one of {sorted(SECTION_PAGES)}")
        if not self.quote.strip() or self.line < 1:
            raise ValueError("ThesisPhrase needs a quote and a line >= 1")

    @property
    def location(self) -> str:
        page = (f"p. {self.page}" if self.page is not None
                else f"pp. {SECTION_PAGES[self.section]}")
        return f"Section {self.section}, {page}, line {self.line}"


_OPS = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b,
        ">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
        "==": lambda a, b: a == b}


@dataclasses.dataclass(frozen=True)
class Bound:
    """``values[value] op limit``; ``unit`` and ``why`` are for the reader."""
    value: str
    op: str
    limit: object
    unit: str = ""

    def __post_init__(self):
        if self.op not in _OPS:
            raise ValueError(f"Bound.op {self.op!r}: one of {sorted(_OPS)}")
        if self.op != "==" and not _is_number(self.limit):
            raise ValueError(f"Bound {self.value}: a {self.op} bound needs a "
                             f"number, got {self.limit!r}")

    def holds(self, values: Mapping) -> bool:
        if self.value not in values:
            raise KeyError(f"rule needs the value {self.value!r}; got "
                           f"{sorted(values)}")
        v = values[self.value]
        if isinstance(v, enum.Enum) or isinstance(self.limit, enum.Enum):
            return self.op == "==" and v is self.limit
        if not _is_number(v) or not math.isfinite(float(v)):
            return False
        return bool(_OPS[self.op](float(v), float(self.limit)))

    def text(self) -> str:
        lim = (self.limit.name if isinstance(self.limit, enum.Enum)
               else _fmt(self.limit))
        return f"{self.value} {self.op} {lim}" + (
            f" {self.unit}" if self.unit else "")


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, enum.Enum)


def _fmt(v) -> str:
    if isinstance(v, bool):
        return str(v)
    if isinstance(v, numbers.Integral):
        return str(int(v))
    return format(float(v), ".4g")


@dataclasses.dataclass(frozen=True)
class Rule:
    """The verdict of one claim as data, written before the run."""
    phrase: ThesisPhrase
    # Every bound holds: agree.
    agree: tuple
    # Else, every bound of one of these groups holds: partly; else disagree.
    partly: tuple = ()
    # What the values are taken over, e.g. "the whole run (0-10 s, the
    # interval of Fig 6.34)".
    interval: str = ""
    # Where the limits come from (a thesis number, a closed form, a
    # physical scale).
    why: str = ""
    # The same claim restated elsewhere (Chapter 7's summary), judged by
    # this rule too.
    echoes: tuple = ()

    def __post_init__(self):
        if not self.agree:
            raise ValueError("Rule.agree: at least one bound")
        for group in self.partly:
            if not group or not all(isinstance(b, Bound) for b in group):
                raise ValueError("Rule.partly: groups of Bounds")
        if not all(isinstance(p, ThesisPhrase) for p in
                   (self.phrase, *self.echoes)):
            raise ValueError("Rule.phrase and Rule.echoes: ThesisPhrases")

    @property
    def names(self) -> tuple:
        """Every value the rule reads, in order."""
        out = [b.value for b in self.agree]
        out += [b.value for g in self.partly for b in g]
        return tuple(dict.fromkeys(out))

    def judge(self, values: Mapping) -> Verdict:
        if all(b.holds(values) for b in self.agree):
            return Verdict.AGREE
        if any(all(b.holds(values) for b in g) for g in self.partly):
            return Verdict.PARTLY
        return Verdict.DISAGREE

    def threshold(self) -> str:
        """The rule in words: 'agree if ...; partly if ...; over ...'."""
        out = "agree if " + " and ".join(b.text() for b in self.agree)
        if self.partly:
            out += "; partly if " + " or ".join(
                "(" + " and ".join(b.text() for b in g) + ")"
                for g in self.partly)
        if self.interval:
            out += f"; over {self.interval}"
        if self.why:
            out += f" ({self.why})"
        return out


def values_text(values: Mapping, names=None) -> str:
    """'a = 1.234, b = True, c = SOLVED' for the values a rule reads."""
    names = list(values) if names is None else list(names)
    parts = []
    for n in names:
        v = values[n]
        parts.append(f"{n} = " + (v.name if isinstance(v, enum.Enum) else
                                  _fmt(v) if _is_number(v) else str(v)))
    return ", ".join(parts)
