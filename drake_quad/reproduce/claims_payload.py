"""Capsule handling (Sections 6.3.3, 6.4.2, 6.6.1): the drop at t = 5 s
while hovering at 5 m and the pick-up from the skids, flown by backstepping
(its model keeps the mass it was built with) and by ADRC.

The backstepping altitude offset after a mass change is the closed form of
``closed_forms.backstepping_altitude_offset`` (docs/closed_forms.md); the
run must give it to within the residual of the error dynamics' slow mode at
the start of the averaging window (the expected numerical error), not to a
band.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from drake_quad.control import BacksteppingGains
from drake_quad.experiments import plant_config
from drake_quad.reproduce import runs
from drake_quad.reproduce.claim import Claim, fmt, register
from drake_quad.reproduce.closed_forms import backstepping_altitude_offset
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase

# [m] back on the set-point: within ten times the 1 mm the vehicle holds
# before the drop (the kink of Fig 6.20 is then visible).
RECOVERED = 0.01
# [m] the hover error before the drop.
HELD = 0.001
# [m] a lift-off: the skids 5 cm (a third of the skid height) off the ground.
LIFT = 0.05
# [s] the averaging window at the end of each run.
WINDOW = 1.0

_KINK = ThesisPhrase(
    "There is a kink at $t = 5$ s and the quadrotor-manipulator doesn't "
    "recover tracking the appropriate set-point", "6.3.3", 2188)
_WEAKER = ThesisPhrase(
    "it does not fully recover to the desired states as observed in Section "
    "6.3.3", "6.6.1", 2522)

DROP = register("bs_drop_kink", Rule(
    _KINK,
    agree=(Bound("error_before_drop", "<=", HELD, "m"),
           Bound("departure_after_drop", ">=", RECOVERED, "m"),
           Bound("late_offset", ">=", RECOVERED, "m")),
    partly=((Bound("error_before_drop", "<=", HELD, "m"),
             Bound("departure_after_drop", ">=", RECOVERED, "m")),),
    interval="the whole run of Fig 6.20: [drop - 1 s, drop) held, [drop, "
             "drop + 1 s] the kink, the last 1 s the offset",
    why="1 mm: the hover before the drop; 1 cm: ten times it",
    echoes=(ThesisPhrase("The effect was noticeable on the altitude dynamics "
                         "as a kink in altitude at $t = 5$ s", "6.3.3",
                         2176),)))
CLOSED_FORM = register("payload_offset_closed_form", Rule(
    ThesisPhrase("The quadrotor mass changes from 1.8 to 2kg and the "
                 "inertial properties change too after $t = 1$ s", "6.3.3",
                 2192),
    agree=(Bound("drop_error_in_tolerances", "<=", 1.0),
           Bound("pickup_error_in_tolerances", "<=", 1.0)),
    interval="the mean of z - z_r over the last 1 s of each run",
    why="|measured / closed form - 1| over the tolerance: the slow mode's "
        "share of the step response left at the window's start, "
        "|s2 e^(s1 tau) - s1 e^(s2 tau)| / |s2 - s1| (s1, s2 the roots of "
        "s^2 + (p7 + p8) s + p7 p8 + 1, tau the time since the mass "
        "changed), plus 1e-9 for rounding"))
ADRC = register("adrc_payload_compensated", Rule(
    ThesisPhrase("The effect of sensor capsule drop and pick up is totally "
                 "compensated in the system dynamics", "6.4.2", 2374),
    agree=(Bound("adrc_drop_offset", "<=", RECOVERED, "m"),
           Bound("adrc_pickup_offset", "<=", RECOVERED, "m")),
    partly=((Bound("adrc_drop_offset", "<=", RECOVERED, "m"),),
            (Bound("adrc_pickup_offset", "<=", RECOVERED, "m"),)),
    interval="|mean(z - z_r)| over the last 1 s of the drop and of the "
             "pick-up run",
    why="both halves: drop and pick-up; 1 cm as for the backstepping kink"))
WEAKER = register("bs_weaker_than_adrc", Rule(
    ThesisPhrase("In terms of disturbance handling, the backstepping "
                 "controller is weaker than the ADRC controller", "6.6.1",
                 2522),
    agree=(Bound("bs_drop_offset", ">=", RECOVERED, "m"),
           Bound("bs_pickup_offset", ">=", RECOVERED, "m"),
           Bound("adrc_over_bs_drop", "<", 1.0),
           Bound("adrc_over_bs_pickup", "<", 1.0)),
    interval="|mean(z - z_r)| over the last 1 s of the drop and pick-up "
             "runs", why="both controllers on the same two runs",
    echoes=(_WEAKER,)))
LIFTOFF = register("bs_pickup_liftoff", Rule(
    ThesisPhrase("the backstepping controller works very well to overcome "
                 "ground effect at initial height 0.15m of the landing skids "
                 "and the force coupling", "6.3.3", 2206),
    agree=(Bound("liftoff_time", "<", 1.0, "s"),
           Bound("min_skid_clearance", ">=", -0.005, "m")),
    interval="the whole run of Figs 6.22-6.23",
    why="lift-off (skids 5 cm up) while Eq 6.1's 0.98 N acts (t < 1 s); "
        "never pressed more than 5 mm into the ground"))


def event_run(event: str, controller: str, quick: bool):
    """(scenario, log) of the drop ("drop") or pick-up ("pickup") run."""
    dur = 5.0 if quick else None
    if event == "drop":
        extra = ", payload: {drop_time: 2.0}" if quick else ""
        return runs.run("capsule_drop", "{controller: {type: %s}%s}"
                        % (controller, extra), duration=dur)
    return runs.run("capsule_pickup", "{controller: {type: %s}}"
                    % controller, duration=dur)


def _runs(quick: bool):
    return {(ev, c): event_run(ev, c, quick)
            for ev in ("drop", "pickup") for c in ("backstepping", "adrc")}


def late_offset(log, window: float = WINDOW) -> float:
    """[m] mean(z - z_r) over the last ``window`` seconds."""
    k = log.t >= log.t[-1] - window
    return float(np.mean(log.channel("state", "z")[k]
                         - log.reference_value("z")[k]))


def step_residual(pa: float, pb: float, tau: float) -> float:
    """Share of a step response of the error dynamics e'' + (pa + pb) e' +
    (pa pb + 1) e = d still to come after ``tau`` seconds (real roots)."""
    s1, s2 = sorted(np.roots([1.0, pa + pb, pa * pb + 1.0]).real,
                    reverse=True)
    return float(abs(s2 * math.exp(s1 * tau) - s1 * math.exp(s2 * tau))
                 / abs(s2 - s1))


def _closed_form(s, event: str, gains: BacksteppingGains):
    cfg = plant_config(s)
    before, after = ((cfg.mass(True), cfg.mass(False)) if event == "drop"
                     else (cfg.mass(False), cfg.mass(True)))
    return backstepping_altitude_offset(
        gravity=cfg.quad.gravity, plant_mass=after, model_mass=before,
        pa=gains.p7, pb=gains.p8)


@functools.lru_cache(maxsize=2)
def payload_claims(quick: bool) -> tuple:
    r = _runs(quick)
    gains = BacksteppingGains()
    off = {k: late_offset(log) for k, (_, log) in r.items()}
    s_drop, bs_drop = r["drop", "backstepping"]
    s_pick, bs_pick = r["pickup", "backstepping"]
    t_drop = s_drop.payload.drop_time
    t, z = bs_drop.t, bs_drop.channel("state", "z")
    e = z - bs_drop.reference_value("z")
    held = (t >= t_drop - 1.0) & (t < t_drop)
    kink = (t >= t_drop) & (t <= t_drop + 1.0)
    drop_v = {"error_before_drop": float(np.max(np.abs(e[held]))),
              "departure_after_drop": float(np.max(np.abs(e[kink]))),
              "late_offset": abs(off["drop", "backstepping"])}
    cf = {"drop": _closed_form(s_drop, "drop", gains),
          "pickup": _closed_form(s_pick, "pickup", gains)}
    events = {"drop": t_drop, "pickup": s_pick.payload.attach_time}
    tol, err = {}, {}
    for ev, log in (("drop", bs_drop), ("pickup", bs_pick)):
        tau = log.t[-1] - WINDOW - events[ev]
        tol[ev] = step_residual(gains.p7, gains.p8, tau) + 1e-9
        err[ev] = abs(off[ev, "backstepping"] / cf[ev] - 1.0)
    cf_v = {"drop_error_in_tolerances": err["drop"] / tol["drop"],
            "pickup_error_in_tolerances": err["pickup"] / tol["pickup"]}
    adrc_v = {"adrc_drop_offset": abs(off["drop", "adrc"]),
              "adrc_pickup_offset": abs(off["pickup", "adrc"])}
    bs = {ev: abs(off[ev, "backstepping"]) for ev in ("drop", "pickup")}
    weaker_v = {"bs_drop_offset": bs["drop"], "bs_pickup_offset":
                bs["pickup"],
                "adrc_over_bs_drop": abs(off["drop", "adrc"]) / bs["drop"],
                "adrc_over_bs_pickup": abs(off["pickup", "adrc"])
                / bs["pickup"]}
    skid = plant_config(s_pick).quad.skid_height
    zp = bs_pick.channel("state", "z")
    up = np.flatnonzero(zp > skid + LIFT)
    lift_v = {"liftoff_time": float(bs_pick.t[up[0]]) if up.size
              else math.inf,
              "min_skid_clearance": float(np.min(zp) - skid)}
    offsets = (f"backstepping drop {fmt(off['drop', 'backstepping'], '.4g')}"
               f" m, pick-up {fmt(off['pickup', 'backstepping'], '.4g')} m; "
               f"ADRC drop {fmt(off['drop', 'adrc'], '.2g')} m, pick-up "
               f"{fmt(off['pickup', 'adrc'], '.2g')} m")
    return (
        Claim("bs_drop_kink", "6.3.3 (Figs 6.20-6.21)", "dropping the capsule "
              "leaves a kink and an altitude that does not recover", drop_v,
              f"backstepping, drop at {fmt(t_drop)} s: |z - 5| <= "
              f"{fmt(drop_v['error_before_drop'])} m before, up to "
              f"{fmt(drop_v['departure_after_drop'])} m in the next 1 s, "
              f"offset {fmt(off['drop', 'backstepping'], '.4g')} m at the end"),
        Claim("payload_offset_closed_form", "6.3.3 (Figs 6.20, 6.22)",
              "the offset that stays is the unmodelled mass's: -g (m/m_model "
              "- 1)/(p7 p8 + 1)", cf_v,
              f"drop: {fmt(off['drop', 'backstepping'], '.6g')} m measured, "
              f"{fmt(cf['drop'], '.6g')} m closed form (tolerance "
              f"{fmt(tol['drop'], '.2g')}); pick-up: "
              f"{fmt(off['pickup', 'backstepping'], '.6g')} m, "
              f"{fmt(cf['pickup'], '.6g')} m (tolerance "
              f"{fmt(tol['pickup'], '.2g')})"),
        Claim("adrc_payload_compensated", "6.4.2", "ADRC compensates the "
              "capsule drop and the pick-up", adrc_v, offsets),
        Claim("bs_weaker_than_adrc", "6.6.1 (Section 6.3.3's runs)",
              "backstepping handles the payload disturbance worse than ADRC "
              "and does not fully recover", weaker_v, offsets),
        Claim("bs_pickup_liftoff", "6.3.3 (Figs 6.22-6.23)", "backstepping "
              "lifts off from the skids against ground effect and Eq 6.1's "
              "coupling", lift_v,
              f"skids {LIFT:g} m up at {fmt(lift_v['liftoff_time'])} s; "
              f"lowest clearance {fmt(lift_v['min_skid_clearance'])} m; G at "
              f"the start {fmt(float(bs_pick['ground_effect'][0, 0]))}"),
    )
