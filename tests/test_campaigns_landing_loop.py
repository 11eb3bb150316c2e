"""The one retrieval-landing loop (campaigns/landing_loop.py), flown without
the campaign: in still air with exact sensors it follows Eq 4.85 down and
touches down on the camera's estimate; its mixer is the RotorMixer with the
scenario's per-rotor limits."""

import numpy as np
import pytest

from drake_quad.campaigns.landing_loop import (
    LandingLoop, MakeLandingLoopDiagram, fly_landing)
from drake_quad.control.landing_profile import (
    LandingProfileParams, MakeLandingTrajectory)
from drake_quad.mission.scenario import (
    FaultSection, GustSection, ImuSection, MissionScenario, NoiseSection)
from drake_quad.mission.supervisor.params import landing_gamma
from drake_quad.plants.mixer import RotorMixer


def _still_air(**faults):
    sections = MissionScenario(
        wind=None, noise=NoiseSection(sigma={"z": 0.0}),
        imu=ImuSection(sigma=[0.0] * 3, bias=[0.0] * 3),
        faults=FaultSection(**faults), landing_beta=2.0, landing_c=4.0)
    return LandingLoop(sections=sections, altitude=3.0, stored_xy=(0.5, -0.4),
                       estimate_xy=(1.0, 0.2), transfer_time=2.0,
                       descent_start=2.5, duration=12.0)


def test_still_air_landing_follows_eq_4_85_onto_the_estimate():
    loop = _still_air()
    flown = fly_landing(loop)
    touch, result = flown["touch"], flown["result"]
    assert result.cause is None and result.stop_reason == "landed"
    assert touch is not None and touch["t"] > loop.descent_start
    # Onto the estimate, softly.
    assert np.hypot(touch["x"] - 1.0, touch["y"] - 0.2) < 0.01
    assert touch["speed"] < 0.3 and touch["tilt"] < 0.02
    # The altitude follows Eq 4.85 (alpha 3, beta 2, c 4) during the descent.
    s = loop.sections
    ref = MakeLandingTrajectory(LandingProfileParams(
        alpha=3.0, beta=s.landing_beta, c=s.landing_c,
        gamma=landing_gamma(3.0, s.landing_final_height),
        start_time=loop.descent_start), duration=loop.duration)
    log = flown["log"]
    t, z = log.sample_times(), log.data()[6]
    window = (t > loop.descent_start + 0.5) & (z > 1.0)
    assert window.sum() > 10
    z_ref = np.array([ref.value(tk)[0, 0] for tk in t[window]])
    assert np.max(np.abs(z[window] - z_ref)) < 0.05


def test_the_loop_flies_the_one_mixer_with_per_rotor_limits():
    diagram, _ = MakeLandingLoopDiagram(_still_air(
        rotor_limit_factors=[0.9, 1.0, 1.0, 0.95]))
    mixer = diagram.GetSubsystemByName("mixer")
    assert isinstance(mixer, RotorMixer)
    assert mixer.limits == pytest.approx((630.0, 700.0, 700.0, 665.0))


def test_mode_keyed_faults_are_refused_without_a_supervisor():
    with pytest.raises(ValueError, match="gust"):
        _still_air(gust=GustSection(start_mode="DESCEND"))
