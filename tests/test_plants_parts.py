"""Parameters, part geometry (Eq 3.30/3.31), mixer (Eq 3.7/3.8), arm
(Eq 3.29) and disturbances (Eq 3.26, Section 3.5.4)."""

import math

import numpy as np
import pytest
from pydrake.common import RandomGenerator
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, VectorLogSink

from drake_quad.plants import (
    ArmParams, CapsuleParams, NoiseParams, PrismaticArm, QuadrotorParams,
    RotorMixer, SensorNoise, SinusoidalWind, U_from_rotor_speeds, WindParams,
    manipulator_mass_properties, rotor_speeds_from_U)
from drake_quad.plants.part_geometry import (
    PartGeometry, center_of_mass, part_inertias)


# --- parameters ------------------------------------------------------------

@pytest.mark.parametrize("field,value,match", [
    ("mass", -1.0, r"^QuadrotorParams\.mass = -1\.0 is outside \(0\.0, 100\.0\]$"),
    ("mass", float("nan"), "QuadrotorParams.mass must be a finite number"),
    ("Ixx", 0.0, r"QuadrotorParams.Ixx = 0.0 is outside"),
    ("k_f", float("inf"), "QuadrotorParams.k_f must be a finite number"),
    ("rotor_inertia", -1e-4, "QuadrotorParams.rotor_inertia"),
    ("ground_effect_max", 1.0, "QuadrotorParams.ground_effect_max"),
    ("skid_height", 0.0, "QuadrotorParams.skid_height"),
    ("max_rotor_speed", 300.0, r"max_rotor_speed = 300\.0 is outside "
     r"\(361\.7, 100000\.0\] rad/s; the maximum thrust .* must hover"),  # sqrt(m g / 4 k_f)
    ("gravity", "9.81", "QuadrotorParams.gravity must be a finite number"),
])
def test_quadrotor_params_validation(field, value, match):
    with pytest.raises(ValueError, match=match):
        QuadrotorParams(**{field: value})


@pytest.mark.parametrize("cls,field,value", [
    (ArmParams, "mass", 0.0), (ArmParams, "z_G", -0.1),
    (ArmParams, "reach_radius", float("nan")),
    (CapsuleParams, "mass", -0.2), (CapsuleParams, "attach_depth", 5.0),
])
def test_other_params_validation(cls, field, value):
    with pytest.raises(ValueError, match=f"{cls.__name__}.{field}"):
        cls(**{field: value})


def test_arm_stroke_must_be_ordered():
    with pytest.raises(ValueError, match="stroke_max"):
        ArmParams(stroke_min=0.1, stroke_max=0.05)


def test_table_6_1_defaults_and_derived_numbers():
    q = QuadrotorParams()
    assert (q.mass, q.Ixx, q.Iyy, q.Izz) == (1.6, 0.018, 0.008, 0.035)
    assert (q.Ixx_bar, q.Iyy_bar, q.Izz_bar) == (0.053, 0.053, 0.091)
    # Hover speed for 1.6 kg: plausible for a 15" prop (2500-5000 rpm).
    w = q.hover_rotor_speed(1.6)
    assert w == pytest.approx(math.sqrt(1.6 * 9.81 / (4 * q.k_f)))
    assert 2500 < w * 60 / (2 * math.pi) < 5000
    assert q.max_thrust() / (2.0 * 9.81) > 2.0
    # Table 6.1's Plant A inertia is not a physical rigid body (documented).
    assert q.triangle_inequality_violations() == ["Ixx/Iyy/Izz"]
    # k_f etc. are overridable.
    assert QuadrotorParams(k_f=4e-5).hover_rotor_speed(1.6) < w


