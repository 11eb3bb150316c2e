"""The claim rows of Section 6.4.3 (the landing, flown as written and as the
thesis describes it), Section 6.6's comparisons, 4.6's tuning and Chapter
7's system claims: each test re-measures the row's values from the runs
itself, checks the verdict is the rule on them, and breaks the claim once
(values that must not agree)."""

import math

import numpy as np
import pytest

from drake_quad.analysis.logging import SimulationLog
from drake_quad.reproduce import claims_comparisons as cc
from drake_quad.reproduce import claims_landing as cl
from drake_quad.reproduce import claims_system as cs
from drake_quad.reproduce import runs
from drake_quad.reproduce import trajopt_figures as tf
from drake_quad.reproduce.landing_study import landing_numbers
from drake_quad.reproduce.rules import Verdict
from drake_quad.reproduce.solver_outcome import SolverOutcome


def _log(t, z):
    state = np.zeros((t.size, 12))
    state[:, 6], state[:, 7] = z, np.gradient(z, t)
    ref = np.zeros((t.size, 18))
    ref[:, 9] = z
    return SimulationLog(t=t, signals={"state": state, "reference": ref})


def test_rebound_counts_air_and_skid_bounces_not_descents():
    t = np.linspace(0.0, 3.0, 301)
    descent = 0.15 + 4.85 * np.exp(-3.0 * t)
    assert cl.rebound_height(_log(t, descent)) == 0.0
    # A hop of 0.1 m off the skids after touching at t = 1 s.
    hop = np.where(t < 1.0, 1.0 - 0.85 * t, 0.15 + 0.1 * np.sin(
        np.pi * np.clip(t - 1.0, 0.0, 0.5) / 0.5))
    assert cl.rebound_height(_log(t, hop)) == pytest.approx(0.1, abs=1e-3)
    # Hanging on the air cushion: down to 0.26 m, back up to 0.38 m.
    hang = np.where(t < 1.5, 1.0 - (0.74 / 1.5) * t,
                    0.32 - 0.06 * np.cos(2 * np.pi * (t - 1.5)))
    assert cl.rebound_height(_log(t, hang)) == pytest.approx(0.12, abs=2e-3)
    n = landing_numbers(_log(t, hop), 0.15)
    assert n.touchdown_time == pytest.approx(1.0, abs=0.011)
    assert n.bounce_height == pytest.approx(0.1, abs=1e-3)


def _landing_rows(quick):
    out = {}
    for c in cl.landing_claims(quick):
        out[c.key, c.variant] = c
    return out


def _recheck_landing(rows, quick):
    seeds = cl.QUICK_SEEDS if quick else cl.SEEDS
    warm = [cl.landing_run(warm=True, seed=k, quick=quick)[1] for k in seeds]
    unc = [cl.landing_run(warm=True, seed=k, compensated=False,
                          quick=quick)[1] for k in seeds]
    b = rows["landing_bounce_ground_effect", cl.WARM]
    v = {"median_bounce_uncompensated": float(np.median(
        [cl.rebound_height(x) for x in unc])),
         "max_bounce_compensated": max(cl.rebound_height(x) for x in warm),
         "median_bounce_compensated": float(np.median(
             [cl.rebound_height(x) for x in warm]))}
    for k, x in v.items():
        assert b.values[k] == pytest.approx(x)
    assert b.verdict == b.rule.judge(v).value
    s, _ = cl.landing_run(warm=True, quick=quick)
    sigma = s.noise.sigma["z"]
    stds = [float(np.std(x.channel("estimated_state", "z")
                         - x.channel("state", "z"))) for x in warm]
    n = rows["landing_noise_not_amplified", cl.WARM]
    assert n.values["max_estimate_std_over_sigma"] == pytest.approx(
        max(stds) / sigma)
    return v


def test_landing_rows_quick():
    rows = _landing_rows(True)
    _recheck_landing(rows, True)
    cold = rows["landing_stabilizes_noisy", cl.COLD]
    # As written the vehicle falls freely and hits the ground hard.
    assert cold.values["max_touchdown_speed"] > 2.0
    assert cold.verdict == "disagree"
    # Must fail: a bounce of 6 cm in one draw.
    b = rows["landing_bounce_ground_effect", cl.WARM]
    v = dict(b.values, max_bounce_compensated=0.06,
             median_bounce_compensated=0.06)
    assert b.rule.judge(v) is not Verdict.AGREE


@pytest.mark.slow
def test_landing_rows_full():
    rows = _landing_rows(False)
    v = _recheck_landing(rows, False)
    expected = {
        ("landing_integrator_drift", ""): "agree",
        ("landing_bounce_ground_effect", cl.COLD): "disagree",
        ("landing_stabilizes_noisy", cl.COLD): "disagree",
        ("landing_tracks_profile", cl.COLD): "disagree",
        ("landing_aggressive_u1", cl.COLD): "disagree",
        ("landing_noise_not_amplified", cl.WARM): "agree",
        ("landing_aggressive_u1", cl.WARM): "agree",
    }
    got = {k: rows[k].verdict for k in expected}
    assert got == expected, {k: rows[k].measured for k in expected}
    # With b0 = G the median bounce of the 12 draws sits within a few mm of
    # the 5 cm bound, so which of partly / disagree these two rows give
    # depends on the draws (the verdict is the rule on the values, checked
    # above); the largest bounce (~9 cm) rules out agree.
    for k in (("landing_bounce_ground_effect", cl.WARM),
              ("landing_stabilizes_noisy", cl.WARM)):
        assert rows[k].verdict in ("partly", "disagree"), (k, rows[k].measured)
        median = rows[k].values["median_bounce_compensated" if k[0]
                                == "landing_bounce_ground_effect"
                                else "median_bounce"]
        assert median < cl.NO_BOUNCE + 0.01, rows[k].measured
    # Without b0 = G most draws bounce or hang on the air cushion.
    assert v["median_bounce_uncompensated"] > 3 * cl.NO_BOUNCE


