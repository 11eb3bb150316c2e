"""The claims of Sections 6.2-6.4 that the reproduce report gives a verdict
(drake_quad.reproduce.claims), asserted against the same thresholds on full
runs of the real closed loop, and the ESO's closed form against its state
space."""

import math

import numpy as np
import pytest

from drake_quad.reproduce import claims as cl
from drake_quad.reproduce.landing_study import (
    landing_numbers, profile_peak_rate, run_variant)
from drake_quad.control import AdrcGains, PROFILES
from drake_quad.control.eso import eso_matrices
from drake_quad.experiments import plant_config


def _state_space_lag(omega):
    """|1 - F^/F| at j omega from eso_matrices' (A, B_y) of the altitude
    ESO (Eq 4.66), with the plant c'' = F seen through y = c = F / s^2."""
    A, By, _, layout = eso_matrices(AdrcGains())
    k = layout.channels.index("z")
    s = 1j * omega
    x = np.linalg.solve(s * np.eye(A.shape[0]) - A, By[:, k])
    H = x[layout.disturbance("z")] / s ** 2
    return abs(1.0 - H)


def test_wind_lag_of_table_6_3_eso_closed_form_and_state_space():
    # Section 6.4.2: with Table 6.3 (p1 29.57, p2 2907, p3 3000) the ESO's
    # estimate of the n = 2 rad/s wind misses ~90 % of it.
    lag = cl.eso_disturbance_lag(AdrcGains().eso_gains(), 2.0)
    assert lag == pytest.approx(_state_space_lag(2.0), rel=1e-9)
    assert lag == pytest.approx(0.896, abs=0.005)
    c = cl.claim_wind_tracking()
    assert c.verdict == cl.DISAGREE and "0.896" in c.measured
    # The bandwidth that makes the claim true: |1 - H(j2)| = 0.2 exactly.
    w = cl.bandwidth_for_lag(0.2, 2.0)
    assert cl.eso_disturbance_lag((3 * w, 3 * w * w, w ** 3), 2.0) \
        == pytest.approx(0.2, rel=1e-6)
    # A slower observer misses more of the wind.
    assert cl.eso_disturbance_lag((3 * 0.5 * w, 3 * (0.5 * w) ** 2,
                                   (0.5 * w) ** 3), 2.0) > 0.2


def test_profile_peak_rate_closed_form():
    # Eq 4.85 sampled densely against alpha beta / (4 (1 + gamma)).
    from drake_quad.control import landing_profile
    L1 = PROFILES["L1"]
    t = np.linspace(0.0, 3.0, 300001)
    _, dz, _ = landing_profile(t, L1)
    assert np.max(-dz) == pytest.approx(
        profile_peak_rate(L1.alpha, L1.beta, L1.gamma), rel=1e-6)


def test_landing_as_written_falls_freely_and_bounces():
    # Section 6.4.3 claims a landing without bounce; the scenario as written
    # starts the ESO at F^ = 0, so U1 ~ 0 while the estimate catches up.
    s, log, n = run_variant("as_written")
    cfg = plant_config(s)
    assert cl.free_fall_time(log, cfg.mass(True), cfg.quad.gravity) > 0.3
    assert n.touchdown_speed > 2.0 and n.bounce_height > 0.2
    assert n.touchdown_time < 1.5
    # The noise is not the cause: sigma_z = 0 crashes alike.
    _, _, nn = run_variant("no_noise")
    assert nn.touchdown_speed == pytest.approx(n.touchdown_speed, rel=0.15)
    assert nn.bounce_height > 0.2


