"""Claims of Sections 6.2-6.4.2 and 6.4.4 on tracking and disturbance
estimation, each from the whole run of its diagrams/ scenario (the interval
its figures show).

Settling is measured against a band of 2 % of each channel's step (the
usual step-response band; psi: 2 % of 5 deg = 0.1 deg) over the whole run:
the last time the error is outside the band.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from drake_quad.control import AdrcGains
from drake_quad.reproduce import runs
from drake_quad.reproduce.claim import Claim, fmt, register
from drake_quad.reproduce.closed_forms import eso_disturbance_lag
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase

# [s] full-run durations of the scenarios (diagrams/*.yaml) and the
# shortened ones of the quick report.
QUICK_DURATION = 6.0
# [-] settling band: 2 % of the step.
BAND = 0.02
# [rad/s] the thesis wind's frequency n (Section 6.4.2).
WIND_FREQUENCY = 2.0
# [-] the ESO follows the wind if it misses at most this fraction of it.
WIND_LAG = 0.2

_S631 = ThesisPhrase(
    "The tracking ability of the optimized controller is very good",
    "6.3.1", 2126)
_S71_BS = ThesisPhrase(
    "The backstepping controller works well with optimized parameters",
    "7.1", 2604)
_TRACK_WHY = ("settling = last time outside 2 % of the step over the whole "
              "20 s run the figures show; 5 s is a quarter of it, 10 s half")


def _settle_bounds(channels, limit):
    return tuple(Bound(f"settling_{c}", "<=", limit, "s") for c in channels)


BS_PLANT_A = register("bs_plant_a_tracking", Rule(
    _S631, agree=_settle_bounds(("z", "psi"), 5.0),
    interval="the whole run of Figs 6.2-6.11 (0-20 s)", why=_TRACK_WHY,
    echoes=(_S71_BS,)))
BS_XY = register("bs_xy_by_attitude", Rule(
    ThesisPhrase("the stabilizing controller presented in Section 4.2.3 is "
                 "sufficient to drive the quadrotor to the required $x - "
                 "y$ states", "6.3.1", 2126),
    agree=_settle_bounds(("x", "y"), 10.0),
    interval="the whole run of Figs 6.6-6.7 (0-20 s)", why=_TRACK_WHY))
BS_PLANT_B = register("bs_plant_b_tracking", Rule(
    ThesisPhrase("The optimized controller works well in tracking the "
                 "set-points", "6.3.2", 2172),
    agree=(_settle_bounds(("z", "psi"), 5.0)
           + _settle_bounds(("x", "y"), 10.0)),
    partly=(_settle_bounds(("z", "psi"), 5.0),),
    interval="the whole run of Figs 6.12-6.19 (0-20 s)", why=_TRACK_WHY,
    echoes=(ThesisPhrase(
        "Application of Backstepping control to a quadrotor-manipulator "
        "system in the presence of aerodynamic disturbances and dynamic "
        "couplings", "7.2", 2611),)))
ADRC_PLANT_A = register("adrc_plant_a_tracking", Rule(
    ThesisPhrase("It is verified that the control of the roll and pitch "
                 "angles is necessary for the control of the $x - y$ "
                 "translation", "6.4.1", 2236),
    agree=(_settle_bounds(("z", "psi"), 5.0)
           + _settle_bounds(("x", "y"), 10.0)),
    partly=(_settle_bounds(("z", "psi"), 5.0),),
    interval="the whole run of Figs 6.24-6.37 (0-20 s)", why=_TRACK_WHY))
ADRC_PLANT_B = register("adrc_plant_b_tracking", Rule(
    ThesisPhrase("enabled good tracking and disturbance free performance of "
                 "the quadrotor states", "6.4.2", 2374),
    agree=(_settle_bounds(("z", "psi"), 5.0)
           + _settle_bounds(("x", "y"), 10.0)),
    partly=(_settle_bounds(("z",), 5.0) + _settle_bounds(("x", "y"), 10.0),),
    interval="the whole run of Figs 6.38-6.49 (0-20 s)", why=_TRACK_WHY,
    echoes=(ThesisPhrase(
        "Application of Active disturbance rejection control to a "
        "quadrotor-manipulator system with aerodynamic disturbances and "
        "dynamic couplings", "7.2", 2612),)))

ATTITUDE = register("attitude_5deg", Rule(
    ThesisPhrase("roll, pitch and yaw angles of 5° are to be tracked by the "
                 "rotational subsystems", "6.2", 2030),
    agree=_settle_bounds(("phi", "theta"), 4.0),
    interval="the whole run of diagrams/attitude_5deg.yaml (0-4 s)",
    why="2 % of 5 deg = 0.1 deg; the position loop is off so the 5 deg "
        "are set-points"))

GRAVITY = register("adrc_altitude_gravity", Rule(
    ThesisPhrase("It is clear from the equations of motion that this "
                 "disturbance is equivalent to the effect of gravity",
                 "6.4.1", 2308),
    agree=(Bound("max_true_minus_g_unsaturated", "<=", 1e-6, "m/s^2"),
           Bound("estimate_minus_g_late", "<=", 0.0981, "m/s^2")),
    partly=((Bound("max_true_minus_g_unsaturated", "<=", 1e-6, "m/s^2"),),),
    interval="every sample of the 20 s run with no rotor at a limit (true "
             "F_z + g) and t >= 4.4 s (the estimate: the ESO's slowest "
             "pole -1.04 rad/s leaves 1 % of its start-up by then)",
    why="1e-6: rounding of the logged signals; 0.0981 = 1 % of g"))

# [rad/s^2] an estimate this small is zero: a constant yaw disturbance of
# 0.01 moves yaw by 0.01 / k1_psi = 1.4e-4 rad (0.008 deg) at Table 6.3's
# k1_psi = 69.8, below what the figure can show.
YAW_ZERO = 0.01
YAW = register("adrc_yaw_zero", Rule(
    ThesisPhrase("The total estimated disturbance in Figure 6.34 is zero "
                 "because $a_5 = (I_{xx} - I_{yy})/I_{zz} = 0$", "6.4.1",
                 2308),
    agree=(Bound("abs_a5_table", "<=", 1e-12),
           Bound("max_yaw_estimate_table", "<=", YAW_ZERO, "rad/s^2")),
    partly=((Bound("max_yaw_estimate_equal_inertia", "<=", YAW_ZERO,
                   "rad/s^2"),),),
    interval="the whole run of Fig 6.34 (0-20 s, start-up included)",
    why="0.01 rad/s^2 moves yaw by 0.008 deg at k1_psi = 69.8; partly: "
        "the reason holds (a5 = 0 gives a zero estimate) but Table 6.1's "
        "I_xx != I_yy"))

WIND_FOLLOW = register("eso_follows_wind", Rule(
    ThesisPhrase("This can be observed in the estimation of total "
                 "disturbance of Figure 6.39", "6.4.2", 2374),
    agree=(Bound("lag_closed_form", "<=", WIND_LAG),
           Bound("lag_measured_z", "<=", WIND_LAG)),
    partly=((Bound("lag_closed_form", "<=", 0.5),
             Bound("lag_measured_z", "<=", 0.5)),),
    interval="the 2 rad/s component of F^_z - F_z and F_z fitted over t "
             ">= 4.4 s to the end of the 20 s run (closed form: the Eq "
             "4.66 ESO's |1 - H(j n)|)",
    why="the estimate within 20 % of the wind; partly within 50 %"))
WIND_ATTENUATION = register("adrc_wind_attenuation", Rule(
    ThesisPhrase("The controller was able to attenuate sinusoidal wind "
                 "disturbance", "6.4.2", 2374),
    agree=(Bound("max_amplitude_ratio", "<", 1.0),),
    interval="the 2 rad/s component of z, x and y's error fitted over the "
             "second half of the 20 s run (t >= 10 s: after the 5 m steps "
             "have settled, x by 7.1 s, y by 9.0 s)",
    why="ratio to beta / n^2, the amplitude the wind's beta = 0.25 m/s^2 "
        "at n = 2 rad/s gives a body nothing holds: < 1 is attenuation"))
ARM = register("arm_extends", Rule(
    ThesisPhrase("The end-effector is extended by 10 cm", "6.4.4", 2436),
    agree=(Bound("final_extension_error", "<=", 0.002, "m"),
           Bound("max_extension", "<=", 0.15, "m")),
    interval="the whole run of Figs 6.57-6.59",
    why="2 % of the 10 cm; 0.15 m is the arm's stroke"))


def settling_time(t, err, band: float) -> float:
    """[s] the last time |err| is outside ``band`` (0: never); inf if it
    is outside at the end (not settled within the run)."""
    out = np.flatnonzero(np.abs(err) > band)
    if out.size and out[-1] == len(err) - 1:
        return math.inf
    return float(t[out[-1]]) if out.size else 0.0


def run_complete(log) -> bool:
    """The run reached its duration with finite states (no guard fault)."""
    return (log.meta.get("fault") is None
            and bool(np.all(np.isfinite(log["state"]))))


def channel_settling(log, channels) -> dict:
    """{"settling_c": s} with the band 2 % of each channel's step; nan for
    every channel of a run that stopped early or diverged."""
    out = {}
    for c in channels:
        if not run_complete(log):
            out[f"settling_{c}"] = math.nan
            continue
        r, y = log.reference_value(c), log.channel("state", c)
        band = BAND * max(abs(float(r[-1] - y[0])), 1e-9)
        out[f"settling_{c}"] = settling_time(log.t, r - y, band)
    return out


def _duration(quick):
    return QUICK_DURATION if quick else None


def tracking_run(name: str, quick: bool):
    """(scenario, log) of a tracking scenario as the claims read it."""
    return runs.run(name, duration=_duration(quick))


def _tracking_claim(key, name, section, claim, channels, quick):
    s, log = tracking_run(name, quick)
    v = channel_settling(log, channels)
    return Claim(key, section, claim, v,
                 f"diagrams/{name}.yaml ({fmt(s.duration)} s): 2 % settling "
                 + ", ".join(f"{c} {fmt(v['settling_' + c])} s"
                             for c in channels))


@functools.lru_cache(maxsize=2)
def tracking_claims(quick: bool) -> tuple:
    return (
        _tracking_claim("bs_plant_a_tracking", "backstepping_plant_a",
                        "6.3.1 (Figs 6.2, 6.5)", "backstepping tracks z = 5 m "
                        "and yaw 5 deg", ("z", "psi"), quick),
        _tracking_claim("bs_xy_by_attitude", "backstepping_plant_a",
                        "6.3.1 (Figs 6.3-6.4, 6.6-6.7)", "roll/pitch control "
                        "drives x and y to 5 m", ("x", "y"), quick),
        _tracking_claim("bs_plant_b_tracking", "backstepping_plant_b",
                        "6.3.2 (Figs 6.12-6.19)", "backstepping on Plant B "
                        "tracks the set-points", ("z", "psi", "x", "y"),
                        quick),
        _tracking_claim("adrc_plant_a_tracking", "adrc_plant_a",
                        "6.4.1 (Figs 6.24-6.37)", "ADRC tracks every channel "
                        "(x, y through roll and pitch)",
                        ("z", "psi", "x", "y"), quick),
        _tracking_claim("adrc_plant_b_tracking", "adrc_plant_b_wind",
                        "6.4.2 (Figs 6.38-6.49)", "ADRC tracks every channel "
                        "on Plant B in the wind", ("z", "psi", "x", "y"),
                        quick))


@functools.lru_cache(maxsize=2)
def attitude_claims(quick: bool) -> tuple:
    out = []
    for c in ("backstepping", "adrc"):
        s, log = runs.run("attitude_5deg",
                          "{controller: {type: %s}}" % c)
        v = channel_settling(log, ("phi", "theta"))
        out.append(Claim(
            "attitude_5deg", "6.2 (roll/pitch 5 deg)", "the roll and pitch "
            "references of 5 deg are tracked", v,
            f"diagrams/attitude_5deg.yaml with {c}: 2 % settling phi "
            f"{fmt(v['settling_phi'])} s, theta {fmt(v['settling_theta'])} s",
            variant=c))
    return tuple(out)


def _late(t, gains=AdrcGains()) -> np.ndarray:
    """t >= ln(100)/|slowest ESO pole| (4.4 s for Table 6.3)."""
    slow = -max(np.roots([1.0, *gains.eso_gains()]).real)
    return t >= math.log(100.0) / slow


@functools.lru_cache(maxsize=2)
def gravity_claim(quick: bool) -> Claim:
    s, log = tracking_run("adrc_plant_a", quick)
    g = 9.81
    free = log["saturated"][:, 0] == 0
    F = log.channel("true_disturbance", "z")
    Fh = log.channel("total_disturbance", "z")
    late = _late(log.t)
    v = {"max_true_minus_g_unsaturated": float(np.max(np.abs(F[free] + g))),
         "estimate_minus_g_late": (float(abs(np.mean(Fh[late]) + g))
                                   if late.any() else math.nan)}
    return Claim("adrc_altitude_gravity", "6.4.1 (Fig 6.25)", "the altitude "
                 "total disturbance is gravity's -g", v,
                 f"true F_z = -g to {fmt(v['max_true_minus_g_unsaturated'])} "
                 f"m/s^2 on {100 * float(np.mean(free)):.1f} % of the run "
                 f"(the rest: rotors at a limit at take-off); late mean "
                 f"estimate off -g by {fmt(v['estimate_minus_g_late'])} m/s^2")


@functools.lru_cache(maxsize=2)
def yaw_claim(quick: bool) -> Claim:
    s, table = tracking_run("adrc_plant_a", quick)
    _, equal = runs.run("adrc_plant_a", "{plant: {quad: {Iyy: 0.018}}}",
                        duration=_duration(quick))
    from drake_quad.experiments import plant_config
    q = plant_config(s).quad
    a5 = (q.Ixx - q.Iyy) / q.Izz
    F_t = table.channel("total_disturbance", "psi")
    v = {"abs_a5_table": abs(a5),
         "max_yaw_estimate_table": float(np.max(np.abs(F_t))),
         "max_yaw_estimate_equal_inertia": float(np.max(np.abs(
             equal.channel("total_disturbance", "psi"))))}
    true = float(np.max(np.abs(table.channel("true_disturbance", "psi"))))
    return Claim("adrc_yaw_zero", "6.4.1 (Fig 6.34)", "the yaw disturbance "
                 "estimate is zero because a5 = 0", v,
                 f"Table 6.1: a5 = {fmt(a5)} (I_xx 0.018, I_yy 0.008); "
                 f"max |true F_psi| {fmt(true)}, max |F^_psi| "
                 f"{fmt(v['max_yaw_estimate_table'])} rad/s^2; with I_yy = "
                 f"I_xx (a5 = 0): max |F^_psi| "
                 f"{fmt(v['max_yaw_estimate_equal_inertia'])} rad/s^2")


def sinusoid_amplitude(t, y, omega: float) -> float:
    """Least-squares amplitude of the omega component of y (with an
    offset)."""
    A = np.column_stack([np.sin(omega * t), np.cos(omega * t),
                         np.ones_like(t)])
    c = np.linalg.lstsq(A, y, rcond=None)[0]
    return float(math.hypot(c[0], c[1]))


@functools.lru_cache(maxsize=2)
def wind_claims(quick: bool) -> tuple:
    s, log = tracking_run("adrc_plant_b_wind", quick)
    t, k = log.t, _late(log.t)
    n = WIND_FREQUENCY
    F = log.channel("true_disturbance", "z")[k]
    Fh = log.channel("total_disturbance", "z")[k]
    lag = eso_disturbance_lag(AdrcGains().eso_gains(), n)
    measured = sinusoid_amplitude(t[k], Fh - F, n) / max(
        sinusoid_amplitude(t[k], F, n), 1e-12)
    beta = s.wind.beta[3] if s.wind is not None else math.nan
    free = beta / n ** 2
    half = t >= t[-1] / 2.0
    amp = {c: sinusoid_amplitude(t[half], log.channel("state", c)[half]
                                 - log.reference_value(c)[half], n)
           for c in ("z", "x", "y")}
    ratio = max(amp.values()) / free
    follow = Claim(
        "eso_follows_wind", "6.4.2 (Fig 6.39)", "the ESO's total-disturbance "
        "estimate follows the sinusoidal wind (n = 2 rad/s)",
        {"lag_closed_form": lag, "lag_measured_z": measured},
        f"Table 6.3 ESO: |1 - H(j2)| = {fmt(lag)} (closed form), "
        f"{fmt(measured)} measured on z")
    atten = Claim(
        "adrc_wind_attenuation", "6.4.2 (Fig 6.38)", "ADRC attenuates the "
        "sinusoidal wind", {"max_amplitude_ratio": ratio},
        f"2 rad/s error amplitude z {fmt(amp['z'])}, x {fmt(amp['x'])}, y "
        f"{fmt(amp['y'])} m against beta/n^2 = {fmt(free)} m")
    return follow, atten


@functools.lru_cache(maxsize=2)
def arm_claim(quick: bool) -> Claim:
    s, log = runs.run("arm_pd")
    q = log["arm_state"][:, 0]
    ref = s.arm.reference
    v = {"final_extension_error": float(abs(q[-1] - ref)),
         "max_extension": float(np.max(q))}
    return Claim("arm_extends", "6.4.4 (Figs 6.57-6.59)", "the PD extends the "
                 "end effector 10 cm", v,
                 f"final extension {fmt(100 * q[-1], '.4g')} cm of "
                 f"{100 * ref:g} cm, max {fmt(100 * v['max_extension'])} cm")


def all_tracking_claims(quick: bool) -> list:
    return [*tracking_claims(quick), *attitude_claims(quick),
            gravity_claim(quick), yaw_claim(quick), *wind_claims(quick),
            arm_claim(quick)]
