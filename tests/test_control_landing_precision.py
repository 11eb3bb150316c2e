"""The imu_aided landing controller's horizontal hold (Eq 4.45 critically
damped at 5 rad/s) against Table 6.3's position loop (a pole at -0.58
rad/s) on the same light-Dryden retrieval landings from 5 m."""

import dataclasses

import numpy as np

import drake_quad.campaigns.landing_loop as landing_loop
from drake_quad.campaigns import kinds
from drake_quad.campaigns.mc_schema import load_montecarlo
from drake_quad.campaigns.sampling import draw_sample, sample_seed
from drake_quad.control import gains


def _errors(cfg, samples):
    rows = kinds.run_landing_batch(cfg, samples)
    assert all(r["outcome"] != "crash" for r in rows)
    return (np.array([r["landing_error"] for r in rows]),
            np.array([r["touchdown_speed"] for r in rows]))


def test_the_stiff_position_loop_lands_closer_without_landing_harder(
        monkeypatch):
    cfg = load_montecarlo("mc_landing_dryden_light_imu_aided")
    samples = [draw_sample(cfg, sample_seed(cfg.seed, i)) for i in range(100)]
    stiff, stiff_speed = _errors(cfg, samples)

    shipped = gains.landing_controller_gains

    def table_6_3_position_loop(name):
        lc = shipped(name)
        t63 = gains.AdrcGains()
        return dataclasses.replace(lc, gains=dataclasses.replace(
            lc.gains, k1_x=t63.k1_x, k2_x=t63.k2_x, k1_y=t63.k1_y,
            k2_y=t63.k2_y))
    monkeypatch.setattr(landing_loop, "landing_controller_gains",
                        table_6_3_position_loop)
    soft, soft_speed = _errors(cfg, samples)

    # The camera estimate's own error (vision_sigma 0.02 m per axis) is in
    # both; what the loop adds is the tracking error of the descent.
    assert np.percentile(stiff, 95) < 0.8 * np.percentile(soft, 95)
    assert np.median(stiff) < 0.8 * np.median(soft)
    assert stiff.max() < 0.12                          # the zone of reach
    assert np.percentile(stiff_speed, 95) <= \
        1.05 * np.percentile(soft_speed, 95)
