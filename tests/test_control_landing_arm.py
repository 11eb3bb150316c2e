"""Landing profile (Eq 4.85, Fig 4.3) and the arm PD (Eq 4.100, Table 6.5)."""

import numpy as np
import pytest
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, TrajectorySource

from drake_quad.control import (
    PROFILES, ArmPdController, LandingProfile, LandingProfileParams,
    MakeLandingTrajectory, landing_profile)
from drake_quad.control.arm_pd import arm_closed_loop_poles
from closed_loop import simulate_fixed_step
from drake_quad.control.gains import ArmPdGains
from drake_quad.plants import ArmParams, PrismaticArm


def test_l1_ends_at_the_skid_height():
    L1 = PROFILES["L1"]
    assert L1.final_height() == pytest.approx(5 * 0.031 / 1.031)
    assert L1.final_height() == pytest.approx(0.150, abs=5e-4)
    assert landing_profile(10.0, L1)[0] == pytest.approx(0.150, abs=5e-4)
    # Only L1 is tuned for the 0.15 m skids; L2..L5 end at a gamma/(1+gamma).
    for name, p in PROFILES.items():
        assert landing_profile(60.0, p)[0] == pytest.approx(
            p.alpha * p.gamma / (1 + p.gamma), rel=1e-9), name


@pytest.mark.parametrize("name", sorted(PROFILES))
def test_analytic_derivatives_match_finite_differences(name):
    p = PROFILES[name]
    t = np.linspace(0.0, 3.0, 3001)
    z, dz, ddz = landing_profile(t, p)
    assert np.allclose(np.gradient(z, t)[2:-2], dz[2:-2], atol=1e-4 * p.alpha)
    assert np.allclose(np.gradient(dz, t)[2:-2], ddz[2:-2],
                       atol=1e-3 * p.alpha * p.beta)
    assert np.all(np.diff(z) <= 1e-15)  # monotone descent


def test_source_system_and_cxx_trajectory_agree_with_the_function():
    p = LandingProfileParams(start_time=1.0)
    src = LandingProfile(params=p)
    ctx = src.CreateDefaultContext()
    traj = MakeLandingTrajectory(p, duration=4.0, dt=0.005)
    tsrc = TrajectorySource(traj, output_derivative_order=1)
    tctx = tsrc.CreateDefaultContext()
    for t in (0.0, 1.3, 2.0, 2.77, 4.5):
        ctx.SetTime(t)
        tctx.SetTime(t)
        want = landing_profile(t, p)
        assert src.GetOutputPort("value").Eval(ctx)[0] == pytest.approx(want[0])
        assert np.allclose(src.GetOutputPort("z_reference").Eval(ctx), want)
        got = tsrc.get_output_port().Eval(tctx)
        assert got[0] == pytest.approx(want[0], abs=1e-6)
        assert got[1] == pytest.approx(want[1], abs=1e-3)


def test_bad_profile_parameters_are_rejected():
    with pytest.raises(ValueError, match=r"LandingProfileParams\.gamma"):
        LandingProfileParams(gamma=-0.1)


def test_arm_pd_extends_ten_cm_as_the_closed_form():
    arm, gains = ArmParams(), ArmPdGains()
    b = DiagramBuilder()
    plant = b.AddSystem(PrismaticArm(arm))
    pd = b.AddSystem(ArmPdController(arm=arm, gains=gains, period=None))
    b.Connect(plant.get_output_port(), pd.GetInputPort("arm_state"))
    b.Connect(pd.GetOutputPort("U_tau"), plant.get_input_port())
    log = LogVectorOutput(plant.get_output_port(), b, publish_period=0.01)
    d = b.Build()
    ctx = d.CreateDefaultContext()
    simulate_fixed_step(d, ctx, 5.0)
    data = log.FindLog(ctx)
    t, q = data.sample_times(), data.data()[0]
    # m e'' + kd e' + kp e = 0, e = q - 0.10, e(0) = -0.10, e'(0) = 0.
    s1, s2 = arm_closed_loop_poles(mass=arm.mass, gains=gains)
    assert np.isreal(s1) and np.isreal(s2) and s1 < 0 and s2 < 0
    s1, s2 = float(np.real(s1)), float(np.real(s2))
    c1 = -0.10 * s2 / (s2 - s1)
    c2 = 0.10 * s1 / (s2 - s1)
    e = c1 * np.exp(s1 * t) + c2 * np.exp(s2 * t)
    assert np.max(np.abs(q - (0.10 + e))) < 1e-6
    assert q[-1] == pytest.approx(0.10, abs=2e-3)
    assert np.max(q) <= 0.10 + 1e-9  # overdamped: no overshoot