def test_mass_properties_with_and_without_capsule():
    q, a, c = QuadrotorParams(), ArmParams(), CapsuleParams()
    with_c = manipulator_mass_properties(q, a, c, with_capsule=True)
    without = manipulator_mass_properties(q, a, c, with_capsule=False)
    assert with_c.mass == pytest.approx(2.0)   # Section 6.3.3
    assert without.mass == pytest.approx(1.8)
    assert with_c.z_G == 0.08 and with_c.Ixx == 0.053
    # Eq 3.31 by hand: (2.0*0.08 - 0.2*0.25) / 1.8.
    assert without.z_G == pytest.approx((0.16 - 0.05) / 1.8)
    # Parallel axis by hand: 0.2*(0.25-0.08)^2 + 1.8*(0.08-z0)^2.
    z0 = (0.16 - 0.05) / 1.8
    dI = 0.2 * 0.17 ** 2 + 1.8 * (0.08 - z0) ** 2
    assert without.Ixx == pytest.approx(0.053 - dI)
    assert without.Izz == with_c.Izz  # on-axis point mass


def test_part_geometry_against_hand_computation():
    g = PartGeometry()
    res = part_inertias(g)
    # Frame: 1 kg (R^2/4 + L^2/12 + R^2/2) with R = 5 mm, L = 45 mm.
    Ixq = 1.0 * (25e-6 / 4 + 2025e-6 / 12 + 25e-6 / 2)
    assert res.parts["frame"].Ix == pytest.approx(Ixq)
    assert res.parts["frame"].Iz == pytest.approx(
        25e-6 / 4 + 2025e-6 / 12 + 25e-6 / 4 + 2025e-6 / 12)
    # End effector cube: 0.1 (L^2/6), L = 10 mm.
    assert res.parts["end_effector"].Ix == pytest.approx(0.1 * 1e-4 / 6)
    # Capsule: 0.2 (R^2/4 + H^2/12 + D^2), D = 37.5333 mm.
    Dk = 37.5333e-3
    assert res.parts["capsule"].Ix == pytest.approx(
        0.2 * (9e-6 / 4 + 1e-4 / 12 + Dk ** 2))
    # Two skids: 2 * 0.05 (R^2/4 + H^2/12 + D^2 + L^2) about y.
    assert res.parts["skids"].Iy == pytest.approx(
        2 * 0.05 * (9e-6 / 4 + 4e-4 / 12 + 1e-4 + 22.5e-3 ** 2))
    total = sum(p.Ix for p in res.parts.values())
    assert res.Ixx == pytest.approx(total)
    assert res.mass == pytest.approx(1.0 + 0.15 + 0.1 + 0.1 + 0.2)
    # ~100x smaller than Table 6.1's J-bar (the documented disagreement).
    assert 50 < QuadrotorParams().Ixx_bar / res.Ixx < 200
    assert part_inertias(g, with_capsule=False).Ixx < res.Ixx


def test_center_of_mass_eq_3_31():
    assert center_of_mass([1.6, 0.2, 0.2], [0.0, 0.3, 0.5]) == \
        pytest.approx((0.06 + 0.1) / 2.0)
    with pytest.raises(ValueError, match="equal length"):
        center_of_mass([1.0], [0.0, 1.0])
    with pytest.raises(ValueError, match=r"masses\[1\]"):
        center_of_mass([1.0, -1.0], [0.0, 1.0])
    with pytest.raises(ValueError, match="PartGeometry.m_q"):
        PartGeometry(m_q=0.0)


# --- mixer -------------------------------------------------------------------

def test_mixer_round_trip_and_saturation():
    q = QuadrotorParams()
    rng = np.random.default_rng(3)
    for _ in range(50):
        w = rng.uniform(200, 600, size=4)
        U = U_from_rotor_speeds(w, q)
        w2, U2, sat = rotor_speeds_from_U(U, q)
        np.testing.assert_allclose(w2, w, rtol=1e-10)
        np.testing.assert_allclose(U2, U, rtol=1e-10, atol=1e-12)
        assert not sat
    # Hover: all four at the hover speed.
    w, U, sat = rotor_speeds_from_U([1.6 * 9.81, 0, 0, 0], q)
    np.testing.assert_allclose(w, q.hover_rotor_speed(1.6))
    # Negative squared speed (huge roll command) saturates at zero.
    w, U, sat = rotor_speeds_from_U([5.0, 10.0, 0, 0], q, "clip")
    assert sat and w[1] == 0.0 and U[1] < 10.0
    # Beyond the maximum thrust: every rotor at w_max.
    w, U, sat = rotor_speeds_from_U([1000.0, 0, 0, 0], q, "clip")
    assert sat
    np.testing.assert_allclose(w, q.max_rotor_speed)
    assert U[0] == pytest.approx(q.max_thrust())


