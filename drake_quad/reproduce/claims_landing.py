"""The landing of Section 6.4.3 (diagrams/adrc_landing.yaml: profile L1 of
Eq 4.85, Table 6.4, b0 = G, sigma_z = 0.14 m), flown two ways:

- as written: the ESO starts at F^ = 0 against the true -g, so U1 =
  (v - F^)/b0 is about zero for the first half second (free fall);
- as the thesis describes it: the ESO started at the hover the vehicle
  starts in (F^ = -g).

Each claim row is judged on each flight (its ``variant``). The noise draws
decide a landing's bounce, so the landing the thesis describes is flown over
:data:`SEEDS` (the sensor-noise seed); the as-written flight crashes the
same way on every draw and is flown on the scenario's own seed. "Without
compensation" is the same controller with b0 = cos(phi) cos(theta)/m (no G:
its model's ground effect capped at 1; the plant keeps Eq 3.25).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from drake_quad.experiments import plant_config
from drake_quad.reproduce import runs
from drake_quad.reproduce.claim import Claim, fmt, register
from drake_quad.reproduce.closed_forms import held_noise_integral_std
from drake_quad.reproduce.landing_study import landing_numbers
from drake_quad.reproduce.rules import Bound, Rule, ThesisPhrase
from drake_quad.plants.quadrotor import ground_effect

# [m/s], [m]: a landing is soft below SOFT_TOUCHDOWN; a bounce is a rise of
# more than NO_BOUNCE (a third of the 0.15 m skid height) once in ground
# effect (:func:`rebound_height`).
SOFT_TOUCHDOWN = 0.5
NO_BOUNCE = 0.05
# [m] in ground effect below this altitude (G(0.5 m) = 1.03, Eq 3.25).
GROUND_EFFECT_HEIGHT = 0.5
# [m] tracking the profile: rms(z - z_L) within 2 % of alpha = 5 m.
PROFILE_RMS = 0.1
# Sensor-noise seeds of the landing the thesis describes.
SEEDS = tuple(range(12))
QUICK_SEEDS = (0, 1)


def std_ratio_interval(n: int, confidence: float = 0.95) -> tuple:
    """95 % interval of s / sigma for the std s of n normal draws:
    sqrt(chi2_{a/2, n-1} / (n-1)), sqrt(chi2_{1-a/2, n-1} / (n-1))."""
    from scipy.stats import chi2
    a = (1.0 - confidence) / 2.0
    return (math.sqrt(chi2.ppf(a, n - 1) / (n - 1)),
            math.sqrt(chi2.ppf(1.0 - a, n - 1) / (n - 1)))


# For the len(SEEDS) = 12 draws: 0.589, 1.412.
DRIFT_LOW, DRIFT_HIGH = std_ratio_interval(len(SEEDS))
# [s] the window of the attenuation ratio.
ATTENUATION_WINDOW = 1.0

WARM = "as the thesis describes (ESO from F^ = -g)"
COLD = "as written (ESO from F^ = 0)"
_S643 = "6.4.3"
_L = 2432

DRIFT = register("landing_integrator_drift", Rule(
    ThesisPhrase("The noise is attenuated however drift is developed in the "
                 "signal", _S643, _L),
    agree=(Bound("attenuation_ratio", "<", 1.0),
           Bound("drift_over_closed_form", ">=", DRIFT_LOW),
           Bound("drift_over_closed_form", "<=", DRIFT_HIGH)),
    partly=((Bound("attenuation_ratio", "<", 1.0),),),
    interval="the whole landing of Fig 6.50 (0-6 s), every noise draw",
    why="attenuation: std of the integral's change over 1 s / (sigma x 1 "
        "s), sqrt(h / 1 s) = 0.1 for noise held h = 0.01 s; drift: the "
        "draws' std of the integral at the end over sigma sqrt(h T), inside "
        "its 95 % chi-square interval for 12 draws"))
BOUNCE = register("landing_bounce_ground_effect", Rule(
    ThesisPhrase("verified the bouncing nature of the quadrotor when it tries "
                 "to land in the presence of ground effect", _S643, _L),
    agree=(Bound("median_bounce_uncompensated", ">", NO_BOUNCE, "m"),
           Bound("max_bounce_compensated", "<=", NO_BOUNCE, "m")),
    partly=((Bound("median_bounce_uncompensated", ">", NO_BOUNCE, "m"),
             Bound("median_bounce_compensated", "<=", NO_BOUNCE, "m")),),
    interval="each landing's largest rise of z above its running minimum "
             "once below 0.5 m (in ground effect), skids touching or not",
    why="both halves: without b0 = G it bounces, 'the controller developed "
        "is able to eliminate these effects' (b0 = G: in every draw; partly "
        "in most)",
    echoes=(ThesisPhrase("the controller developed is able to eliminate "
                         "these effects", _S643, _L),
            ThesisPhrase("the ground effect, wind and aerodynamic drag "
                         "previously discussed prevent smooth landings",
                         _S643, 2378))))
STABLE = register("landing_stabilizes_noisy", Rule(
    ThesisPhrase("stabilizes the quadrotor even in the presence of noisy "
                 "feedback", _S643, _L),
    agree=(Bound("max_touchdown_speed", "<=", SOFT_TOUCHDOWN, "m/s"),
           Bound("max_bounce", "<=", NO_BOUNCE, "m")),
    partly=((Bound("median_touchdown_speed", "<=", SOFT_TOUCHDOWN, "m/s"),
             Bound("median_bounce", "<=", NO_BOUNCE, "m")),),
    interval="every noise draw's landing (touchdown: the last sample before "
             "the first contact; bounce: the rise of z above its running "
             "minimum once below 0.5 m)",
    why="soft: 0.5 m/s; no bounce: 5 cm; agree in every draw, partly in "
        "most (medians)"))
PROFILE = register("landing_tracks_profile", Rule(
    ThesisPhrase("The quadrotor's altitude dynamics tracks the landing "
                 "profile given in Figure 4.3", _S643, 2392),
    agree=(Bound("max_rms_profile_error", "<=", PROFILE_RMS, "m"),),
    interval="rms(z - z_L) over the whole landing (0-6 s), worst draw",
    why="2 % of alpha = 5 m"))
NOISE = register("landing_noise_not_amplified", Rule(
    ThesisPhrase("the noise does not amplify dangerously using this "
                 "technique", _S643, _L),
    agree=(Bound("max_estimate_std_over_sigma", "<", 1.0),
           Bound("modified_over_plain", "<", 1.0)),
    partly=((Bound("max_estimate_std_over_sigma", "<", 1.0),),),
    interval="std(z^ - z) over the whole landing (0-6 s)",
    why="amplified: the estimate's error larger than the 0.14 m noise; the "
        "technique: the noise-modified ESO (Eq 4.75/4.76) against the plain "
        "Eq 4.66 ESO in the same landing"))
AGGRESSIVE = register("landing_aggressive_u1", Rule(
    ThesisPhrase("It acts aggressively to compensate for ground effect "
                 "between times 0 to 2.5s", _S643, _L),
    agree=(Bound("last_aggressive_time", "<=", 2.5, "s"),
           Bound("peak_u1_over_mg", ">=", 1.2)),
    interval="the whole landing of Fig 6.56 (0-6 s)",
    why="aggressive: |U1 - m g / G(z)| > 0.2 m g; a peak 20 % above the "
        "weight"))


def _dist(warm):
    return (0.0, 0.0, 0.0, -9.81) if warm else None


def landing_run(*, warm: bool, seed=None, compensated=True, plain=False,
                quick=False):
    """(scenario, log) of one adrc_landing flight."""
    text = "{controller: {landing_eso: false}}" if plain else None
    return runs.run("adrc_landing", text, duration=4.0 if quick else None,
                    seed=seed, initial_disturbance=_dist(warm),
                    controller_model=("plant" if compensated
                                      else "no_ground_effect"))


def _numbers(log, s):
    return landing_numbers(log, plant_config(s).quad.skid_height)


def rebound_height(log, below: float = GROUND_EFFECT_HEIGHT) -> float:
    """[m] the largest rise of the true z above its running minimum once z
    has come below ``below``: a bounce off the skids or off the air
    cushion of ground effect (0 for a landing that only descends)."""
    z = log.channel("state", "z")
    inside = np.flatnonzero(z < below)
    if inside.size == 0:
        return 0.0
    tail = z[inside[0]:]
    return float(np.max(tail - np.minimum.accumulate(tail)))


def estimate_std(log) -> float:
    return float(np.std(log.channel("estimated_state", "z")
                        - log.channel("state", "z")))


def noise_of(log) -> np.ndarray:
    return log.channel("measured_state", "z") - log.channel("state", "z")


def attenuation_ratio(log, sigma, window=ATTENUATION_WINDOW) -> float:
    """std of the noise integral's change over ``window`` / (sigma window)."""
    t, n = log.t, noise_of(log)
    dt = float(np.median(np.diff(t)))
    integral = np.concatenate([[0.0], np.cumsum(n[:-1] * dt)])
    k = int(round(window / dt))
    return float(np.std(integral[k:] - integral[:-k]) / (sigma * window))


