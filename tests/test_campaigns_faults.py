"""Faults as data: the mode-keyed fault systems of mission/faults.py against
closed forms (start at the k-th entry of a supervisor mode plus the delay,
1-cosine gust, blackout window), the true-vehicle parameters, validation
with field paths, and their wiring into MakeMissionDiagram."""

import math

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, TrajectorySource
from pydrake.trajectories import PiecewisePolynomial

from drake_quad.mission.faults import (
    CameraBlackout, ModeTriggeredGust, rotor_limits, true_parameters)
from drake_quad.mission.supervisor.modes import Mode
from drake_quad.mission.scenario import (
    CameraBlackoutSection, FaultSection, GustSection, load_mission,
    short_scenario)
from drake_quad.plants.parameters import QuadrotorParams
from drake_quad.plants.quadrotor import P, PlantConfig
from drake_quad.scenario.sections import DrydenSection

PERIOD = 0.01
# Supervisor mode over time: TAKEOFF, HOVER_CAMERA from 1.0 s, ALIGN from
# 3.0 s, HOVER_CAMERA again from 5.0 s, ALIGN from 6.0 s.
MODE_TIMES = [0.0, 1.0, 3.0, 5.0, 6.0, 20.0]
MODES = [Mode.TAKEOFF, Mode.HOVER_CAMERA, Mode.ALIGN, Mode.HOVER_CAMERA,
         Mode.ALIGN, Mode.ALIGN]


def _with_modes(system, extra=None):
    b = DiagramBuilder()
    mode = b.AddSystem(TrajectorySource(PiecewisePolynomial.ZeroOrderHold(
        MODE_TIMES, np.array([[float(int(m)) for m in MODES]]))))
    sys_ = b.AddSystem(system)
    b.Connect(mode.get_output_port(), sys_.GetInputPort("mode"))
    if extra is not None:
        src = b.AddSystem(ConstantVectorSource([extra]))
        b.Connect(src.get_output_port(), sys_.GetInputPort("enabled_in"))
    d = b.Build()
    sim = Simulator(d)
    return sim, sys_


def _sample(sim, system, port, times):
    out = []
    for t in times:
        sim.AdvanceTo(t)
        ctx = system.GetMyContextFromRoot(sim.get_context())
        out.append(system.GetOutputPort(port).Eval(ctx).copy())
    return np.array(out)


def test_camera_blackout_starts_delay_after_the_kth_mode_entry():
    # Second entry of HOVER_CAMERA (5.0 s) + 0.5 s, for 1.0 s: blind in
    # [5.5, 6.5) (to within one 10 ms sampling period), open otherwise.
    gate = CameraBlackout(CameraBlackoutSection(
        start_mode="HOVER_CAMERA", occurrence=2, delay=0.5, length=1.0),
        PERIOD)
    sim, g = _with_modes(gate, extra=1.0)
    times = [1.2, 1.8, 5.4, 5.52, 6.0, 6.49, 6.53, 9.0]
    got = _sample(sim, g, "enabled", times)[:, 0]
    np.testing.assert_array_equal(got, [1, 1, 1, 0, 0, 0, 1, 1])
    start = g.start_time(g.GetMyContextFromRoot(sim.get_context()))
    assert 5.5 <= start <= 5.5 + PERIOD


def test_camera_blackout_without_length_lasts_to_the_end():
    gate = CameraBlackout(CameraBlackoutSection(start_mode="HOVER_CAMERA"),
                          PERIOD)
    sim, g = _with_modes(gate, extra=1.0)
    got = _sample(sim, g, "enabled", [0.5, 0.99, 1.02, 4.0, 19.0])[:, 0]
    np.testing.assert_array_equal(got, [1, 1, 0, 0, 0])