def test_mixer_system_outputs():
    q = QuadrotorParams()
    mixer = RotorMixer(params=q)
    context = mixer.CreateDefaultContext()
    U = [20.0, 0.5, -0.3, 0.02]
    mixer.GetInputPort("U_command").FixValue(context, U)
    w, U_ach, sat = rotor_speeds_from_U(U, q)
    np.testing.assert_allclose(
        mixer.GetOutputPort("rotor_speeds").Eval(context), w)
    np.testing.assert_allclose(mixer.GetOutputPort("U").Eval(context), U_ach)
    assert mixer.GetOutputPort("Omega_r").Eval(context)[0] == pytest.approx(
        -w[0] + w[1] - w[2] + w[3])
    assert mixer.GetOutputPort("saturated").Eval(context)[0] == 0.0
    mixer.GetInputPort("U_command").FixValue(context, [0.0, 1.0, 0, 0])
    assert mixer.GetOutputPort("saturated").Eval(context)[0] == 1.0


# --- arm ---------------------------------------------------------------------

def _simulate_arm(U_tau, T, x0=(0.0, 0.0)):
    builder = DiagramBuilder()
    arm = builder.AddSystem(PrismaticArm(ArmParams()))
    src = builder.AddSystem(ConstantVectorSource([U_tau]))
    builder.Connect(src.get_output_port(), arm.get_input_port(0))
    diagram = builder.Build()
    sim = Simulator(diagram)
    sim.get_mutable_context().SetContinuousState(list(x0))
    sim.get_mutable_integrator().set_target_accuracy(1e-9)
    sim.AdvanceTo(T)
    return sim.get_context().get_continuous_state_vector().CopyToVector()


def test_arm_closed_form_and_stroke_limits():
    m, g = 0.2, 9.81
    # Inside the stroke: q = q0 + v0 t + (U/m - g) t^2 / 2.
    U = m * g + 0.02   # 0.1 m/s^2 upwards
    x = _simulate_arm(U, 0.5, x0=(0.01, 0.0))
    assert x[0] == pytest.approx(0.01 + 0.5 * 0.1 * 0.25, abs=1e-7)
    # Pushed hard against the end stops, it stays within them (plus the
    # stop's small overtravel).
    x = _simulate_arm(m * g + 1.0, 2.0)
    assert x[0] == pytest.approx(0.15, abs=(1.0 / m) / 200.0 ** 2 + 1e-4)
    x = _simulate_arm(0.0, 2.0, x0=(0.1, 0.0))
    assert x[0] == pytest.approx(0.0, abs=g / 200.0 ** 2 + 1e-4)
    assert abs(x[1]) < 1e-3
    assert PrismaticArm().ToAutoDiffXd() is not None


# --- disturbances ------------------------------------------------------------

def test_wind_is_eq_3_26():
    params = WindParams(alpha=(0.1, 0, 0, 0.2, 0, 0),
                        beta=(0.25, 0, 0, 0.5, 0, 0), frequency=2.0)
    wind = SinusoidalWind(params=params)
    context = wind.CreateDefaultContext()
    for t in (0.0, 0.3, 1.7, 4.0):
        context.SetTime(t)
        np.testing.assert_allclose(
            wind.GetOutputPort("wind").Eval(context),
            np.array(params.alpha) + np.array(params.beta) * math.sin(2 * t),
            atol=1e-14)
    with pytest.raises(ValueError, match="WindParams.alpha"):
        WindParams(alpha=(0.1,) * 5)


