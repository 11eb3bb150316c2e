"""Plant A / Plant B: ports, the equations against an independent model
(Drake's RollPitchYaw rotation, Euler's and Newton's equations) and closed
forms (hover, free fall, linear drag), the optional inputs and the CoM
coupling. Linearisation and scalar conversion:
tests/test_plants_quadrotor_conversion.py; the ground contact:
tests/test_plants_quadrotor_ground.py; the ground-effect formula:
tests/test_plants_ground_effect_laws.py."""

import itertools
import math

import numpy as np
import pytest
from pydrake.math import RollPitchYaw
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import (
    ConstantVectorSource, FirstOrderTaylorApproximation)

from drake_quad.plants import (
    PlantConfig, QuadrotorParams, QuadrotorPlant, ground_effect, hover_state,
    quadrotor_dynamics)
from drake_quad.plants.quadrotor import P
from plant_eval import CFG_A, CFG_B, context_at, xdot


def test_ports_names_and_sizes():
    a, b = QuadrotorPlant(CFG_A), QuadrotorPlant(CFG_B)
    assert [a.get_input_port(i).get_name() for i in range(a.num_input_ports())] \
        == ["U", "Omega_r", "frozen"]
    assert [b.get_input_port(i).get_name() for i in range(b.num_input_ports())] \
        == ["U", "Omega_r", "wind", "payload_attached", "external_force",
            "frozen"]
    sizes = [b.get_input_port(i).size() for i in range(b.num_input_ports())]
    assert sizes == [4, 1, 6, 1, 3, 1]
    for plant in (a, b):
        assert plant.num_output_ports() == 1
        assert plant.get_output_port(0).get_name() == "state"
        assert plant.get_output_port(0).size() == 12
        assert plant.num_continuous_states() == 12


def test_no_direct_feedthrough():
    for cfg in (CFG_A, CFG_B):
        plant = QuadrotorPlant(cfg)
        for i in range(plant.num_input_ports()):
            assert not plant.HasDirectFeedthrough(i, 0), (cfg.model, i)


def test_default_state_rests_on_skids():
    plant = QuadrotorPlant(PlantConfig())
    x0 = plant.CreateDefaultContext().get_continuous_state_vector()
    assert x0.GetAtIndex(6) == pytest.approx(0.15)


def _independent_xdot_A(x, U, q: QuadrotorParams, Omega_r):
    """Plant A from Drake's RollPitchYaw and Euler's equations (Eq 3.10)."""
    phi, dphi, th, dth, psi, dpsi = x[:6]
    R = RollPitchYaw(phi, th, psi).ToRotationMatrix().matrix()
    acc = R @ np.array([0, 0, U[0]]) / q.mass - np.array([0, 0, q.gravity])
    w = np.array([dphi, dth, dpsi])
    J = np.diag([q.Ixx, q.Iyy, q.Izz])
    M = np.array([U[1] * q.arm_length, U[2] * q.arm_length, U[3]])
    # Eq 3.10: J w' + w x J w + w x [0, 0, Jr Omega_r] = M_b
    wdot = np.linalg.solve(
        J, M - np.cross(w, J @ w)
        - np.cross(w, [0, 0, q.rotor_inertia * Omega_r]))
    return np.array([dphi, wdot[0], dth, wdot[1], dpsi, wdot[2],
                     x[7], acc[2], x[9], acc[0], x[11], acc[1]])


def test_plant_a_grid_against_independent_model():
    plant = QuadrotorPlant(CFG_A)
    q = CFG_A.quad
    rng = np.random.default_rng(0)
    angles = (-0.4, 0.0, 0.3)
    for phi, th, psi in itertools.product(angles, angles, (-1.0, 0.0, 2.0)):
        x = rng.normal(size=12)
        x[[0, 2, 4]] = phi, th, psi
        x[6] = 3.0
        U = [15.0 + rng.normal(), 0.3 * rng.normal(), 0.3 * rng.normal(),
             0.05 * rng.normal()]
        Omega_r = 40.0 * rng.normal()
        context = context_at(plant, x, U)
        plant.get_input_port(1).FixValue(context, [Omega_r])
        np.testing.assert_allclose(
            xdot(plant, context), _independent_xdot_A(x, U, q, Omega_r),
            rtol=1e-12, atol=1e-12, err_msg=f"phi={phi} theta={th} psi={psi}")


