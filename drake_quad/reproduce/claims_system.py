"""Chapter 7's claims on the whole system: the finite-state machine, the
dwell-time switching between controllers (Section 5.1) and the
vision-assisted precision landing with the thesis's own controllers (the
trial campaigns, :mod:`~drake_quad.reproduce.trial`).
"""

from __future__ import annotations

import functools

from drake_quad.mission.supervisor.mode_spec import MODE_SPEC
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.reproduce import mission_views as mv
from drake_quad.reproduce.claim import Claim, fmt, register
from drake_quad.reproduce.claims_landing import SOFT_TOUCHDOWN
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase

_S71 = "7.1"

FSM = register("fsm_modes", Rule(
    ThesisPhrase("A finite state machine was defined to incorporate all "
                 "these modes of operation", _S71, 2606),
    agree=(Bound("deployment_modes_entered", ">=", 1.0),
           Bound("retrieval_modes_entered", ">=", 1.0)),
    partly=((Bound("deployment_modes_entered", ">=", 1.0),),),
    interval="the short deploy-and-retrieve mission, every mode of Figs 5.4 "
             "and 5.5's phases (fraction entered)",
    why="both phases: deployment and retrieval"))
SWITCH = register("switch_dwell", Rule(
    ThesisPhrase("there is only one switching instance between the modes of "
                 "operation; as a result, transient effects disappear", _S71,
                 2606),
    agree=(Bound("max_u1_step_over_mg", "<", 0.1),
           Bound("min_dwell", ">=", 1.0, "s"),
           Bound("max_error_at_dwell_end", "<", 0.05, "m")),
    partly=((Bound("max_u1_step_over_mg", "<", 0.1),
             Bound("min_dwell", ">=", 1.0, "s")),),
    interval="every switch between the flight controller and the landing "
             "ADRC in the short mission; the error over each dwell's last "
             "0.5 s",
    why="a U1 step under 10 % of the heaviest weight; 1 s: several times "
        "the slowest closed-loop time constant; 5 cm: the position error "
        "the transient leaves",
    echoes=(ThesisPhrase("the switching is sufficiently slow, so as to allow "
                         "transient effects to dissipate after each switch",
                         "5.2", 1755),)))
PRECISION = register("precision_landing", Rule(
    ThesisPhrase("a vision-assist system was developed to ensure the "
                 "precision landing of the quadrotor on the sensor capsule "
                 "for retrieval", _S71, 2606),
    agree=(Bound("inside_zone_ci_low", ">=", 0.95),
           Bound("crashes", "<=", 0),
           Bound("touchdown_p95", "<=", SOFT_TOUCHDOWN, "m/s")),
    partly=((Bound("inside_zone_ci_low", ">=", 0.95),),),
    interval="every sample of the thesis-controller campaign (landing "
             "controller 'thesis': Tables 6.3/6.4 as printed)",
    why="ensure: the Clopper-Pearson 95 % lower bound of landings inside "
        "the 0.12 m zone of reach at least 95 %, no crash, touchdown P95 "
        "soft (0.5 m/s)"))


@functools.lru_cache(maxsize=2)
def fsm_claim(quick: bool) -> Claim:
    run = mv.mission_run(quick)
    dep = sum(mv.reached(run, m) for m in mv.DEPLOY_MODES)
    ret = sum(mv.reached(run, m) for m in mv.RETRIEVE_MODES)
    return Claim("fsm_modes", "7.1 (Figs 5.2-5.5)", "one finite-state machine "
                 "runs every mode of both phases",
                 {"deployment_modes_entered": dep / len(mv.DEPLOY_MODES),
                  "retrieval_modes_entered": ret / len(mv.RETRIEVE_MODES)},
                 f"MODE_SPEC: {len(MODE_SPEC)} modes; the mission entered "
                 f"{dep}/{len(mv.DEPLOY_MODES)} deployment and "
                 f"{ret}/{len(mv.RETRIEVE_MODES)} retrieval modes; "
                 + mv.phase_summary(run))


@functools.lru_cache(maxsize=2)
def switch_claim(quick: bool) -> Claim:
    run = mv.mission_run(quick)
    sw = mv.controller_switches(run)
    cfg = PlantConfig(model="B")
    mg = cfg.mass(True) * cfg.quad.gravity
    nan = float("nan")
    v = {"max_u1_step_over_mg": (max(s["step_U1"] for s in sw) / mg
                                 if sw else nan),
         "min_dwell": min(s["dwell"] for s in sw) if sw else nan,
         "max_error_at_dwell_end": (max(s["error_end"] for s in sw)
                                    if sw else nan)}
    return Claim("switch_dwell", "7.1 / 5.2 (dwell time)", "controllers "
                 "switch slowly enough for the transients to die out", v,
                 f"{len(sw)} switches (flight <-> landing ADRC) in the short "
                 f"mission ({run.final_time:.0f} s)" + ("" if sw else
                                                       ": nothing to judge"))


def precision_claims(trial_rows: dict) -> list:
    """Rows of the thesis-controller campaigns (``trial_rows``: folder ->
    campaign row of :func:`~drake_quad.reproduce.trial.trial_table`)."""
    out = []
    for folder, label in (("thesis_landing", "retrieval landings"),
                          ("thesis_mission", "whole missions")):
        r = trial_rows.get(folder)
        if r is None:
            out.append(Claim("precision_landing", "7.1 (trial)", "the thesis "
                             "controllers land on the capsule precisely",
                             None, f"{label}: campaign not run (see the trial "
                             "section for its command)", variant=label))
            continue
        s = r["raw"]
        v = {"inside_zone_ci_low": s["inside_zone"]["ci_low"],
             "crashes": s["crashes"]["successes"],
             "touchdown_p95": r["p95"]}
        out.append(Claim("precision_landing", "7.1 (trial)", "the thesis "
                         "controllers land on the capsule precisely", v,
                         f"{label}, n = {r['n']} ({r['source']}): inside "
                         f"{r['inside']}, crashes {r['crashes']}, landing "
                         f"error P50/P95/max {r['error']} m, touchdown P95 "
                         f"{fmt(r['p95'])} m/s", variant=label))
    return out
