"""Section 6.6's comparisons of the three controllers, Section 4.6's tuning
and Chapter 7's trajectory-optimisation claim, each measured:

- model knowledge: the plant 25 % heavier and with 25 % more inertia than
  the model both controllers are built with (the 0.4 kg of arm and capsule
  of Tables 6.1/6.5 on the 1.6 kg quadrotor, unknown to the controller);
- sensors: the four rate sensors (phi', theta', psi', z') corrupted by
  noise of std 1 (rad/s, m/s) held 1 ms; a controller that does not read
  them flies the same trajectory;
- the extended state: the ESO's states and the cost of a run against
  backstepping's;
- trajectory optimisation offline: each channel's solve time against the
  controllers' 1 ms period;
- the tuning of Section 4.6 (diagrams/tune_altitude_backstepping.yaml:
  SQP from gains that violate the step-response bounds).
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from drake_quad.experiments import diagrams_dir
from drake_quad.planning.tracking import simulate_tracking
from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.quadrotor import PlantConfig
from drake_quad.reproduce import runs
from drake_quad.reproduce import trajopt_figures as tf
from drake_quad.reproduce.claim import Claim, fmt, register
from drake_quad.reproduce.claims_payload import RECOVERED, late_offset
from drake_quad.reproduce.claims_tracking import (
    _settle_bounds, channel_settling, run_complete)
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase

# [-] plant / model factor of the mismatch runs (mass and every inertia).
MISMATCH = 1.25
# [s] the controllers' sample period (1 kHz, diagrams/*.yaml).
CONTROL_PERIOD = 1e-3
_RATE_NOISE = ("{noise: {sigma: {z: 0.0, phidot: 1.0, thetadot: 1.0, "
               "psidot: 1.0, zdot: 1.0}, sampling_interval: 0.001}}")
_S661, _S662, _S663 = "6.6.1", "6.6.2", "6.6.3"

NEEDS_MODEL = register("bs_needs_model", Rule(
    ThesisPhrase("The backstepping controller requires good knowledge of "
                 "model and parameters", _S661, 2522),
    agree=(Bound("bs_offset_mismatched", ">=", RECOVERED, "m"),),
    interval="|mean(z - z_r)| over the last 1 s of the mismatched run",
    why="1 cm, the payload claims' 'recovered'",
    echoes=(ThesisPhrase("it requires explicit information about the system "
                         "parameters", "7.1", 2604),)))
LITTLE_MODEL = register("adrc_little_model", Rule(
    ThesisPhrase("it requires very little knowledge of plant model and "
                 "parameters", _S662, 2526),
    agree=(Bound("adrc_offset_mismatched", "<", RECOVERED, "m"),)
    + _settle_bounds(("z", "psi"), 5.0) + _settle_bounds(("x", "y"), 10.0),
    partly=((Bound("adrc_offset_mismatched", "<", RECOVERED, "m"),),),
    interval="the whole 20 s mismatched run (settling) and its last 1 s "
             "(offset)",
    why="the tracking rule of Section 6.4.1 on the mismatched plant",
    echoes=(ThesisPhrase("requires minimal information of the plant "
                         "dynamics", "7.1", 2604),)))
SENSORS = register("adrc_fewer_sensors", Rule(
    ThesisPhrase("As a result, the ADRC requires lesser number of sensors",
                 _S662, 2526),
    agree=(Bound("adrc_change_with_rate_noise", "<=", 1e-9),
           Bound("bs_change_with_rate_noise", ">=", RECOVERED)),
    interval="the largest |state difference| over the run (6 s) against the "
             "same run with clean rates",
    why="1e-9: rounding; ADRC reads 8 of the 12 states (its ESO gives the "
        "four rates), backstepping's full state feedback all 12",
    echoes=(ThesisPhrase("the backstepping controller requires more sensors "
                         "for full state feedback", _S661, 2522),
            ThesisPhrase("requires lesser number of sensors for operation",
                         "7.1", 2604))))
HARDWARE = register("adrc_extended_state_cost", Rule(
    ThesisPhrase("requires good hardware to solve the high number of "
                 "differential equations introduced by the concept of "
                 "\u2018extended state\u2019", _S662, 2526),
    agree=(Bound("extra_states", ">=", 12),
           Bound("adrc_over_bs_run_cost", ">=", 2.0)),
    partly=((Bound("extra_states", ">=", 12),),),
    interval="the controllers' states and the wall time of the 20 s runs of "
             "Sections 6.3.1 and 6.4.1 on this machine",
    why="3 states per channel x 4 channels; 'good hardware': at least twice "
        "backstepping's cost"))
OFFLINE = register("trajopt_offline", Rule(
    ThesisPhrase("In essence, the trajectory optimization controller "
                 "requires powerful processors and is computationally "
                 "tasking to implement", _S663, 2532),
    agree=(Bound("fastest_solve_in_periods", ">=", 100.0),),
    partly=((Bound("fastest_solve_in_periods", ">=", 1.0),),),
    interval="the four channel solves of Figs 6.60-6.67 (wall time)",
    why="periods of the 1 kHz controllers: >= 1 cannot run in the loop "
        "(offline), >= 100 (0.1 s) is computationally tasking",
    echoes=(ThesisPhrase("The trajectory optimization controller is "
                         "generated offline", _S663, 2530),)))
DISTURBANCE = register("trajopt_not_posed_for_disturbance", Rule(
    ThesisPhrase("not properly posed for handling disturbances and "
                 "multi-phase dynamics", "7.1", 2606),
    agree=(Bound("open_loop_error_disturbed", ">", 0.1, "m"),
           Bound("open_loop_error_nominal", "<", 1e-3, "m")),
    interval="the final altitude error of the optimised trajectory played "
             "open loop",
    why="0.1 m = 2 % of the 5 m climb; 1e-3 m: the trajectory itself "
        "reaches its goal; multi-phase dynamics are not flown",
    echoes=(ThesisPhrase("The method used requires a good plant model",
                         "7.1", 2606),)))
TUNING = register("sqp_tuning", Rule(
    ThesisPhrase("Gradient Descent-Sequential Quadratic Programming was used "
                 "to optimize the controller parameters", "4.6", 1711),
    agree=(Bound("initial_worst_margin", "<", 0.0),
           Bound("final_worst_margin", ">=", -1e-6),
           Bound("bounds_met", "==", True)),
    interval="every sample of the step response and its U1 (the "
             "piecewise-linear bounds)",
    why="margins normalised by the step (response) or the effort bound; "
        "from gains that violate the bounds to gains that meet them (to "
        "the tuner's own 1e-6)",
    echoes=(ThesisPhrase("Application of Gradient Descent Sequential "
                         "Quadratic Programming optimization to tune "
                         "controller parameters", "7.2", 2614),)))


def _mismatch_text():
    q = QuadrotorParams()
    f = MISMATCH
    return ("{plant: {quad: {mass: %r, Ixx: %r, Iyy: %r, Izz: %r}}}"
            % (q.mass * f, q.Ixx * f, q.Iyy * f, q.Izz * f))


@functools.lru_cache(maxsize=2)
def model_claims(quick: bool) -> tuple:
    dur = 6.0 if quick else None
    text = _mismatch_text()
    _, bs = runs.run("backstepping_plant_a", text, duration=dur,
                     controller_model="nominal")
    _, ad = runs.run("adrc_plant_a", text, duration=dur,
                     controller_model="nominal")
    _, ad0 = runs.run("adrc_plant_a", duration=dur)
    bs_off = abs(late_offset(bs)) if run_complete(bs) else float("nan")
    ad_v = channel_settling(ad, ("z", "psi", "x", "y"))
    ad_v["adrc_offset_mismatched"] = (abs(late_offset(ad))
                                      if run_complete(ad) else float("nan"))
    where = (f"plant mass and inertia x{MISMATCH:g} (mass "
             f"{fmt(QuadrotorParams().mass * MISMATCH)} kg), controllers "
             f"built with Table 6.1")
    return (
        Claim("bs_needs_model", "6.6.1 (model mismatch)", "backstepping "
              "needs the model's mass and inertia", {"bs_offset_mismatched":
                                                     bs_off},
              f"{where}: backstepping_plant_a ends {fmt(bs_off)} m off z_r"),
        Claim("adrc_little_model", "6.6.2 (model mismatch)", "ADRC tracks "
              "with little knowledge of the model", ad_v,
              f"{where}: adrc_plant_a ends {fmt(ad_v['adrc_offset_mismatched'])}"
              f" m off z_r (nominal plant: {fmt(abs(late_offset(ad0)))} m); "
              "2 % settling " + ", ".join(
                  f"{c} {fmt(ad_v['settling_' + c])} s"
                  for c in ("z", "psi", "x", "y"))))


def _state_change(clean, noisy) -> float:
    """max |state difference| over the time both runs flew (a run the
    guard stopped is compared up to its stop)."""
    n = min(len(clean.t), len(noisy.t))
    return float(np.max(np.abs(noisy["state"][:n] - clean["state"][:n])))


@functools.lru_cache(maxsize=2)
def sensor_claim(quick: bool) -> Claim:
    dur = 6.0
    ch = {}
    fault = {}
    for c, name in (("adrc", "adrc_plant_a"), ("bs", "backstepping_plant_a")):
        _, clean = runs.run(name, duration=dur)
        _, noisy = runs.run(name, _RATE_NOISE, duration=dur)
        ch[c] = _state_change(clean, noisy)
        fault[c] = noisy.meta.get("fault")
    v = {"adrc_change_with_rate_noise": ch["adrc"],
         "bs_change_with_rate_noise": ch["bs"]}
    return Claim("adrc_fewer_sensors", "6.6.1-6.6.2 (sensors)", "ADRC needs "
                 "fewer sensors than backstepping's full state feedback", v,
                 f"rates phi', theta', psi', z' with noise of std 1 held 1 ms "
                 f"({dur:g} s runs): ADRC's states change by "
                 f"{fmt(ch['adrc'])}; backstepping's by {fmt(ch['bs'])}"
                 + (f" (stopped: {fault['bs']})" if fault["bs"] else ""))


def eso_states() -> int:
    """The ESO's states (Eq 4.66): three per channel it observes."""
    from drake_quad.control import AdrcGains
    from drake_quad.control.eso import eso_matrices
    return int(eso_matrices(AdrcGains())[0].shape[0])


