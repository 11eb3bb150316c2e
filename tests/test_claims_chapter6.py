"""The Chapter 6 claim rows of Sections 6.2-6.4.2 and 6.4.4 (claims_tracking,
claims_payload): each test re-measures the row's values from the run's log
itself, checks the row carries them, and that the verdict is the rule on
those values; one case per claim must fail (values that break the claim,
or the inverted closed form)."""

import math

import numpy as np
import pytest

from drake_quad.control import AdrcGains, BacksteppingGains
from drake_quad.experiments import plant_config
from drake_quad.reproduce import claims_payload as cp
from drake_quad.reproduce import claims_tracking as ct
from drake_quad.reproduce import runs
from drake_quad.reproduce.claim import RULEBOOK
from drake_quad.reproduce.rules import Verdict


def _settling(t, e, band):
    """Independent of claims_tracking: the last sample outside the band;
    inf if the run ends outside it."""
    outside = np.abs(e) > band
    if outside[-1]:
        return math.inf
    idx = np.nonzero(outside)[0]
    return float(t[idx.max()]) if len(idx) else 0.0


def _check(claim, values):
    for k, v in values.items():
        assert claim.values[k] == pytest.approx(v, rel=1e-12, abs=1e-15), k
    assert claim.verdict == claim.rule.judge(values).value


def test_settling_time_of_a_run_that_ends_outside_is_inf():
    t = np.linspace(0.0, 1.0, 11)
    assert ct.settling_time(t, np.ones(11), 0.5) == math.inf
    e = np.r_[np.ones(5), np.zeros(6)]
    assert ct.settling_time(t, e, 0.5) == pytest.approx(0.4)


@pytest.mark.slow
def test_tracking_rows_of_6_3_and_6_4():
    rows = {c.key: c for c in ct.tracking_claims(False)}
    for key, name, chans in (
            ("bs_plant_a_tracking", "backstepping_plant_a", ("z", "psi")),
            ("bs_xy_by_attitude", "backstepping_plant_a", ("x", "y")),
            ("bs_plant_b_tracking", "backstepping_plant_b",
             ("z", "psi", "x", "y")),
            ("adrc_plant_a_tracking", "adrc_plant_a",
             ("z", "psi", "x", "y"))):
        _, log = runs.run(name)
        v = {}
        for c in chans:
            r, y = log.reference_value(c), log.channel("state", c)
            v[f"settling_{c}"] = _settling(log.t, r - y,
                                           0.02 * abs(r[-1] - y[0]))
        _check(rows[key], v)
        assert rows[key].verdict == "agree", (key, v)
        # Must fail: a channel that never settles.
        bad = dict(v, **{f"settling_{chans[0]}": math.inf})
        assert rows[key].rule.judge(bad) is not Verdict.AGREE
    # Plant B with wind: yaw keeps 0.15 deg off its 5 deg (2 % band 0.1
    # deg), so ADRC's row is partly.
    c = rows["adrc_plant_b_tracking"]
    assert c.values["settling_psi"] == math.inf
    assert c.verdict == "partly"


def test_attitude_rows_settle_within_4_s():
    for c in ct.attitude_claims(False):
        assert c.verdict == "agree", c.measured
        assert all(v <= 4.0 for v in c.values.values())


@pytest.mark.slow
def test_gravity_and_yaw_rows():
    g = ct.gravity_claim(False)
    s, log = runs.run("adrc_plant_a")
    free = log["saturated"][:, 0] == 0
    assert g.values["max_true_minus_g_unsaturated"] == pytest.approx(
        np.max(np.abs(log.channel("true_disturbance", "z")[free] + 9.81)))
    assert g.verdict == "agree"
    y = ct.yaw_claim(False)
    q = plant_config(s).quad
    assert y.values["abs_a5_table"] == pytest.approx(
        (q.Ixx - q.Iyy) / q.Izz)
    # Over the whole run (start-up included), not a convenient window.
    assert y.values["max_yaw_estimate_table"] == pytest.approx(np.max(
        np.abs(log.channel("total_disturbance", "psi"))))
    assert y.values["max_yaw_estimate_table"] > ct.YAW_ZERO
    assert y.values["max_yaw_estimate_equal_inertia"] < ct.YAW_ZERO
    assert y.verdict == "partly"


def test_adrc_disturbance_estimate_converges_at_the_eso_slow_pole():
    # From a 5 m hover the ESO starts with F^ = 0 while the true altitude
    # disturbance is -g: the error decays at the slowest root of
    # s^3 + p1 s^2 + p2 s + p3 (Table 6.3: -1.04 rad/s), the root behind
    # the rows' 4.4 s start-up window.
    _, log = runs.run("adrc_plant_a", "{initial_state: {z: 5.0}, "
                      "reference: {x: 0.0, y: 0.0, psi_deg: 0.0}}",
                      duration=8.0)
    err = np.abs(log.channel("total_disturbance", "z")
                 - log.channel("true_disturbance", "z"))
    g = AdrcGains()
    slow = max(np.roots([1.0, g.p1, g.p2, g.p3]).real)
    k = (log.t >= 3.0) & (log.t <= 7.5)
    rate = np.polyfit(log.t[k], np.log(err[k]), 1)[0]
    assert rate == pytest.approx(slow, rel=0.01)
    assert math.log(100.0) / -slow == pytest.approx(4.42, abs=0.01)


