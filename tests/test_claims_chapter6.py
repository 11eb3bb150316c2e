"""The thesis's Chapter 6 claims, checked by numbers on short runs of the
shipped scenarios (the real controllers, plant, mixer and Simulator)."""

import math

import numpy as np
import pytest

from drake_quad.analysis.simulation import run_scenario
from drake_quad.control.gains import AdrcGains, BacksteppingGains
from drake_quad.experiments import load_scenario, plant_config
from drake_quad.scenario.catalog import scenario_file


def _run(name, text=None):
    s = load_scenario(scenario_file(name), scenario_text=text)
    return s, run_scenario(s).log


def _final_errors(log, channels=("z", "x", "y", "psi")):
    return {c: float(log.reference_value(c)[-1] - log.channel("state", c)[-1])
            for c in channels}


def test_backstepping_tracks_plant_a():
    # 6.3.1: z = x = y = 5 m, yaw 5 deg from the skids.
    _, log = _run("backstepping_plant_a", "{duration: 8.0}")
    e = _final_errors(log)
    assert abs(e["z"]) < 0.01 and abs(e["psi"]) < math.radians(0.05)
    assert abs(e["x"]) < 0.1 and abs(e["y"]) < 0.1, e   # 2 % of the 5 m step


def test_adrc_tracks_plant_a():
    # 6.4.1 with the ESO of Eq 4.66 and Table 6.3 gains.
    _, log = _run("adrc_plant_a", "{duration: 10.0}")
    e = _final_errors(log)
    assert abs(e["z"]) < 0.01 and abs(e["psi"]) < math.radians(0.05)
    assert abs(e["x"]) < 0.1 and abs(e["y"]) < 0.1, e


@pytest.mark.parametrize("controller", ["backstepping", "adrc"])
def test_each_controller_tracks_plant_b_from_hover(controller):
    # Plant B (drag, ground effect, CoM offset, wind), 1 m lateral steps
    # and 5 deg yaw from a 5 m hover.
    _, log = _run("adrc_plant_b_wind",
                  "{duration: 8.0, initial_state: {z: 5.0}, "
                  "reference: {x: 1.0, y: 1.0}, payload: {coupling_force: 0},"
                  f" controller: {{type: {controller}}}}}")
    late = log.t >= 6.0
    for c, tol in (("z", 0.1), ("x", 0.1), ("y", 0.1),
                   ("psi", math.radians(1.0))):
        err = log.channel("state", c)[late] - log.reference_value(c)[late]
        assert np.max(np.abs(err)) < tol, (controller, c, np.max(np.abs(err)))


def test_backstepping_tracks_plant_b_thesis_scenario():
    # From the skids with the Section 6.2 steps the rotors saturate at
    # take-off; the mixer keeps roll/pitch (attitude priority) and gives up
    # collective thrust, so the vehicle climbs a little slower but keeps its
    # attitude.
    _, log = _run("backstepping_plant_b", "{duration: 8.0}")
    e = _final_errors(log)
    assert all(abs(v) < 0.2 for v in e.values()), e


def test_capsule_drop_backstepping_keeps_offset_adrc_recovers():
    text = "{duration: 9.0, payload: {drop_time: 3.0}, controller: {type: %s}}"
    s, bs = _run("capsule_drop", text % "backstepping")
    _, ad = _run("capsule_drop", text % "adrc")
    late = bs.t >= 8.0
    off_bs = float(np.mean(bs.channel("state", "z")[late] - 5.0))
    off_ad = float(np.mean(ad.channel("state", "z")[late] - 5.0))
    # Closed form: the controller's model keeps m-bar = 2.0 kg, the plant
    # weighs 1.8 kg; the excess acceleration g (2.0/1.8 - 1) against the
    # altitude error stiffness p7 p8 + 1 of Eq 4.38's error dynamics.
    cfg, g = plant_config(s), BacksteppingGains()
    predicted = cfg.quad.gravity * (cfg.mass(True) / cfg.mass(False) - 1.0) \
        / (g.p7 * g.p8 + 1.0)
    assert off_bs == pytest.approx(predicted, rel=0.15)
    assert off_bs > 0.05                          # 6.3.3: does not recover
    assert abs(off_ad) < 0.25 * off_bs            # 6.4.2: compensated
    # Before the drop both hold 5 m.
    before = (bs.t > 2.0) & (bs.t < 3.0)
    assert np.max(np.abs(bs.channel("state", "z")[before] - 5.0)) < 0.01