@functools.lru_cache(maxsize=2)
def hardware_claim(quick: bool) -> Claim:
    dur = 6.0 if quick else None
    _, bs = runs.run("backstepping_plant_a", duration=dur)
    _, ad = runs.run("adrc_plant_a", duration=dur)
    n = eso_states()
    cost = ad.meta["wall_time"] / max(bs.meta["wall_time"], 1e-9)
    return Claim("adrc_extended_state_cost", "6.6.2 (extended state)",
                 "the ESO adds many differential equations that need good "
                 "hardware", {"extra_states": n,
                              "adrc_over_bs_run_cost": cost},
                 f"ESO states (Eq 4.66, phi, theta, psi, z): {n}; "
                 f"backstepping: none; run wall time ADRC "
                 f"{fmt(ad.meta['wall_time'])} s, backstepping "
                 f"{fmt(bs.meta['wall_time'])} s")


@functools.lru_cache(maxsize=2)
def offline_claim(quick: bool) -> Claim:
    sols = tf.solutions(quick)
    times = {ch: r.solve_time for ch, r in sols.items()}
    fastest = min(times.values())
    return Claim("trajopt_offline", "6.6.3 (solve times)", "trajectory "
                 "optimisation is solved offline and is computationally "
                 "heavy", {"fastest_solve_in_periods": fastest /
                           CONTROL_PERIOD},
                 "solve time " + ", ".join(f"{ch} {fmt(t)} s"
                                           for ch, t in times.items())
                 + f" ({sols['altitude'].solver_description}; "
                 f"{sols['altitude'].num_segments} segments) against the "
                 f"controllers' {CONTROL_PERIOD * 1e3:g} ms period")