def noise_integral_end(log) -> float:
    t, n = log.t, noise_of(log)
    dt = float(np.median(np.diff(t)))
    return float(np.sum(n[:-1] * dt))


def free_fall_time(log, mass: float, gravity: float,
                   window: float = 1.0) -> float:
    """[s] time within the first ``window`` seconds with U1 < 0.1 m g (the
    rotors nearly off)."""
    k = log.t <= window
    dt = float(np.median(np.diff(log.t)))
    return float(np.sum(log["U"][k, 0] < 0.1 * mass * gravity) * dt)


def aggressive_values(log, s) -> dict:
    cfg = plant_config(s)
    q, m, g = cfg.quad, cfg.mass(True), cfg.quad.gravity
    z = log.channel("state", "z")
    G = np.array([ground_effect(zz, cfg.ground_effect_rho(), q.rotor_radius,
                                q.ground_effect_max) for zz in z])
    U1 = log["U"][:, 0]
    dev = np.abs(U1 - m * g / G) > 0.2 * m * g
    return {"last_aggressive_time": (float(log.t[np.flatnonzero(dev)[-1]])
                                     if dev.any() else 0.0),
            "peak_u1_over_mg": float(np.max(U1) / (m * g))}


@functools.lru_cache(maxsize=2)
def landing_claims(quick: bool) -> tuple:
    seeds = QUICK_SEEDS if quick else SEEDS
    s0, _ = landing_run(warm=False, quick=quick)
    own = s0.seed
    sigma = s0.noise.sigma["z"]
    hold = s0.noise.sampling_interval
    flights = {
        WARM: [landing_run(warm=True, seed=k, quick=quick) for k in seeds],
        COLD: [landing_run(warm=False, quick=quick)]}
    uncomp = {
        WARM: [landing_run(warm=True, seed=k, compensated=False,
                           quick=quick) for k in seeds],
        COLD: [landing_run(warm=False, compensated=False, quick=quick)]}
    plain = {v: landing_run(warm=v == WARM, plain=True, quick=quick)
             for v in (WARM, COLD)}
    out = []
    # Fig 6.50: the noise of every draw of the landing the thesis describes.
    logs = [log for _, log in flights[WARM]]
    T = float(logs[0].t[-1])
    ends = np.array([noise_integral_end(log) for log in logs])
    drift = float(np.std(ends) / held_noise_integral_std(sigma, hold, T))
    att = max(attenuation_ratio(log, sigma) for log in logs)
    out.append(Claim(
        "landing_integrator_drift", "6.4.3 (Fig 6.50)", "integrating the "
        "noisy altitude attenuates the noise but drifts",
        {"attenuation_ratio": att, "drift_over_closed_form": drift},
        f"{len(logs)} draws of sigma_z = {sigma} m held {hold} s: the "
        f"integral's change over 1 s has std {fmt(att)} sigma s (closed form "
        f"sqrt(h / 1 s) = {fmt(math.sqrt(hold))}); its value at T = {fmt(T)}"
        f" s has std {fmt(float(np.std(ends)))} m s against sigma sqrt(h T) "
        f"= {fmt(held_noise_integral_std(sigma, hold, T))} m s"))
    for variant in (COLD, WARM):
        fl = [_numbers(log, s) for s, log in flights[variant]]
        draws = (f"seed {own}" if variant == COLD else
                 f"{len(seeds)} noise draws (seeds {seeds[0]}-{seeds[-1]})")
        b_c = np.array([rebound_height(log) for _, log in flights[variant]])
        b_u = np.array([rebound_height(log) for _, log in uncomp[variant]])
        out.append(Claim(
            "landing_bounce_ground_effect", "6.4.3 (Fig 6.51)", "without "
            "compensation the landing bounces in ground effect; b0 = G "
            "removes the bounce",
            {"median_bounce_uncompensated": float(np.median(b_u)),
             "max_bounce_compensated": float(np.max(b_c)),
             "median_bounce_compensated": float(np.median(b_c))},
            f"{draws}, profile L1: bounces without G "
            + ", ".join(fmt(b) for b in b_u) + " m; with b0 = G "
            + ", ".join(fmt(b) for b in b_c) + " m", variant=variant))
        td = np.array([n.touchdown_speed for n in fl])
        td = np.where(np.isfinite(td), td, math.inf)
        s_f, log_f = flights[variant][0]
        cfg = plant_config(s_f)
        ff = free_fall_time(log_f, cfg.mass(True), cfg.quad.gravity)
        out.append(Claim(
            "landing_stabilizes_noisy", "6.4.3 (Figs 6.52-6.53)", "the "
            "noise-modified ADRC lands on L1 softly without a bounce",
            {"max_touchdown_speed": float(np.max(td)),
             "median_touchdown_speed": float(np.median(td)),
             "max_bounce": float(np.max(b_c)),
             "median_bounce": float(np.median(b_c))},
            f"{draws}: touchdown speeds " + ", ".join(fmt(v) for v in td)
            + " m/s; peak descent "
            + fmt(max(n.peak_descent_speed for n in fl)) + " m/s; U1 < 0.1 "
            f"m g for {fmt(ff)} s of the first 1 s (seed "
            f"{s_f.seed})", variant=variant))
        out.append(Claim(
            "landing_tracks_profile", "6.4.3 (Fig 6.52)", "the altitude "
            "tracks the Eq 4.85 profile L1",
            {"max_rms_profile_error": max(n.rms_profile_error for n in fl)},
            f"{draws}: rms(z - z_L) "
            + ", ".join(fmt(n.rms_profile_error) for n in fl) + " m",
            variant=variant))
        stds = [estimate_std(log) for _, log in flights[variant]]
        own_std = estimate_std(flights[variant][0][1]) if variant == COLD \
            else estimate_std(landing_run(warm=True, seed=own,
                                          quick=quick)[1])
        p_std = estimate_std(plain[variant][1])
        out.append(Claim(
            "landing_noise_not_amplified", "6.4.3 (Fig 6.54)", "the "
            "noise-modified ESO keeps the 0.14 m noise out of the estimate",
            {"max_estimate_std_over_sigma": max(stds) / sigma,
             "modified_over_plain": own_std / p_std},
            f"{draws}: std(z^ - z) " + ", ".join(fmt(v) for v in stds)
            + f" m (sigma_z {sigma} m); seed {own}: noise-modified "
            f"{fmt(own_std)} m, plain Eq 4.66 ESO {fmt(p_std)} m",
            variant=variant))
        s_own, log_own = (flights[COLD][0] if variant == COLD else
                          landing_run(warm=True, seed=own, quick=quick))
        ag = aggressive_values(log_own, s_own)
        out.append(Claim(
            "landing_aggressive_u1", "6.4.3 (Fig 6.56)", "U1 acts "
            "aggressively against ground effect from 0 to 2.5 s", ag,
            f"seed {own}: peak U1 {fmt(ag['peak_u1_over_mg'])} m g; U1 off "
            f"m g/G by > 0.2 m g until {fmt(ag['last_aggressive_time'])} s",
            variant=variant))
    return tuple(out)