def test_adrc_disturbance_estimate_converges_at_the_eso_slow_pole():
    # From a 5 m hover the ESO starts with F^ = 0 while the true altitude
    # disturbance is -g: the error must decay at the slowest root of
    # s^3 + p1 s^2 + p2 s + p3 (Table 6.3: about -1.03 rad/s).
    _, log = _run("adrc_plant_a", "{duration: 8.0, initial_state: {z: 5.0},"
                  " reference: {x: 0.0, y: 0.0, psi_deg: 0.0}}")
    err = np.abs(log.channel("total_disturbance", "z")
                 - log.channel("true_disturbance", "z"))
    assert np.mean(log.channel("true_disturbance", "z")) == \
        pytest.approx(-9.81, abs=1e-6)            # 6.4.1: "effect of gravity"
    g = AdrcGains()
    slow = max(np.roots([1.0, g.p1, g.p2, g.p3]).real)
    k = (log.t >= 3.0) & (log.t <= 7.5)
    rate = np.polyfit(log.t[k], np.log(err[k]), 1)[0]
    assert rate == pytest.approx(slow, rel=0.1)
    assert err[-1] < 0.01 * 9.81


def test_yaw_disturbance_estimate_is_zero_when_a5_is_zero():
    # 6.4.1: F_psi = a5 phi' theta' with a5 = (Ixx - Iyy)/Izz. Table 6.1's
    # Plant A has Ixx != Iyy; with Iyy = Ixx the yaw estimate must vanish.
    text = ("{duration: 4.0, initial_state: {z: 5.0}, reference: {x: 0.3, "
            "y: 0.3, psi_deg: 0.0}%s}")
    _, zero = _run("adrc_plant_a", text % ", plant: {quad: {Iyy: 0.018}}")
    _, table = _run("adrc_plant_a", text % "")
    # The ESO starts with F^ = 0 (told nothing), so the first ~0.05 s
    # saturate the rotors; the shortfall of the commanded U4 is a true yaw
    # disturbance then. Once the rotors are clear (and a second has passed
    # for the ESO's slow pole), a5 = 0 leaves nothing to estimate.
    clear = zero.t >= 1.0
    assert zero["saturated"][clear].max() == 0.0
    assert np.max(np.abs(zero.channel("true_disturbance", "psi")[clear])) \
        < 1e-9
    f_zero = np.abs(zero.channel("total_disturbance", "psi"))
    # ~0: the leftover of the start-up transient, decaying at the ESO's
    # slow pole (about 1 rad/s), small against the 9.81 m/s^2 of altitude.
    assert np.max(f_zero[clear]) < 2e-3
    assert np.max(f_zero[zero.t >= 3.5]) <= max(0.5 * np.max(f_zero[clear]),
                                                1e-9)
    # With Table 6.1's inertia (a5 = 0.286) the true yaw disturbance
    # a5 phi' theta' is not zero.
    true = np.abs(table.channel("true_disturbance", "psi"))
    assert np.max(true[clear]) > 1e-4


def test_landing_does_not_amplify_noise():
    # Section 6.4.3's noise claim only: the landing itself (touchdown speed,
    # bounce) is judged in test_claims_fidelity.py, where the scenario as
    # written disagrees (the ESO starts at F^ = 0: free fall).
    s, log = _run("adrc_landing")
    z = log.channel("state", "z")
    zh = log.channel("estimated_state", "z")
    sigma = s.noise.sigma["z"]
    meas = log.channel("measured_state", "z") - z
    assert np.std(meas) == pytest.approx(sigma, rel=0.1)  # the noise is there
    for a, b in ((0.0, 1.0), (3.0, 6.0)):                 # hover; on skids
        k = (log.t >= a) & (log.t < b)
        assert np.std(zh[k] - z[k]) < 0.6 * sigma, (a, b)
    # It ends on its skids at the profile's end height 0.150 m (Eq 4.85, L1)
    # after its bounce.
    assert z[-1] == pytest.approx(0.150, abs=0.01)


def test_pickup_overcomes_ground_effect_and_coupling():
    _, log = _run("capsule_pickup", "{duration: 4.0}")
    z = log.channel("state", "z")
    assert log["ground_effect"][0, 0] == pytest.approx(2.0)  # capped G
    f_ext = np.array([log.t < 1.0])
    assert f_ext.any()
    assert z[np.searchsorted(log.t, 1.0)] > 1.0     # lifted during Eq 6.1
    assert z.min() > 0.14                            # never pushed down
    assert abs(z[-1] - 5.0) < 0.2
