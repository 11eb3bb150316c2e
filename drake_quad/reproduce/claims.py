"""Every claim of Sections 6.2-6.6 and 7.1-7.2 (and of 4.6 and 5.2 where
Chapter 7 restates them) with its number, its rule and its verdict.

The rules are module constants of the claim modules (written before any
run, registered in :data:`drake_quad.reproduce.claim.RULEBOOK`); each row's
verdict is its rule applied to its values (:class:`Claim`). ``quick``
shortens the runs (the reproduce smoke test): the numbers then describe the
shortened runs, the rules stay.

:data:`NOT_MEASURED` lists the sentences of those sections that state no
result a run can measure (tools, formulation effort, assumptions), so the
report shows that every sentence was read.
"""

from __future__ import annotations

from drake_quad.reproduce import (
    claims_comparisons, claims_landing, claims_payload, claims_system,
    claims_tracking)
from drake_quad.reproduce.claim import RULEBOOK, Claim, all_rules
from drake_quad.reproduce.rules import ThesisPhrase, Verdict

AGREE, DISAGREE, PARTLY = (Verdict.AGREE.value, Verdict.DISAGREE.value,
                           Verdict.PARTLY.value)

NOT_MEASURED = (
    (ThesisPhrase("These simulation tools were installed on a Windows "
                  "operating system", "6.2", 2012),
     "the thesis's tools (MATLAB, VREP, OpenCV): the project's are Drake, "
     "its renderer and OpenCV"),
    (ThesisPhrase("The ability to link Matlab, ROS and VREP over a remote "
                  "interface would be explored", "6.2.2", 2020),
     "a plan for the thesis's tools"),
    (ThesisPhrase("It is verified that the control of the roll and pitch "
                  "subsystems is the necessary condition for the control of "
                  "the $x - y$ dynamics", "6.3.1", 2074),
     "the structure of Eq 4.44 (x, y act only through roll and pitch); its "
     "result is the row 'bs_xy_by_attitude'"),
    (ThesisPhrase("In terms of formulation, the backstepping controller is "
                  "very straightforward to formulate", "6.6.1", 2522),
     "formulation effort, not a result of a run"),
    (ThesisPhrase("the ADRC controller is quick to formulate", "6.6.2",
                  2526), "formulation effort, not a result of a run"),
    (ThesisPhrase("This is intuitive for avoiding catastrophic failure",
                  "6.6.3", 2530),
     "the reason for solving offline; its measurable part is the row "
     "'trajopt_offline'"),
    (ThesisPhrase("The assumption is an obstacle-free field", "7.1", 2604),
     "an assumption of the work (the mission's transit section adds "
     "obstacles beyond it)"),
    (ThesisPhrase("Controller verification was performed in Matlab", "7.1",
                  2606), "the thesis's tools"),
    (ThesisPhrase("Development of a comprehensive model for a "
                  "quadrotor-manipulator system", "7.2", 2610),
     "the model itself (Eq 3.x), tested in tests/test_plants_*.py against "
     "closed forms and an independent Newton-Euler model"),
)


def all_claims(quick: bool, *, trial_rows: dict | None = None
               ) -> list[Claim]:
    """Every claim row, in report order; ``trial_rows``: the campaign rows
    of the trial section (the precision-landing claim reads them)."""
    all_rules()
    return (claims_tracking.all_tracking_claims(quick)
            + list(claims_payload.payload_claims(quick))
            + list(claims_landing.landing_claims(quick))
            + claims_comparisons.all_comparison_claims(quick)
            + [claims_system.fsm_claim(quick),
               claims_system.switch_claim(quick)]
            + claims_system.precision_claims(trial_rows or {}))


def coverage() -> list[tuple[ThesisPhrase, str]]:
    """(phrase, what reads it): every phrase a rule judges (its own and
    its echoes) and every phrase of :data:`NOT_MEASURED`."""
    out = []
    for key, rule in all_rules().items():
        out.append((rule.phrase, f"rule {key}"))
        out += [(p, f"rule {key} (restated)") for p in rule.echoes]
    out += [(p, f"not measured: {why}") for p, why in NOT_MEASURED]
    return out


__all__ = ["AGREE", "DISAGREE", "NOT_MEASURED", "PARTLY", "RULEBOOK",
           "Claim", "all_claims", "coverage"]
