"""Every rule of the report (drake_quad.reproduce.claim.RULEBOOK) judged on
values this test makes itself from the rule's own bounds: values inside
every bound agree; pushing any one bound's value across its limit must not
agree (no bound is decorative); a missing number, a nan or an inf cannot
agree. Plus the rule machinery, the typed solver outcomes and the thesis
quotes against the thesis text."""

import enum
import math
import os
import pathlib

import pytest

from drake_quad.reproduce.claim import Claim, all_rules
from drake_quad.reproduce.claims import NOT_MEASURED, coverage
from drake_quad.reproduce.figure_catalog import FIGURE_SOURCES, figure_phrase
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase, Verdict
from drake_quad.reproduce.solver_outcome import (
    IPOPT_OUTCOMES, SolverOutcome, outcome_of)

RULES = all_rules()


def _inside(bounds, *, feasible_only=False):
    """Values satisfying every bound (per value: the intersection); None
    (with ``feasible_only``) if the bounds leave nothing."""
    lo, hi, eq = {}, {}, {}
    for b in bounds:
        if b.op == "==":
            if b.value in eq and eq[b.value] != b.limit:
                return None
            eq[b.value] = b.limit
        elif b.op in (">", ">="):
            lo[b.value] = max(lo.get(b.value, -math.inf), float(b.limit))
        else:
            hi[b.value] = min(hi.get(b.value, math.inf), float(b.limit))
    out = dict(eq)
    for name in set(lo) | set(hi):
        a, c = lo.get(name, -math.inf), hi.get(name, math.inf)
        if feasible_only and not a < c:
            return None
        assert a < c, f"bounds on {name} leave nothing inside: {a}, {c}"
        if math.isfinite(a) and math.isfinite(c):
            out[name] = 0.5 * (a + c)
        elif math.isfinite(a):
            out[name] = a + max(1.0, abs(a))
        else:
            out[name] = c - max(1.0, abs(c))
    return out


def _across(b: Bound):
    """A value on the wrong side of ``b``."""
    if b.op == "==":
        if isinstance(b.limit, bool):
            return not b.limit
        if isinstance(b.limit, enum.Enum):
            return next(m for m in type(b.limit) if m is not b.limit)
        return b.limit + 1
    step = max(1.0, abs(float(b.limit)))
    if b.op == "<":
        return float(b.limit)
    if b.op == ">":
        return float(b.limit)
    return float(b.limit) + (step if b.op == "<=" else -step)


def _all_values(rule):
    v = _inside(rule.agree)
    return {n: v.get(n, 0.0) for n in rule.names}


@pytest.mark.parametrize("key", sorted(RULES))
def test_rule_agrees_inside_its_bounds(key):
    rule = RULES[key]
    assert rule.judge(_all_values(rule)) is Verdict.AGREE


@pytest.mark.parametrize("key", sorted(RULES))
def test_every_bound_can_fail_the_rule(key):
    rule = RULES[key]
    for b in rule.agree:
        v = _all_values(rule)
        v[b.value] = _across(b)
        assert rule.judge(v) is not Verdict.AGREE, (key, b)
        if not isinstance(b.limit, enum.Enum) and not isinstance(
                b.limit, bool):
            for bad in (math.nan, math.inf, -math.inf):
                v[b.value] = bad
                assert rule.judge(v) is not Verdict.AGREE, (key, b, bad)
        v.pop(b.value)
        with pytest.raises(KeyError, match=b.value):
            rule.judge(v)


_NOT = {"<=": ">", "<": ">=", ">=": "<", ">": "<="}


@pytest.mark.parametrize("key", sorted(RULES))
def test_each_partly_group_gives_partly(key):
    # Values inside a partly group but across one agree bound: partly.
    rule = RULES[key]
    for group in rule.partly:
        reached = False
        for b in rule.agree:
            if b.op == "==":
                if b.value in {g.value for g in group}:
                    continue
                inside = _inside(group, feasible_only=True)
                extra = {b.value: _across(b)}
            else:
                inside = _inside((*group, Bound(b.value, _NOT[b.op],
                                                b.limit)),
                                 feasible_only=True)
                extra = {}
            if inside is None:
                continue
            v = {**_all_values(rule), **inside, **extra}
            if b.op != "==" and v[b.value] == b.limit and b.op in ("<=",
                                                                   ">="):
                continue
            assert rule.judge(v) is Verdict.PARTLY, (key, group, b, v)
            reached = True
        assert reached, f"{key}: partly group {group} can never be reached"


@pytest.mark.parametrize("key", sorted(RULES))
def test_rule_reads_a_located_thesis_phrase(key):
    rule = RULES[key]
    for p in (rule.phrase, *rule.echoes):
        assert len(p.quote) >= 10 and p.line > 300, p
        assert p.location.startswith(f"Section {p.section}, p"), p
    assert rule.threshold().startswith("agree if ")
    for b in rule.agree:
        assert b.text() in rule.threshold()