@functools.lru_cache(maxsize=2)
def disturbance_claim(quick: bool) -> Claim:
    r = tf.solutions(quick)["altitude"]
    q = QuadrotorParams()
    err = {}
    for mf in (1.0, 1.05):
        cfg = PlantConfig(model="A", ground_contact=False,
                          quad=dataclasses.replace(q, mass=q.mass * mf))
        for mode in ("open_loop", "lqr"):
            err[mf, mode] = simulate_tracking(r, mode=mode,
                                              config=cfg)["final_error"]
    return Claim("trajopt_not_posed_for_disturbance", "6.5 / Chapter 7",
                 "the optimised trajectory needs a good model and is not "
                 "posed for disturbances",
                 {"open_loop_error_disturbed": err[1.05, "open_loop"],
                  "open_loop_error_nominal": err[1.0, "open_loop"]},
                 f"altitude trajectory (T = {fmt(r.final_time)} s) open loop:"
                 f" final error {fmt(err[1.0, 'open_loop'])} m as planned, "
                 f"{fmt(err[1.05, 'open_loop'])} m with 5 % more mass; "
                 f"time-varying LQR around it {fmt(err[1.05, 'lqr'])} m")


@functools.lru_cache(maxsize=2)
def tuning_claim(quick: bool) -> Claim:
    from drake_quad.campaigns.runner import CampaignPool
    from drake_quad.campaigns.tune_scenario import load_tuning_problem
    from drake_quad.campaigns.tuning import response_margins, tune
    path = diagrams_dir() / "tune_altitude_backstepping.yaml"
    if quick:
        return Claim("sqp_tuning", "4.6 / 7.2 (diagrams/tune_altitude_"
                     "backstepping.yaml)", "SQP tunes the gains to meet the "
                     "piecewise-linear response bounds", None,
                     "not run in the quick report (about 45 simulations in "
                     "two worker processes): `drake-quad tune "
                     "diagrams/tune_altitude_backstepping.yaml`")
    problem = load_tuning_problem(path)
    with CampaignPool(workers=problem.workers) as pool:
        res = tune(problem, pool=pool)
    # The worst margin of every bound, recomputed from the responses at
    # the initial and at the returned gains.
    worst = {}
    for k, r in (("initial", res.initial_response),
                 ("final", res.final_response)):
        worst[k] = (float("nan") if r.get("failure") else float(np.min(
            response_margins(problem, r["t"], r["y"], r["u"])[1])))
    v = {"initial_worst_margin": worst["initial"],
         "final_worst_margin": worst["final"],
         "bounds_met": bool(res.success)}
    return Claim("sqp_tuning", "4.6 / 7.2 (diagrams/tune_altitude_"
                 "backstepping.yaml)", "SQP tunes the gains to meet the "
                 "piecewise-linear response bounds", v,
                 "p7, p8 from " + ", ".join(
                     f"{k} {fmt(x)}" for k, x in res.initial_gains.items()
                     if k in ("p7", "p8"))
                 + " to " + ", ".join(f"{k} {fmt(x)}" for k, x in
                                      res.gains.items() if k in ("p7", "p8"))
                 + f" in {res.iterations} iterations ({res.simulations} "
                 f"simulations, {fmt(res.wall_time)} s); {res.solver_message}"
                 "; Table 6.2: p7 2.54, p8 5.49")


def all_comparison_claims(quick: bool) -> list:
    return [*model_claims(quick), sensor_claim(quick), hardware_claim(quick),
            tf.optimal_claim(quick), offline_claim(quick),
            disturbance_claim(quick), tuning_claim(quick)]