def _independent_xdot_B(x, U, cfg, Omega_r, wind, f_ext, attached):
    """Plant B assembled independently: rotation from Drake's RollPitchYaw,
    Euler's equations (Eq 3.10) with drag about the CoM, Newton's law for
    the CoM and the rigid-body offset of the body origin, with numpy."""
    from drake_quad.plants import manipulator_mass_properties
    q = cfg.quad
    mp = manipulator_mass_properties(q, cfg.arm, cfg.capsule,
                                     with_capsule=attached)
    m, zG = mp.mass, mp.z_G
    J = np.diag([mp.Ixx, mp.Iyy, mp.Izz])
    phi, dphi, th, dth, psi, dpsi = x[:6]
    v = np.array([x[9], x[11], x[7]])        # x', y', z'
    w = np.array([dphi, dth, dpsi])
    R = RollPitchYaw(phi, th, psi).ToRotationMatrix().matrix()
    G = ground_effect(x[6], q.ground_effect_rho, q.rotor_radius,
                      q.ground_effect_max)
    thrust = R @ np.array([0, 0, U[0]])
    thrust[2] *= G
    F = thrust + np.asarray(f_ext) - m * np.array([0, 0, q.gravity]) \
        - m * q.drag_translation * v + m * np.array([wind[4], wind[5], wind[3]])
    Mb = np.array([U[1] * q.arm_length, U[2] * q.arm_length, U[3]])
    tau = Mb - np.cross(w, J @ w) - np.cross(w, [0, 0, q.rotor_inertia * Omega_r]) \
        - J @ (q.drag_rotation * w) + J @ np.array(wind[:3])
    # Newton about the CoM, Euler about the CoM (thrust has no moment).
    a_c = F / m
    alpha = np.linalg.solve(J, tau)
    # Origin = CoM - R r_c, r_c = [0, 0, -z_G]: a_o = a_c - R(alpha x r_c +
    # w x (w x r_c)) (w ~ Euler rates, as the thesis assumes).
    r_c = np.array([0.0, 0.0, -zG])
    a_o = a_c - R @ (np.cross(alpha, r_c) + np.cross(w, np.cross(w, r_c)))
    acc = np.concatenate([[a_o[0], a_o[1], a_o[2]], alpha])
    return np.array([dphi, acc[3], dth, acc[4], dpsi, acc[5],
                     x[7], acc[2], x[9], acc[0], x[11], acc[1]])


def test_plant_b_grid_against_independent_model():
    plant = QuadrotorPlant(CFG_B)
    rng = np.random.default_rng(5)
    for attached in (True, False):
        for z in (0.18, 0.3, 1.0, 4.0):
            for _ in range(6):
                x = 0.5 * rng.normal(size=12)
                x[6] = z
                U = [18 + rng.normal(), 0.3 * rng.normal(),
                     0.3 * rng.normal(), 0.05 * rng.normal()]
                Omega_r = 30 * rng.normal()
                wind = rng.normal(size=6)
                f_ext = rng.normal(size=3)
                context = context_at(plant, x, U)
                plant.GetInputPort("Omega_r").FixValue(context, [Omega_r])
                plant.GetInputPort("wind").FixValue(context, wind)
                plant.GetInputPort("external_force").FixValue(context, f_ext)
                plant.GetInputPort("payload_attached").FixValue(
                    context, [1.0 if attached else 0.0])
                np.testing.assert_allclose(
                    xdot(plant, context),
                    _independent_xdot_B(x, U, CFG_B, Omega_r, wind, f_ext,
                                        attached),
                    rtol=1e-9, atol=1e-9,
                    err_msg=f"z={z} attached={attached}")


def test_hover_has_zero_derivatives():
    a = QuadrotorPlant(CFG_A)
    xa = xdot(a, context_at(a, hover_state(5.0, 1.0, -2.0, 0.7),
                           [1.6 * 9.81, 0, 0, 0]))
    np.testing.assert_allclose(xa, 0.0, atol=1e-12)
    b = QuadrotorPlant(CFG_B)
    q = CFG_B.quad
    for attached, mass in ((True, 2.0), (False, 1.8)):
        G = ground_effect(5.0, q.ground_effect_rho, q.rotor_radius,
                          q.ground_effect_max)
        context = context_at(b, hover_state(5.0), [mass * 9.81 / G, 0, 0, 0])
        b.GetInputPort("payload_attached").FixValue(
            context, [1.0 if attached else 0.0])
        np.testing.assert_allclose(xdot(b, context), 0.0, atol=1e-12)
        assert CFG_B.mass(attached) == pytest.approx(mass)