def _noise_samples(seed, n=2000, *, random_context=None):
    """``n`` noisy samples of a constant state 1 (``SensorNoise(seed=...)``,
    the seeded numpy stream); ``random_context``: a seed for the diagram's
    SetRandomContext first (the noise must not depend on it)."""
    params = NoiseParams()
    builder = DiagramBuilder()
    noise = builder.AddSystem(SensorNoise(params=params, seed=seed))
    src = builder.AddSystem(ConstantVectorSource(np.full(12, 1.0)))
    builder.Connect(src.get_output_port(), noise.get_input_port(0))
    log = builder.AddSystem(VectorLogSink(12, params.sampling_interval))
    builder.Connect(noise.get_output_port(0), log.get_input_port())
    diagram = builder.Build()
    sim = Simulator(diagram)
    if random_context is not None:
        diagram.SetRandomContext(sim.get_mutable_context(),
                                 RandomGenerator(random_context))
    sim.AdvanceTo(n * params.sampling_interval)
    return log.FindLog(sim.get_context()).data()


def test_sensor_noise_is_seeded_gaussian():
    a, b, c = (_noise_samples(s) for s in (7, 7, 8))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(a, _noise_samples(7, random_context=3))
    assert not np.array_equal(a[6], c[6])
    z = a[6] - 1.0
    n = z.size
    # sigma_z = 0.14 m: the sample std is within 4 standard errors.
    assert abs(z.std() - 0.14) < 4 * 0.14 / math.sqrt(2 * n)
    assert abs(z.mean()) < 4 * 0.14 / math.sqrt(n)
    # Channels with sigma = 0 pass the state through.
    np.testing.assert_array_equal(a[0], 1.0)
    with pytest.raises(ValueError, match=r"NoiseParams.sigma\[3\]"):
        NoiseParams(sigma=(0, 0, 0, -1) + (0,) * 8)


def test_mixer_attitude_priority_keeps_roll_pitch():
    q = QuadrotorParams()
    # Thrust beyond the maximum with a roll moment: "clip" loses the roll
    # moment entirely, attitude priority keeps it and gives up thrust.
    U = [1.5 * q.max_thrust(), 3.0, -2.0, 0.05]
    _, U_clip, sat = rotor_speeds_from_U(U, q, "clip")
    assert sat and U_clip[1] == pytest.approx(0.0) and U_clip[2] == 0.0
    w, U_pri, sat = rotor_speeds_from_U(U, q)
    assert sat
    assert U_pri[1] == pytest.approx(3.0) and U_pri[2] == pytest.approx(-2.0)
    assert U_pri[0] < q.max_thrust()
    assert all(0.0 <= s <= q.max_rotor_speed + 1e-9 for s in w)
    # Too little thrust for the roll moment: the collective rises to keep it.
    _, U_pri, sat = rotor_speeds_from_U([1.0, 2.0, 0.0, 0.0], q)
    assert sat and U_pri[1] == pytest.approx(2.0) and U_pri[0] > 1.0
    # Roll/pitch moments that no collective can hold: scaled, yaw dropped.
    big = q.k_f * q.max_rotor_speed ** 2 * 3
    w, U_pri, sat = rotor_speeds_from_U([20.0, big, 0.0, 0.1], q)
    assert sat and 0 < U_pri[1] < big and U_pri[3] == pytest.approx(0.0)
    assert all(0.0 <= s <= q.max_rotor_speed + 1e-9 for s in w)
    # Yaw given up only as far as needed.
    kf, W = q.k_f, q.max_rotor_speed ** 2
    U4 = 4 * q.k_m * W * 0.6
    _, U_pri, sat = rotor_speeds_from_U([2 * kf * W, kf * W * 0.6, 0, U4], q)
    assert sat and 0 < U_pri[3] < U4
    assert U_pri[1] == pytest.approx(kf * W * 0.6)
    with pytest.raises(ValueError, match="desaturation"):
        rotor_speeds_from_U(U, q, "nope")