def test_model_mismatch_rows():
    bs, ad = cc.model_claims(True)
    _, log = runs.run("backstepping_plant_a", cc._mismatch_text(),
                      duration=6.0, controller_model="nominal")
    late = log.t >= log.t[-1] - 1.0
    off = abs(float(np.mean(log.channel("state", "z")[late] - 5.0)))
    assert bs.values["bs_offset_mismatched"] == pytest.approx(off)
    # The closed form of docs/closed_forms.md with m = 1.25 m_model.
    assert off == pytest.approx(9.81 * 0.25 / (2.54 * 5.49 + 1.0), rel=1e-3)
    assert bs.verdict == "agree"
    assert bs.rule.judge({"bs_offset_mismatched": 0.0}) is Verdict.DISAGREE
    assert ad.values["adrc_offset_mismatched"] < off


@pytest.mark.slow
def test_adrc_tracks_the_mismatched_plant():
    _, ad = cc.model_claims(False)
    assert ad.verdict == "agree", ad.measured


def test_rate_sensors_unused_by_adrc_needed_by_backstepping():
    c = cc.sensor_claim(False)
    _, clean = runs.run("adrc_plant_a", duration=6.0)
    _, noisy = runs.run("adrc_plant_a", cc._RATE_NOISE, duration=6.0)
    assert np.array_equal(clean["state"], noisy["state"])
    assert c.values["adrc_change_with_rate_noise"] == 0.0
    assert c.values["bs_change_with_rate_noise"] > 1.0
    assert c.verdict == "agree"
    assert c.rule.judge(dict(c.values, adrc_change_with_rate_noise=1e-6)) \
        is Verdict.DISAGREE


def test_trajopt_rows_read_the_typed_outcome():
    sols = tf.solutions(True)
    for ch, r in sols.items():
        v = tf.channel_values(ch, r)
        assert v["outcome"] is SolverOutcome.SOLVED, (ch, r.status)
        assert tf.SOLUTION.judge(v) is Verdict.AGREE
        # A status that only reads like success does not agree.
        assert tf.SOLUTION.judge(dict(v, outcome="Solve_Succeeded")) is \
            Verdict.DISAGREE
        assert tf.BOUNDS.judge(dict(v, bound_violation=1e-6)) is \
            Verdict.DISAGREE
    c = tf.optimal_claim(True)
    assert c.values["channels_solved"] == 4 and c.verdict == "agree"
    off = cc.offline_claim(True)
    assert off.values["fastest_solve_in_periods"] == pytest.approx(
        min(r.solve_time for r in sols.values()) / cc.CONTROL_PERIOD)
    assert off.verdict == off.rule.judge(off.values).value


def test_extended_state_row():
    c = cc.hardware_claim(True)
    assert c.values["extra_states"] == 12
    assert c.verdict in ("agree", "partly")


@pytest.mark.slow
def test_tuning_row():
    c = cc.tuning_claim(False)
    assert c.values["initial_worst_margin"] < 0.0
    assert c.values["final_worst_margin"] >= -1e-6
    assert c.verdict == "agree", c.measured


@pytest.mark.slow
def test_trajectory_needs_a_good_model():
    c = cc.disturbance_claim(False)
    assert c.values["open_loop_error_disturbed"] > 0.1
    assert c.verdict == "agree"


def test_precision_landing_row_reads_the_trial():
    from drake_quad.reproduce.trial import trial_table
    _, rows = trial_table(None)
    out = {c.variant: c for c in cs.precision_claims(rows)}
    r = rows["thesis_landing"]
    c = out["retrieval landings"]
    assert c.values["inside_zone_ci_low"] == r["raw"]["inside_zone"][
        "ci_low"]
    assert c.values["touchdown_p95"] == pytest.approx(np.percentile(
        r["speeds"], 95))
    assert c.verdict == c.rule.judge(c.values).value
    assert c.rule.judge(dict(c.values, crashes=1)) is not Verdict.AGREE
    if "thesis_mission" not in rows:
        assert out["whole missions"].verdict == "not run"


@pytest.mark.slow
def test_system_rows_from_the_mission():
    fsm = cs.fsm_claim(False)
    assert fsm.values["deployment_modes_entered"] == 1.0
    assert fsm.values["retrieval_modes_entered"] == 1.0
    assert fsm.verdict == "agree"
    sw = cs.switch_claim(False)
    assert math.isfinite(sw.values["min_dwell"])
    assert sw.verdict == sw.rule.judge(sw.values).value