def test_free_fall_plant_a_and_drag_plant_b():
    """U = 0: Plant A falls as z0 - g t^2/2; Plant B with linear drag k as
    z0 - (g/k) t + (g/k^2)(1 - exp(-k t))."""
    T = 1.0
    for cfg in (CFG_A, CFG_B):
        builder = DiagramBuilder()
        plant = builder.AddSystem(QuadrotorPlant(cfg))
        zero = builder.AddSystem(ConstantVectorSource(np.zeros(4)))
        builder.Connect(zero.get_output_port(), plant.get_input_port(0))
        diagram = builder.Build()
        simulator = Simulator(diagram)
        simulator.get_mutable_context().SetContinuousState(hover_state(10.0))
        simulator.get_mutable_integrator().set_target_accuracy(1e-10)
        simulator.AdvanceTo(T)
        z = simulator.get_context().get_continuous_state_vector().GetAtIndex(6)
        g, k = 9.81, cfg.quad.drag_translation
        if cfg.model == "A":
            expected = 10.0 - 0.5 * g * T**2
        else:
            expected = 10.0 - g / k * T + g / k**2 * (1 - math.exp(-k * T))
        # G(z) multiplies U1 = 0, so it does not matter here.
        assert z == pytest.approx(expected, abs=1e-6), cfg.model


def test_payload_port_changes_mass():
    plant = QuadrotorPlant(CFG_B)
    G = ground_effect(5.0, 8.6, 0.1905, 2.0)
    U = [2.0 * 9.81 / G, 0, 0, 0]
    context = context_at(plant, hover_state(5.0), U)
    plant.GetInputPort("payload_attached").FixValue(context, [0.0])
    # Without the capsule (1.8 kg) the same thrust accelerates upwards.
    assert xdot(plant, context)[7] == pytest.approx(
        G * U[0] / 1.8 - 9.81, rel=1e-12)


def test_wind_and_external_force_enter_as_accelerations():
    plant = QuadrotorPlant(CFG_B)
    x = hover_state(5.0)
    G = ground_effect(5.0, 8.6, 0.1905, 2.0)
    context = context_at(plant, x, [2.0 * 9.81 / G, 0, 0, 0])
    plant.GetInputPort("wind").FixValue(context, [0, 0, 0.5, 0.7, 0, 0])
    plant.GetInputPort("external_force").FixValue(context, [0, 0, -0.98])
    xd = xdot(plant, context)
    assert xd[5] == pytest.approx(0.5)
    assert xd[7] == pytest.approx(0.7 - 0.98 / 2.0)


def test_disconnected_optional_inputs_equal_zero_inputs():
    plant = QuadrotorPlant(CFG_B)
    x = hover_state(2.0)
    x[[1, 3]] = 0.3, -0.2
    U = [19.0, 0.1, 0.2, 0.0]
    c1 = context_at(plant, x, U)
    c2 = context_at(plant, x, U)
    plant.GetInputPort("wind").FixValue(c2, np.zeros(6))
    plant.GetInputPort("external_force").FixValue(c2, np.zeros(3))
    plant.GetInputPort("payload_attached").FixValue(c2, [1.0])
    np.testing.assert_array_equal(xdot(plant, c1), xdot(plant, c2))
    # Omega_r disconnected = Omega_r of the (saturated) mixer speeds.
    from drake_quad.plants import rotor_speeds_from_U
    w, _, _ = rotor_speeds_from_U(U, CFG_B.quad)
    plant.GetInputPort("Omega_r").FixValue(c2, [-w[0] + w[1] - w[2] + w[3]])
    np.testing.assert_allclose(xdot(plant, c1), xdot(plant, c2),
                               rtol=1e-9, atol=1e-9)


def test_bad_config_is_rejected():
    with pytest.raises(ValueError, match="PlantConfig.model"):
        PlantConfig(model="C")
    with pytest.raises(ValueError, match="must be a PlantConfig"):
        QuadrotorPlant({"model": "A"})
    from drake_quad.plants import ArmParams
    with pytest.raises(ValueError, match="ArmParams.z_G"):
        PlantConfig(arm=ArmParams(z_G=0.2))