def test_warm_started_landing_is_the_thesis_landing():
    # The same scenario with the ESO started at the hover's F = -g: soft
    # touchdown, no bounce (Section 6.4.3), and Fig 6.56's aggressive U1
    # ends by 2.5 s.
    s, log, n = run_variant("warm_start")
    assert 1.5 < n.touchdown_time < 3.0
    cfg = plant_config(s)
    c = cl.claim_aggressive_u1(log, cfg.mass(True), cfg.quad.gravity, cfg)
    assert c.verdict == cl.AGREE, c.measured
    # It still ends on the skids (Eq 4.85 ends at 0.150 m).
    assert log.channel("state", "z")[-1] == pytest.approx(0.15, abs=0.01)


def test_warm_started_landing_claim_is_decided_over_noise_draws():
    # One noise draw does not decide "lands without bouncing": the verdict
    # follows the rule over the draws, and each draw's numbers are the
    # landing's own (touched down, no bounce of the 0.4 m class of the
    # cold-started landing).
    seeds = cl.WARM_START_SEEDS[:3]
    numbers = [run_variant("warm_start", seed=k)[2] for k in seeds]
    soft = [n.touchdown_speed <= cl.SOFT_TOUCHDOWN for n in numbers]
    calm = [s and n.bounce_height <= cl.NO_BOUNCE
            for s, n in zip(soft, numbers)]
    expected = (cl.AGREE if all(calm) else cl.PARTLY if all(soft)
                else cl.DISAGREE)
    c = cl.claim_warm_start_over_seeds(seeds)
    assert c.verdict == expected, c.measured
    assert all(1.5 < n.touchdown_time < 3.0 for n in numbers)
    assert max(n.bounce_height for n in numbers) < 0.2


def test_landing_numbers_touchdown_and_bounce_detection():
    # A synthetic log with a known drop and one hop of 0.1 m.
    from drake_quad.analysis.logging import SimulationLog
    t = np.linspace(0.0, 2.0, 201)
    z = np.where(t < 1.0, 1.0 - 0.85 * t, 0.15 + 0.1 * np.sin(
        np.pi * np.clip(t - 1.0, 0.0, 0.5) / 0.5))
    vz = np.gradient(z, t)
    state = np.zeros((t.size, 12))
    state[:, 6], state[:, 7] = z, vz
    ref = np.zeros((t.size, 18))
    ref[:, 9] = z
    log = SimulationLog(t=t, signals={"state": state, "reference": ref})
    n = landing_numbers(log, 0.15)
    assert n.touchdown_time == pytest.approx(1.0, abs=0.011)
    assert n.touchdown_speed == pytest.approx(0.85, rel=0.02)
    assert n.bounce_height == pytest.approx(0.1, abs=1e-3)


def test_noise_modified_eso_beats_the_plain_eso():
    # Eq 4.75/4.76 against Eq 4.66 under sigma_z = 0.14 m (Fig 6.54).
    c = cl.claim_noise_std(quick=False)
    assert c.verdict == cl.AGREE, c.measured


def test_uncompensated_landing_hangs_in_ground_effect():
    # Figs 6.50/6.51: b0 without G; the vehicle hangs above the skids
    # where the compensated landing (b0 = G) touches down.
    s, log, n = run_variant("warm_start_slow_no_G")
    skid = plant_config(s).quad.skid_height
    assert math.isnan(n.touchdown_time)
    assert log.channel("state", "z")[-1] - skid > 0.03
    _, _, nc = run_variant("warm_start_slow")
    assert nc.touchdown_speed < cl.SOFT_TOUCHDOWN


def test_pickup_claims():
    # Section 6.3.3 (backstepping keeps the closed-form offset of the
    # unmodelled 0.2 kg) and 6.4.2 (ADRC compensates); Fig 6.23's inset.
    rows = cl.pickup_claims(quick=False)
    assert [r.verdict for r in rows] == [cl.AGREE] * 3, [r.measured
                                                         for r in rows]


def test_roll_pitch_5deg_references_tracked():
    # Section 6.2's 5 deg roll/pitch references (position loop off).
    rows = cl.attitude_claims(quick=False)
    assert [r.verdict for r in rows] == [cl.AGREE, cl.AGREE], \
        [r.measured for r in rows]