def test_gust_is_one_minus_cosine_from_its_mode():
    drag = QuadrotorParams().drag_translation
    sec = GustSection(start_mode="ALIGN", delay=1.0, length=2.0,
                      peak_speed=3.0, direction=[0.0, 2.0, 0.0])
    gust = ModeTriggeredGust(sec, PERIOD, drag=drag)
    sim, g = _with_modes(gust)
    # First ALIGN entry at 3.0 s -> gust over [4.0, 6.0], peak at 5.0 s.
    times = [3.9, 4.5, 5.0, 5.5, 6.2]
    w = _sample(sim, g, "wind", times)
    start = g.start_time(g.GetMyContextFromRoot(sim.get_context()))
    assert 4.0 <= start <= 4.0 + PERIOD
    for t, row in zip(times, w):
        tau = t - start
        v = 0.5 * 3.0 * (1 - math.cos(2 * math.pi * tau / 2.0)) \
            if 0 <= tau <= 2.0 else 0.0
        # Rows (phi, theta, psi, z, x, y); direction normalised to +y.
        np.testing.assert_allclose(row, [0, 0, 0, 0, 0, drag * v],
                                   atol=1e-12)
    assert w[2, 5] == pytest.approx(drag * 3.0, rel=1e-3)


def test_true_parameters_scale_mass_inertia_and_capsule():
    cfg = PlantConfig(model="B")
    p0 = cfg.parameter_vector()
    f = FaultSection(mass_factor=1.1, inertia_factors=[0.9, 1.05, 0.95],
                     capsule_mass_factor=2.5)
    p = true_parameters(p0, f, cfg.capsule.mass)
    assert p[P["m0"]] == pytest.approx(1.1 * p0[P["m0"]])
    assert p[P["m1"]] == pytest.approx(1.1 * p0[P["m1"]]
                                       + 1.5 * cfg.capsule.mass)
    for s in "01":
        assert p[P["Ixx" + s]] == pytest.approx(0.9 * p0[P["Ixx" + s]])
        assert p[P["Iyy" + s]] == pytest.approx(1.05 * p0[P["Iyy" + s]])
        assert p[P["Izz" + s]] == pytest.approx(0.95 * p0[P["Izz" + s]])
    assert p[P["g"]] == p0[P["g"]]
    assert rotor_limits(FaultSection(rotor_limit_factors=[0.75, 1, 1, 0.9]),
                        QuadrotorParams()) == (525.0, 700.0, 700.0, 630.0)


@pytest.mark.parametrize("text, path", [
    ("{faults: {gust: {start_mode: DESCNED}}}", r"mission\.faults\.gust\.start_mode"),
    ("{faults: {gust: {length: 0.0}}}", r"mission\.faults\.gust\.length"),
    ("{faults: {camera_blackout: {occurrence: 0}}}",
     r"mission\.faults\.camera_blackout\.occurrence"),
    ("{faults: {rotor_limit_factors: [1, 1, 0.2, 1]}}",
     r"mission\.faults\.rotor_limit_factors\[2\]"),
    ("{faults: {inertia_factors: [1, 1]}}", r"mission\.faults\.inertia_factors"),
    ("{faults: {turbulence: {wind_speed_20ft: -1}}}",
     r"mission\.faults\.turbulence\.wind_speed_20ft"),
    ("{faults: {gust: {peek_speed: 2}}}", r"mission\.faults\.gust\.peek_speed"),
])
def test_bad_faults_name_the_field(text, path):
    with pytest.raises(ValueError, match=path):
        load_mission(overrides=text)


def test_mission_diagram_holds_the_fault_systems_only_when_asked():
    import drake_quad.mission.diagram as md
    s = short_scenario(faults=FaultSection(
        rotor_limit_factors=[0.75, 1.0, 1.0, 1.0],
        gust=GustSection(start_mode="DESCEND", delay=1.0),
        camera_blackout=CameraBlackoutSection(start_mode="HOVER_CAMERA",
                                              length=4.0),
        turbulence=DrydenSection(heading=1.0, state_seed=3)))
    d = md.MakeMissionDiagram(s)
    assert d.GetSubsystemByName("mixer").limits == (525.0, 700.0, 700.0,
                                                    700.0)
    for name in ("camera_blackout", "wind_gust", "wind_dryden",
                 "wind_sinusoid"):
        assert d.HasSubsystemNamed(name), name
    plain = md.MakeMissionDiagram(short_scenario())
    assert plain.GetSubsystemByName("mixer").limits == (700.0,) * 4
    for name in ("camera_blackout", "wind_gust", "wind_dryden"):
        assert not plain.HasSubsystemNamed(name), name
