"""The thesis's claims of Sections 6.2-6.4, each checked by a number with a
verdict (agree / disagree / partly) and the threshold that decided it.

Every check runs the real closed loop (shipped scenarios through
:func:`drake_quad.analysis.simulation.run_scenario`) or evaluates a closed
form of the controller (the ESO's transfer function). ``quick`` shortens
the runs (the reproduce smoke test); the numbers then describe the shortened
runs, the thresholds stay. tests/test_claims_fidelity.py asserts the same
numbers against the same thresholds on full runs.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from drake_quad.reproduce import mission_views as mv
from drake_quad.reproduce.landing_study import profile_peak_rate, run_variant
from drake_quad.analysis.simulation import run_scenario
from drake_quad.control import (
    PROFILES, AdrcGains, BacksteppingGains, LandingAdrcGains)
from drake_quad.planning.collocation import solve_trajectory
from drake_quad.planning.scenario import (
    load_scenario as load_trajopt_scenario, to_problem)
from drake_quad.planning.tracking import simulate_tracking
from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.quadrotor import PlantConfig, ground_effect
from drake_quad.experiments import load_scenario, plant_config
from drake_quad.scenario.catalog import scenario_file

AGREE, DISAGREE, PARTLY = "agree", "disagree", "partly"

# [m/s], [m] a landing is "soft, no bounce" (Section 6.4.3) below these.
SOFT_TOUCHDOWN = 0.5
NO_BOUNCE = 0.05
# [-] Section 6.4.2 "the ESO follows the wind": |1 - H(j n)| at most this
# (the estimate within 20 % of the wind); "partly" up to PARTLY_LAG.
WIND_LAG = 0.2
PARTLY_LAG = 0.5
# [rad/s] the thesis wind's frequency n (Section 6.4.2).
WIND_FREQUENCY = 2.0


@dataclasses.dataclass(frozen=True)
class Claim:
    # Thesis section / figure, e.g. "6.4.3 (Figs 6.52-6.53)".
    section: str
    # What the thesis says.
    claim: str
    # The number(s) measured on this run.
    measured: str
    # The rule that decided the verdict.
    threshold: str
    # "agree", "disagree" or "partly".
    verdict: str


def _v(agree: bool, partly: bool = False) -> str:
    return AGREE if agree else (PARTLY if partly else DISAGREE)


def _f(x, fmt=".3g"):
    return "n/a" if x is None or not math.isfinite(x) else format(x, fmt)


# -- Section 6.4.2: the ESO's disturbance estimate at the wind frequency ------

def eso_disturbance_lag(p, omega: float) -> float:
    """|1 - H(j omega)| of the linear ESO of Eq 4.66 with exact b0:
    H(s) = F^/F = p3 / (s^3 + p1 s^2 + p2 s + p3), so the estimate misses
    the fraction |1 - H| of a sinusoidal disturbance at omega."""
    p1, p2, p3 = p
    s = 1j * omega
    return float(abs((s ** 3 + p1 * s ** 2 + p2 * s)
                     / (s ** 3 + p1 * s ** 2 + p2 * s + p3)))


def bandwidth_for_lag(lag: float, omega: float) -> float:
    """[rad/s] the ESO bandwidth w0 (triple pole at -w0, p = (3 w0, 3 w0^2,
    w0^3)) whose |1 - H(j omega)| equals ``lag`` (bisection; the lag falls
    monotonically with w0)."""
    lo, hi = 1e-3, 1e4
    for _ in range(200):
        mid = math.sqrt(lo * hi)
        w = mid
        if eso_disturbance_lag((3 * w, 3 * w * w, w ** 3), omega) > lag:
            lo = mid
        else:
            hi = mid
    return math.sqrt(lo * hi)


def claim_wind_tracking() -> Claim:
    g = AdrcGains()
    lag = eso_disturbance_lag(g.eso_gains(), WIND_FREQUENCY)
    w_true = bandwidth_for_lag(WIND_LAG, WIND_FREQUENCY)
    slow = max(np.roots([1.0, *g.eso_gains()]).real)
    return Claim(
        "6.4.2 (Figs 6.38-6.49)",
        "the ESO's total-disturbance estimate follows the sinusoidal wind "
        "(n = 2 rad/s) and the controller attenuates it",
        f"Table 6.3 ESO (one set for phi, theta, psi, z): |1 - H(j2)| = "
        f"{_f(lag)} per channel (slow pole {_f(slow)} rad/s); a triple pole "
        f"at -{_f(w_true)} rad/s (p = 3w, 3w^2, w^3) would give "
        f"{WIND_LAG}",
        f"agree if |1 - H(j2)| <= {WIND_LAG}, partly if <= {PARTLY_LAG}",
        _v(lag <= WIND_LAG, lag <= PARTLY_LAG))


# -- Section 6.4.3: the landing ----------------------------------------------

def _landing_claim(section, claim, numbers, extra="") -> Claim:
    n = numbers
    soft = (math.isfinite(n.touchdown_speed)
            and n.touchdown_speed <= SOFT_TOUCHDOWN
            and n.bounce_height <= NO_BOUNCE)
    landed = math.isfinite(n.touchdown_time)
    return Claim(
        section, claim,
        f"peak descent {_f(n.peak_descent_speed)} m/s, touchdown at "
        f"{_f(n.touchdown_time)} s at {_f(n.touchdown_speed)} m/s, bounce "
        f"{_f(n.bounce_height)} m above the skids, rms(z - z_L) "
        f"{_f(n.rms_profile_error)} m" + extra,
        f"agree if touchdown <= {SOFT_TOUCHDOWN} m/s and bounce <= "
        f"{NO_BOUNCE} m; partly if it lands softly but bounces",
        _v(soft, landed and n.touchdown_speed <= SOFT_TOUCHDOWN))


def free_fall_time(log, mass: float, gravity: float,
                   window: float = 1.0) -> float:
    """[s] time within the first ``window`` seconds with U1 < 0.1 m g (the
    rotors nearly off)."""
    k = log.t <= window
    dt = float(np.median(np.diff(log.t)))
    return float(np.sum(log["U"][k, 0] < 0.1 * mass * gravity) * dt)


def landing_claims(quick: bool) -> list[Claim]:
    L1 = PROFILES["L1"]
    dur = 3.0 if quick else None
    s, log, n = run_variant("as_written", duration=dur)
    cfg = plant_config(s)
    m, g = cfg.mass(True), cfg.quad.gravity
    ff = free_fall_time(log, m, g)
    lg = LandingAdrcGains()
    pd = sorted(np.roots([1.0, lg.k2, lg.k1]).real)
    q = cfg.quad
    G1 = ground_effect(1.0, cfg.ground_effect_rho(), q.rotor_radius,
                       q.ground_effect_max)
    out = [_landing_claim(
        "6.4.3 (Figs 6.52-6.53), adrc_landing.yaml as written",
        "the noise-modified ADRC lands on the Eq 4.85 profile (L1) and "
        "eliminates the bounce of ground effect",
        n, f"; cause: the ESO starts at F^ = 0 against the true -g, so U1 < "
        f"0.1 m g for {_f(ff)} s of the first 1 s (free fall), and L1 "
        f"itself descends at up to alpha beta/(4(1+gamma)) = "
        f"{_f(profile_peak_rate(L1.alpha, L1.beta, L1.gamma))} m/s around "
        f"t = c/beta = {_f(L1.c / L1.beta)} s, faster than Table 6.4's PD "
        f"(poles {_f(pd[0])}, {_f(pd[1])} rad/s) recovers; b0 = G is not "
        f"the cause (G(1 m) = {_f(G1, '.4g')}: the descent is fast before "
        f"ground effect acts)")]
    _, _, nn = run_variant("no_noise", duration=dur)
    out.append(_landing_claim(
        "6.4.3 variant: sigma_z = 0", "(the noise is not what crashes it)",
        nn))
    _, wlog, _ = run_variant("warm_start", duration=dur)
    out.append(claim_warm_start_over_seeds(
        WARM_START_SEEDS[:2] if quick else WARM_START_SEEDS, duration=dur))
    out.append(claim_aggressive_u1(wlog, m, g, cfg))
    out.append(claim_noise_std(quick))
    out.append(claim_uncompensated(quick))
    return out


# The noise draws of the warm-started landing claim: its bounce depends on
# the sigma_z = 0.14 m draw (one draw agreed while half of them bounce
# more than NO_BOUNCE), so the claim is decided over these seeds.
WARM_START_SEEDS = tuple(range(12))


def claim_warm_start_over_seeds(seeds, *, duration=None) -> Claim:
    """Section 6.4.3, the landing the thesis describes (ESO started at
    F^ = -g), over the sensor-noise draws ``seeds``: agree if every draw
    touches down softly without a bounce, partly if every draw touches
    down softly."""
    numbers = [run_variant("warm_start", duration=duration, seed=k)[2]
               for k in seeds]
    speed = np.array([n.touchdown_speed for n in numbers])
    bounce = np.array([n.bounce_height for n in numbers])
    landed = np.isfinite(speed)
    soft = landed & (speed <= SOFT_TOUCHDOWN)
    no_bounce = soft & (bounce <= NO_BOUNCE)
    return Claim(
        "6.4.3 the landing the thesis describes",
        "the same scenario with the ESO started at the hover it starts in "
        "(F^ = -g): lands on L1 without bouncing",
        f"over {len(seeds)} noise draws (seeds {seeds[0]}-{seeds[-1]}): "
        f"{int(soft.sum())} soft touchdowns (max {_f(np.nanmax(speed))} "
        f"m/s), {int(no_bounce.sum())} without a bounce; bounce median "
        f"{_f(np.median(bounce))} m, max {_f(np.max(bounce))} m",
        f"agree if every draw touches down <= {SOFT_TOUCHDOWN} m/s with a "
        f"bounce <= {NO_BOUNCE} m; partly if every draw touches down "
        f"softly",
        _v(bool(no_bounce.all()), bool(soft.all())))


def claim_aggressive_u1(log, mass, gravity, cfg) -> Claim:
    """Fig 6.56: U1 acts aggressively against ground effect 0-2.5 s."""
    q = cfg.quad
    t, U1 = log.t, log["U"][:, 0]
    z = log.channel("state", "z")
    G = np.array([ground_effect(zz, q.ground_effect_rho, q.rotor_radius,
                                q.ground_effect_max) for zz in z])
    hover = mass * gravity / G
    dev = np.abs(U1 - hover) > 0.2 * mass * gravity
    last = float(t[np.flatnonzero(dev)[-1]]) if dev.any() else 0.0
    peak = float(np.max(U1) / (mass * gravity))
    return Claim(
        "6.4.3 (Fig 6.56)",
        "U1 acts aggressively to compensate for ground effect between 0 and "
        "2.5 s",
        f"(landing the thesis describes) peak U1 = {_f(peak)} m g; U1 "
        f"departs from the ground-effect hover m g/G by > 0.2 m g until "
        f"t = {_f(last)} s",
        "agree if the aggressive phase (|U1 - m g/G| > 0.2 m g) ends by "
        "2.5 s and peaks above 1.2 m g",
        _v(last <= 2.5 and peak >= 1.2))


def hover_estimate_std(log, t0=0.0, t1=None) -> float:
    t = log.t
    k = (t >= t0) & (t < (t[-1] if t1 is None else t1))
    return float(np.std(log.channel("estimated_state", "z")[k]
                        - log.channel("state", "z")[k]))


def claim_noise_std(quick: bool) -> Claim:
    """Section 4.3.2 / Fig 6.54: the noise-modified ESO against the plain
    Eq 4.66 ESO under the same sigma_z (hover before the descent)."""
    text = ("{duration: %g, reference: {landing: {c: 50.0}}%s}")
    dur = 2.0 if quick else 5.0
    out = {}
    for name, extra in (("modified", ""),
                        ("plain", ", controller: {landing_eso: false}")):
        s = load_scenario(scenario_file("adrc_landing"),
                          scenario_text=text % (dur, extra))
        log = run_scenario(s, initial_disturbance=[0, 0, 0, -9.81]).log
        out[name] = hover_estimate_std(log, t0=0.5)
    sigma = s.noise.sigma["z"]
    ratio = out["plain"] / out["modified"]
    return Claim(
        "6.4.3 (Figs 6.52, 6.54), Eq 4.75/4.76",
        "the noise-attenuating ESO keeps the 0.14 m noise out of the "
        "estimate (the noise does not amplify)",
        f"hover at 5 m, std(z^ - z): noise-modified {_f(out['modified'])} m, "
        f"plain Eq 4.66 ESO (Table 6.3) {_f(out['plain'])} m, sigma_z = "
        f"{sigma} m; ratio plain/modified {_f(ratio)}",
        "agree if the modified ESO's std < 0.6 sigma_z and below the plain "
        "ESO's (ratio > 1)",
        _v(out["modified"] < 0.6 * sigma and ratio > 1.0))


def claim_uncompensated(quick: bool) -> Claim:
    """Fig 6.50/6.51: without b0 = G ground effect spoils the landing."""
    dur = 7.0 if quick else None
    s, log, n = run_variant("warm_start_slow_no_G", duration=dur)
    _, _, nc = run_variant("warm_start_slow", duration=dur)
    skid = plant_config(s).quad.skid_height
    z_end = float(log.channel("state", "z")[-1])
    bounced = n.bounce_height > NO_BOUNCE
    stalled = not math.isfinite(n.touchdown_time)
    return Claim(
        "6.4.3 (Figs 6.50-6.51)",
        "without compensation the quadrotor bounces when it lands in ground "
        "effect; b0 = G removes it",
        f"slow L1 (beta 1.25, peak 1.5 m/s), b0 without G, Eq 4.66 ESO, no "
        f"noise: touchdown {_f(n.touchdown_time)} s, bounce "
        f"{_f(n.bounce_height)} m, ends at z = {_f(z_end)} m "
        f"({_f(z_end - skid)} m above the skids); with b0 = G (noise-"
        f"modified ESO, sigma_z 0.14 m): touchdown {_f(nc.touchdown_time)} s "
        f"at {_f(nc.touchdown_speed)} m/s, bounce {_f(nc.bounce_height)} m",
        f"agree if the uncompensated landing bounces > {NO_BOUNCE} m; partly "
        f"if ground effect stops it from landing some other way (it hangs "
        f"above the skids)",
        _v(bounced, stalled))


# -- Section 6.3.3 / 6.4.2: pick-up -------------------------------------------

def pickup_claims(quick: bool) -> list[Claim]:
    dur = 5.0 if quick else 10.0
    res = {}
    for c in ("backstepping", "adrc"):
        s = load_scenario(scenario_file("capsule_pickup"),
                          scenario_text="{duration: %g, controller: {type: "
                          "%s}}" % (dur, c))
        res[c] = run_scenario(s).log
    cfg, g = plant_config(s), BacksteppingGains()
    # The controller's model keeps the 1.8 kg it starts with; the plant
    # weighs 2.0 kg after the attach: excess acceleration g (m_model/m - 1)
    # against the altitude stiffness p7 p8 + 1 (Eq 4.38 error dynamics).
    predicted = cfg.quad.gravity * (cfg.mass(False) / cfg.mass(True) - 1.0) \
        / (g.p7 * g.p8 + 1.0)
    off = {}
    for c, log in res.items():
        late = log.t >= log.t[-1] - 1.0
        off[c] = float(np.mean(log.channel("state", "z")[late] - 5.0))
    bs = res["backstepping"]
    first = bs.t <= 1.0
    U1 = bs["U"][first, 0]
    sat = float(np.mean(U1 >= 0.999 * np.max(bs["U"][:, 0])))
    z1 = float(bs.channel("state", "z")[np.searchsorted(bs.t, 1.0)])
    rel = abs(off["backstepping"] / predicted - 1.0)
    return [
        Claim("6.3.3 (Fig 6.22), pick-up 1.8 -> 2.0 kg",
              "backstepping lifts the capsule; its altitude keeps the offset "
              "of the unmodelled mass",
              f"mean(z - 5 m) over the last 1 s = {_f(off['backstepping'])} m;"
              f" closed form g(m_model/m - 1)/(p7 p8 + 1) = {_f(predicted)} m"
              f" ({_f(100 * rel, '.2g')} % apart)",
              "agree if within 15 % of the closed form",
              _v(rel <= 0.15, rel <= 0.5)),
        Claim("6.4.2, pick-up with ADRC",
              "the effect of the capsule pick-up is totally compensated",
              f"mean(z - 5 m) over the last 1 s = {_f(off['adrc'])} m "
              f"(backstepping: {_f(off['backstepping'])} m)",
              "agree if |offset| < 0.25 x backstepping's",
              _v(abs(off["adrc"]) < 0.25 * abs(off["backstepping"]))),
        Claim("6.3.3 (Fig 6.23 inset)",
              "between 0 and 1 s the backstepping controller overcomes ground"
              " effect at 0.15 m and the 0.98 N capsule-ground coupling",
              f"U1 at its ceiling {_f(float(np.max(U1)))} N for "
              f"{_f(100 * sat, '.2g')} % of 0-1 s; z(1 s) = {_f(z1)} m from "
              f"0.15 m",
              "agree if z(1 s) > 1 m (lifted off during the coupling)",
              _v(z1 > 1.0)),
    ]


# -- Section 6.2: roll/pitch 5 deg references ---------------------------------

def settling_time(t, err, band: float) -> float:
    """[s] the last time |err| is outside ``band`` (0: never)."""
    out = np.flatnonzero(np.abs(err) > band)
    return float(t[out[-1]]) if out.size else 0.0


def attitude_claims(quick: bool) -> list[Claim]:
    out = []
    band = math.radians(0.1)            # 2 % of the 5 deg step
    limit = 4.0
    dur = 3.0 if quick else 5.0
    for c in ("backstepping", "adrc"):
        s = load_scenario(scenario_file("attitude_5deg"),
                          scenario_text="{duration: %g, controller: {type: "
                          "%s}}" % (dur, c))
        log = run_scenario(s).log
        ts, fin = {}, {}
        for ch in ("phi", "theta"):
            e = log.reference_value(ch) - log.channel("state", ch)
            ts[ch] = settling_time(log.t, e, band)
            fin[ch] = math.degrees(float(abs(e[-1])))
        worst = max(ts.values())
        out.append(Claim(
            f"6.2 (roll/pitch 5 deg), {c}",
            "the roll and pitch references of 5 deg are tracked",
            f"attitude_5deg.yaml ({_f(dur)} s): 2 % settling phi "
            f"{_f(ts['phi'])} s, theta {_f(ts['theta'])} s; final |error| "
            f"phi {_f(fin['phi'])} deg, theta {_f(fin['theta'])} deg",
            f"agree if both stay within 0.1 deg (2 %) from {limit:g} s on "
            f"(settling <= {limit:g} s, and the run is longer)",
            _v(worst <= limit and dur > limit, worst < dur)))
    return out


# -- Section 5.1 / Chapter 7: controller switches after the dwell ------------

def switch_claim(quick: bool) -> Claim:
    """Section 5.1's dwell-time claim, from the short mission's log."""
    run = mv.mission_run(quick)
    sw = mv.controller_switches(run)
    if not sw:
        return Claim("5.1 (dwell time), Chapter 7", "switching between the "
                     "controllers is slow enough for transients to die out",
                     "no controller switch in this run",
                     "agree if there is a switch to measure",
                     PARTLY)
    # The heaviest the vehicle flies (Plant B with the capsule): the scale.
    cfg = PlantConfig(model="B")
    mg = cfg.mass(True) * cfg.quad.gravity
    step = max(s["step_U1"] for s in sw) / mg
    dwell = min(s["dwell"] for s in sw)
    growth = max(s["error_growth"] for s in sw)
    settled = max(s["error_end"] for s in sw)
    ok = step < 0.1 and dwell >= 1.0 and settled < 0.05
    return Claim(
        "5.1 (dwell time), Chapter 7",
        "the controllers switch once per mode and slowly enough for the "
        "transients to die out after each switch",
        f"{len(sw)} switches (flight <-> landing ADRC) in the short mission "
        f"({run.final_time:.0f} s): max U1 step (0.2 s means) {_f(step)} m g,"
        f" min dwell {_f(dwell)} s, max growth of |p_xy - p_ref| after a switch "
        f"{_f(growth)} m, max |p_xy - p_ref| over each dwell's last 0.5 s "
        f"{_f(settled)} m",
        "agree if every U1 step < 0.1 m g, every dwell >= 1 s and |p - "
        "p_ref| < 0.05 m by the end of each dwell; partly if only the first "
        "two",
        _v(ok, step < 0.1 and dwell >= 1.0))


# -- Section 6.5 / Chapter 7: the optimised trajectory under a disturbance ----

def trajectory_claim(quick: bool) -> Claim:
    """Chapter 7: trajectory optimisation "is not properly posed for
    handling disturbances": the altitude trajectory of Section 6.5 played
    open loop into a plant 5 % heavier than planned (an unmodelled constant
    disturbance), against the time-varying LQR around it."""
    s = load_trajopt_scenario(scenario_file("trajopt_altitude"),
                              "{num_segments: 20}" if quick else None)
    r = solve_trajectory(to_problem(s), solver=s.solver,
                         initial_guess=s.initial_guess)
    q = QuadrotorParams()
    res = {}
    for mf in (1.0, 1.05):
        cfg = PlantConfig(model="A", ground_contact=False,
                          quad=dataclasses.replace(q, mass=q.mass * mf))
        for mode in ("open_loop", "lqr"):
            res[mf, mode] = simulate_tracking(r, mode=mode,
                                              config=cfg)["final_error"]
    ol, lqr = res[1.05, "open_loop"], res[1.05, "lqr"]
    return Claim(
        "6.5 / Chapter 7",
        "the optimised trajectory is time- and control-optimal but not posed "
        "for disturbances",
        f"altitude trajectory (T = {_f(r.final_time)} s to 5 m) open loop: "
        f"final error {_f(res[1.0, 'open_loop'])} m on the planned plant, "
        f"{_f(ol)} m with 5 % more mass; time-varying LQR around it: "
        f"{_f(lqr)} m",
        "agree if the open-loop error under the disturbance is > 0.1 m "
        "(2 % of the climb) while the nominal one is < 1e-3 m",
        _v(ol > 0.1 and res[1.0, "open_loop"] < 1e-3))


def all_claims(quick: bool) -> list[Claim]:
    """Every claim row of this module, in report order."""
    return ([claim_wind_tracking()] + landing_claims(quick)
            + pickup_claims(quick) + attitude_claims(quick)
            + [switch_claim(quick), trajectory_claim(quick)])