def test_bounds_refuse_what_they_cannot_judge():
    with pytest.raises(ValueError, match="op"):
        Bound("x", "=>", 1.0)
    with pytest.raises(ValueError, match="number"):
        Bound("x", "<", "one")
    with pytest.raises(ValueError, match="section"):
        ThesisPhrase("a quote of some length", "9.9", 400)
    b = Bound("status", "==", SolverOutcome.SOLVED)
    assert b.holds({"status": SolverOutcome.SOLVED})
    assert not b.holds({"status": SolverOutcome.ACCEPTABLE})
    # A string that reads like success is not the typed outcome.
    assert not b.holds({"status": "SOLVED"})
    assert not Bound("x", "<", 1.0).holds({"x": "0.5"})


def test_claim_verdict_is_its_rule_on_its_values():
    rule = RULES["bs_drop_kink"]
    good = _all_values(rule)
    c = Claim("bs_drop_kink", "6.3.3", "x", good, "m")
    assert c.verdict == "agree" == rule.judge(good).value
    bad = dict(good, late_offset=0.0)
    assert Claim("bs_drop_kink", "6.3.3", "x", bad, "m").verdict == \
        "partly"
    assert Claim("bs_drop_kink", "6.3.3", "x", None, "m").verdict == \
        "not run"
    with pytest.raises(ValueError, match="missing"):
        Claim("bs_drop_kink", "6.3.3", "x", {"late_offset": 1.0}, "m")
    with pytest.raises(ValueError, match="no rule"):
        Claim("no_such_rule", "6.3.3", "x", {}, "m")
    # The values cannot be changed after the verdict was read.
    with pytest.raises(TypeError):
        c.values["late_offset"] = 0.0


@pytest.mark.parametrize("solver, status, outcome", [
    ("casadi_ipopt", "Solve_Succeeded", SolverOutcome.SOLVED),
    ("casadi_ipopt", "Solved_To_Acceptable_Level", SolverOutcome.ACCEPTABLE),
    ("casadi_ipopt", "Maximum_Iterations_Exceeded", SolverOutcome.LIMIT),
    ("casadi_ipopt", "Infeasible_Problem_Detected", SolverOutcome.INFEASIBLE),
    ("drake_ipopt", "kSolutionFound (Success)", SolverOutcome.SOLVED),
    ("drake_snopt", "kSolutionFound (SNOPT info 1)", SolverOutcome.SOLVED),
    ("drake_ipopt", "kIterationLimit (Maximum_Iterations_Exceeded)",
     SolverOutcome.LIMIT),
    ("drake_snopt", "kInfeasibleConstraints (SNOPT info 13)",
     SolverOutcome.INFEASIBLE),
])
def test_solver_status_maps_to_one_typed_outcome(solver, status, outcome):
    assert outcome_of(solver, status) is outcome


def test_unknown_statuses_raise_instead_of_passing():
    for solver, status in (("casadi_ipopt", "Success"),
                           ("casadi_ipopt", "solve_succeeded"),
                           ("drake_ipopt", "Solve_Succeeded"),
                           ("drake_snopt", "SolutionFound"),
                           ("scipy", "Solve_Succeeded")):
        with pytest.raises(ValueError):
            outcome_of(solver, status)
    assert len(IPOPT_OUTCOMES) == 20


def test_every_figure_caption_is_located():
    for number in FIGURE_SOURCES:
        p = figure_phrase(number)
        assert p.quote.startswith(f"Figure {number}"), p


def _thesis_lines():
    path = os.environ.get("DRAKE_QUAD_THESIS_TEXT")
    if not path:
        pytest.skip("DRAKE_QUAD_THESIS_TEXT (the thesis as text) not set")
    return pathlib.Path(path).read_text().split("\n")


def _norm(s):
    return " ".join(s.split())


def test_every_quote_is_on_its_line_of_the_thesis():
    lines = _thesis_lines()
    phrases = [p for p, _ in coverage()]
    phrases += [figure_phrase(n) for n in FIGURE_SOURCES]
    wrong = [(p.line, p.quote) for p in phrases
             if _norm(p.quote) not in _norm(lines[p.line - 1])]
    assert wrong == []


def test_every_claim_sentence_of_6_2_to_7_2_is_read():
    # The sentences of Sections 6.2-6.6 and 7.1-7.2 that carry a result:
    # each line with one of these verbs is quoted by a rule or listed as
    # not measurable.
    lines = _thesis_lines()
    start = next(i for i, l in enumerate(lines) if l.startswith(
        "6.2 Simulation Tools"))
    end = next(i for i, l in enumerate(lines) if l.startswith("7.3 "))
    read = {p.line for p, _ in coverage()}
    claim_words = ("verified", "works well", "recover", "compensated",
                   "attenuate", "requires", "eliminate", "ability",
                   "tracks", "is zero", "ensure", "optimal")
    unread = [i + 1 for i in range(start, end)
              if any(w in lines[i] for w in claim_words)
              and not lines[i].startswith("Figure")
              and i + 1 not in read]
    assert unread == []


def test_not_measured_rows_say_why():
    for p, why in NOT_MEASURED:
        assert isinstance(p, ThesisPhrase) and len(why) > 10


def test_rule_needs_thesis_phrases():
    with pytest.raises(ValueError, match="ThesisPhrase"):
        Rule("not a phrase", agree=(Bound("x", "<", 1.0),))