def test_com_coupling_is_solved_exactly():
    """The accelerations returned satisfy the implicit small-angle rows of
    Eq 4.4 (z-up) at zero attitude, where R_WB = Rz(psi) only."""
    cfg = CFG_B
    p = cfg.parameter_vector()
    rng = np.random.default_rng(1)
    for _ in range(20):
        x = rng.normal(size=12)
        x[[0, 2]] = 0.0
        x[6] = 3.0
        U = [20 + rng.normal(), rng.normal(), rng.normal(), 0.1 * rng.normal()]
        wind = rng.normal(size=6)
        s = float(rng.integers(0, 2))
        kw = dict(model_b=True, ground_contact=False, Omega_r=10.0,
                  wind=wind.tolist(), payload=s)
        xd = quadrotor_dynamics(x.tolist(), U, p.tolist(), **kw)
        # The same dynamics with z_G = 0 give the CoM's accelerations.
        p0 = p.copy()
        p0[P["zG0"]] = p0[P["zG1"]] = 0.0
        base = quadrotor_dynamics(x.tolist(), U, p0.tolist(), **kw)
        zG = p[P["zG0"]] + s * (p[P["zG1"]] - p[P["zG0"]])
        dphi, dth, dpsi = x[1], x[3], x[5]
        c, sn = math.cos(x[4]), math.sin(x[4])
        # Body-frame offset terms, rotated by yaw only.
        v0 = -zG * (xd[3] + dphi * dpsi)
        v1 = zG * (xd[1] - dth * dpsi)
        r_x = xd[9] - (base[9] - (c * v0 - sn * v1))
        r_y = xd[11] - (base[11] - (sn * v0 + c * v1))
        r_z = xd[7] - (base[7] - zG * (dphi ** 2 + dth ** 2))
        np.testing.assert_allclose([r_x, r_y, r_z], 0.0, atol=1e-12)
        # Rotations about the CoM do not depend on z_G.
        np.testing.assert_allclose(xd[:6], base[:6], atol=1e-12)
        # The coupling is not negligible: it changes the answer.
        assert abs(xd[9] - base[9]) > 1e-6


def test_offset_com_adds_no_spurious_pendulum_mode():
    """Thrust passes through the CoM's axis: a tilted vehicle at rest has no
    angular acceleration, whatever z_G, and Plant B linearised at hover has
    no unstable eigenvalue (Eq 4.4's rotational rows as printed would give
    +sqrt(m g z_G / (I - m z_G^2)) = 6.2 rad/s)."""
    plant = QuadrotorPlant(CFG_B)
    G = ground_effect(5.0, 8.6, 0.1905, 2.0)
    x = hover_state(5.0)
    x[0], x[2] = 0.2, -0.15
    xd = xdot(plant, context_at(plant, x, [2.0 * 9.81 / G, 0, 0, 0]))
    assert xd[1] == pytest.approx(0.0, abs=1e-12)
    assert xd[3] == pytest.approx(0.0, abs=1e-12)
    context = context_at(plant, hover_state(5.0), [2.0 * 9.81 / G, 0, 0, 0])
    plant.get_input_port(1).FixValue(context, [0.0])
    lin = FirstOrderTaylorApproximation(
        plant, context, input_port_index=plant.get_input_port(0).get_index(),
        output_port_index=plant.get_output_port(0).get_index())
    assert np.linalg.eigvals(lin.A()).real.max() < 1e-9


def test_origin_acceleration_is_second_derivative_of_offset():
    """Independent check of a_o = a_c - d^2/dt^2 (R r_c): for a rotation
    about one axis (where Euler rates are body rates exactly), finite
    differences of R(eta(t)) r_c along eta(t) = eta0 + w t + a t^2 / 2 match
    the plant's a_o - a_c."""
    cfg = CFG_B
    p = cfg.parameter_vector()
    zG = p[P["zG1"]]
    r_c = np.array([0.0, 0.0, -zG])
    p0 = p.copy()
    p0[P["zG0"]] = p0[P["zG1"]] = 0.0
    for axis, (i_ang, i_rate) in {"roll": (0, 1), "pitch": (2, 3)}.items():
        x = hover_state(3.0)
        x[i_ang], x[i_rate] = 0.3, 1.5
        if axis == "pitch":
            x[4] = 0.7  # yaw is fine: R = Rz(psi) Ry(theta) is exact
        # Only the moving axis is actuated (the other stays at rest).
        U = [18.0, 0.7, 0.0, 0.0] if axis == "roll" else [18.0, 0.0, -0.4, 0.0]
        kw = dict(model_b=True, ground_contact=False, Omega_r=0.0,
                  payload=1.0)
        xd = quadrotor_dynamics(x.tolist(), U, p.tolist(), **kw)
        base = quadrotor_dynamics(x.tolist(), U, p0.tolist(), **kw)
        alpha = xd[i_rate]

        def offset(t):
            ang = x[i_ang] + x[i_rate] * t + 0.5 * alpha * t * t
            rpy = [ang, 0.0, 0.0] if axis == "roll" else [0.0, ang, x[4]]
            return RollPitchYaw(*rpy).ToRotationMatrix().matrix() @ r_c

        h = 1e-4
        dd = (offset(h) - 2 * offset(0.0) + offset(-h)) / h ** 2
        a_o_minus_a_c = np.array([xd[9] - base[9], xd[11] - base[11],
                                  xd[7] - base[7]])
        # p_o = p_c - R r_c  =>  a_o - a_c = -d^2/dt^2 (R r_c)
        np.testing.assert_allclose(a_o_minus_a_c, -dd, atol=1e-6,
                                   err_msg=axis)