def test_wind_rows():
    follow, atten = ct.wind_claims(False)
    assert follow.values["lag_closed_form"] == pytest.approx(0.896,
                                                             abs=5e-4)
    # The measured lag agrees with the closed form (its 2 rad/s fit).
    assert follow.values["lag_measured_z"] == pytest.approx(
        follow.values["lag_closed_form"], abs=0.02)
    assert follow.verdict == "disagree"
    s, log = runs.run("adrc_plant_b_wind")
    k = log.t >= 10.0
    amp = ct.sinusoid_amplitude(
        log.t[k], log.channel("state", "z")[k] - log.reference_value("z")[k],
        2.0)
    assert amp / (0.25 / 4.0) <= atten.values["max_amplitude_ratio"]
    assert atten.verdict == "agree"
    assert atten.rule.judge({"max_amplitude_ratio": 1.0}) is \
        Verdict.DISAGREE


def test_arm_row():
    c = ct.arm_claim(False)
    _, log = runs.run("arm_pd")
    assert c.values["final_extension_error"] == pytest.approx(
        abs(log["arm_state"][-1, 0] - 0.10))
    assert c.verdict == "agree"


@pytest.mark.slow
def test_payload_rows_and_the_offset_closed_form():
    rows = {c.key: c for c in cp.payload_claims(False)}
    g = BacksteppingGains()
    k = g.p7 * g.p8 + 1.0
    off = {}
    for ev in ("drop", "pickup"):
        for c in ("backstepping", "adrc"):
            _, log = cp.event_run(ev, c, False)
            late = log.t >= log.t[-1] - 1.0
            off[ev, c] = float(np.mean(log.channel("state", "z")[late] - 5.0))
    # -g (m/m_model - 1)/(p7 p8 + 1): pick-up 2.0 kg flown on a 1.8 kg
    # model, drop 1.8 kg on a 2.0 kg model (docs/closed_forms.md).
    assert off["pickup", "backstepping"] == pytest.approx(
        -9.81 * (2.0 / 1.8 - 1.0) / k, rel=1e-6)
    assert off["drop", "backstepping"] == pytest.approx(
        -9.81 * (1.8 / 2.0 - 1.0) / k, rel=1e-4)
    _check(rows["bs_weaker_than_adrc"], {
        "bs_drop_offset": abs(off["drop", "backstepping"]),
        "bs_pickup_offset": abs(off["pickup", "backstepping"]),
        "adrc_over_bs_drop": abs(off["drop", "adrc"] / off["drop",
                                                          "backstepping"]),
        "adrc_over_bs_pickup": abs(off["pickup", "adrc"]
                                   / off["pickup", "backstepping"])})
    _check(rows["adrc_payload_compensated"], {
        "adrc_drop_offset": abs(off["drop", "adrc"]),
        "adrc_pickup_offset": abs(off["pickup", "adrc"])})
    for key in ("bs_drop_kink", "payload_offset_closed_form",
                "adrc_payload_compensated", "bs_weaker_than_adrc",
                "bs_pickup_liftoff"):
        assert rows[key].verdict == "agree", (key, rows[key].measured)
    # Must fail: the inverted closed form g (m_model/m - 1)/(p7 p8 + 1),
    # judged by the same tolerance, is thousands of tolerances off.
    inverted = 9.81 * (1.8 / 2.0 - 1.0) / k
    tol = cp.step_residual(g.p7, g.p8, 8.0) + 1e-9
    err = abs(off["pickup", "backstepping"] / inverted - 1.0) / tol
    v = dict(rows["payload_offset_closed_form"].values,
             pickup_error_in_tolerances=err)
    assert err > 1e3
    assert RULEBOOK["payload_offset_closed_form"].judge(v) is \
        Verdict.DISAGREE


def test_pickup_lifts_off_during_the_coupling():
    c = {x.key: x for x in cp.payload_claims(False)}["bs_pickup_liftoff"]
    s, log = cp.event_run("pickup", "backstepping", False)
    z = log.channel("state", "z")
    skid = plant_config(s).quad.skid_height
    first = log.t[np.argmax(z > skid + cp.LIFT)]
    assert c.values["liftoff_time"] == pytest.approx(first)
    assert first < 1.0 and z.min() > skid - 0.005
    assert log["ground_effect"][0, 0] == pytest.approx(2.0)  # capped G
