"""The mission variants (Dryden, gust, per-rotor limits, blind camera) against
closed forms, and their substitution into MakeMissionDiagram."""

import math

import numpy as np
import pytest

from drake_quad.campaigns.mission_variants import (
    CameraBlackout, CompositeWind, DiscreteGust, PerRotorLimitMixer,
    mission_variant)
from drake_quad.campaigns.turbulence import DrydenParams
from drake_quad.plants.mixer import U_from_rotor_speeds, rotor_speeds_from_U
from drake_quad.plants.parameters import QuadrotorParams


def _mix(mixer, U):
    ctx = mixer.CreateDefaultContext()
    mixer.GetInputPort("U_command").FixValue(ctx, U)
    return (mixer.GetOutputPort("U").Eval(ctx),
            mixer.GetOutputPort("rotor_speeds").Eval(ctx),
            mixer.GetOutputPort("Omega_r").Eval(ctx)[0],
            mixer.GetOutputPort("saturated").Eval(ctx)[0])


def test_per_rotor_limit_mixer_is_eq_3_8_then_3_7_with_one_limit_per_rotor():
    q = QuadrotorParams()
    hover = [2.0 * 9.81, 0.3, -0.2, 0.01]
    # Below every limit it is the plant's mixer: achieved U = commanded U.
    U, w, Om, sat = _mix(PerRotorLimitMixer(params=q, limits=(700,) * 4),
                         hover)
    w_ref, _, _ = rotor_speeds_from_U(hover, q)
    np.testing.assert_allclose(w, w_ref, rtol=1e-12)
    np.testing.assert_allclose(U, hover, rtol=1e-9, atol=1e-12)
    assert Om == pytest.approx(-w[0] + w[1] - w[2] + w[3]) and sat == 0.0
    # Rotor 1 limited below its Eq 3.8 speed: it sits at the limit, the
    # others are unchanged, and U is Eq 3.7 of those speeds.
    limit = 0.9 * w_ref[0]
    U, w, Om, sat = _mix(PerRotorLimitMixer(
        params=q, limits=(limit, 700, 700, 700)), hover)
    assert w[0] == pytest.approx(limit)
    np.testing.assert_allclose(w[1:], w_ref[1:], rtol=1e-12)
    np.testing.assert_allclose(U, U_from_rotor_speeds(w, q), rtol=1e-12)
    assert sat == 1.0 and U[0] < hover[0]


def test_discrete_gust_is_one_minus_cosine():
    g = DiscreteGust(start=2.0, length=2.0, peak_speed=3.0,
                     direction=(0.0, 1.0, 0.0))
    t = np.array([1.0, 2.0, 2.5, 3.0, 4.0, 5.0])
    w = g.wind(t)
    k = 0.3729
    np.testing.assert_allclose(w[5], k * np.array([0, 0, 1.5, 3.0, 0, 0]),
                               atol=1e-12)
    np.testing.assert_allclose(w[[0, 1, 2, 3, 4]], 0.0)
    # The Drake trajectory follows it (first-order hold on 41 knots).
    traj = g.trajectory()
    assert traj.value(3.0)[5, 0] == pytest.approx(k * 3.0, rel=1e-3)
    with pytest.raises(ValueError, match="length"):
        DiscreteGust(start=0.0, length=0.0)


def test_camera_blackout_gates_the_enabled_signal_in_its_window():
    gate = CameraBlackout(start=1.0, end=2.0)
    ctx = gate.CreateDefaultContext()
    gate.GetInputPort("enabled_in").FixValue(ctx, [1.0])
    for t, expect in ((0.5, 1.0), (1.0, 0.0), (1.9, 0.0), (2.0, 1.0)):
        ctx.SetTime(t)
        assert gate.GetOutputPort("enabled").Eval(ctx)[0] == expect


def test_composite_wind_sums_its_parts():
    from drake_quad.plants.disturbances import WindParams
    g = DiscreteGust(start=0.0, length=2.0, peak_speed=2.0)
    wind = CompositeWind(params=WindParams(), gust=g)
    ctx = wind.CreateDefaultContext()
    ctx.SetTime(1.0)
    expected = WindParams().value(1.0) + g.wind(1.0)[:, 0]
    np.testing.assert_allclose(wind.GetOutputPort("wind").Eval(ctx), expected,
                               rtol=1e-9)


def test_mission_variant_hooks_build_the_variant():
    import drake_quad.mission.diagram as md
    from drake_quad.campaigns import montecarlo as mc
    scenario = mc.mission_scenario_for(
        mc.montecarlo_from_dict({"kind": "mission"}), None)
    assert mission_variant() == {}
    d = md.MakeMissionDiagram(scenario, **mission_variant(
        dryden=DrydenParams(), gust=DiscreteGust(start=5),
        rotor_limits=(500, 700, 700, 700), camera_blackout=(10.0, 12.0)))
    assert isinstance(d.GetSubsystemByName("wind"), CompositeWind)
    assert d.GetSubsystemByName("wind").dryden is not None
    assert d.GetSubsystemByName("mixer").limits == (500, 700, 700, 700)
    assert isinstance(d.GetSubsystemByName("camera_blackout"), CameraBlackout)
    plain = md.MakeMissionDiagram(scenario)
    assert not plain.HasSubsystemNamed("camera_blackout")
