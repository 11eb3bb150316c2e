"""Plant A / Plant B linearised at hover (the thesis's structure: chains
of integrators, the input matrix, the tilt coupling through g, drag on the
velocity rows) and converted to AutoDiffXd and Expression (the same
derivatives as the float plant; exact kinematic rows)."""

import numpy as np
import pytest
from pydrake.systems.primitives import FirstOrderTaylorApproximation, Linearize
from pydrake.symbolic import Expression, Variable

from drake_quad.plants import (
    PlantConfig, QuadrotorPlant, ground_effect, hover_state)
from plant_eval import CFG_A, CFG_B, context_at, xdot


def test_linearisation_at_hover_has_thesis_structure():
    for cfg in (CFG_A, CFG_B):
        plant = QuadrotorPlant(cfg)
        q = cfg.quad
        z = 5.0
        G = ground_effect(z, q.ground_effect_rho, q.rotor_radius,
                          q.ground_effect_max) if cfg.model == "B" else 1.0
        m = cfg.mass()
        context = context_at(plant, hover_state(z), [m * 9.81 / G, 0, 0, 0])
        plant.get_input_port(1).FixValue(context, [0.0])
        lin = FirstOrderTaylorApproximation(
            plant, context, input_port_index=plant.get_input_port(0).get_index(),
            output_port_index=plant.get_output_port(0).get_index())
        A, B = lin.A(), lin.B()
        # Chains of integrators: position rows are the velocities.
        for i in range(0, 12, 2):
            expected = np.zeros(12)
            expected[i + 1] = 1.0
            np.testing.assert_allclose(A[i], expected, atol=1e-12)
        if cfg.model == "A":
            Ixx, Iyy, Izz = q.Ixx, q.Iyy, q.Izz
            np.testing.assert_allclose(B[1], [0, q.arm_length / Ixx, 0, 0])
            np.testing.assert_allclose(B[3], [0, 0, q.arm_length / Iyy, 0])
            np.testing.assert_allclose(B[5], [0, 0, 0, 1 / Izz])
            np.testing.assert_allclose(B[7], [1 / m, 0, 0, 0])
            # Tilt couples into x/y through g: x'' = g theta, y'' = -g phi.
            assert A[9, 2] == pytest.approx(9.81)
            assert A[11, 0] == pytest.approx(-9.81)
            assert np.count_nonzero(np.abs(B) > 1e-12) == 4
        else:
            # Plant B: drag on the diagonal of the velocity rows.
            for i in (1, 3, 5, 7, 9, 11):
                assert A[i, i] < 0
            assert B[7, 0] == pytest.approx(G / m)


def test_linearize_at_equilibrium_plant_a():
    plant = QuadrotorPlant(CFG_A)
    context = context_at(plant, hover_state(5.0), [1.6 * 9.81, 0, 0, 0])
    plant.get_input_port(1).FixValue(context, [0.0])
    lin = Linearize(plant, context,
                    input_port_index=plant.get_input_port(0).get_index(),
                    output_port_index=plant.get_output_port(0).get_index())
    assert lin.A().shape == (12, 12)
    # The linearisation is a chain of 6 double integrators (+ tilt coupling):
    # every eigenvalue is zero.
    np.testing.assert_allclose(np.linalg.eigvals(lin.A()), 0.0, atol=1e-6)


def test_autodiff_and_symbolic_conversion():
    for cfg in (PlantConfig(model="A"), PlantConfig(model="B")):
        plant = QuadrotorPlant(cfg)
        x = hover_state(3.0)
        x[[0, 1, 3, 9]] = 0.1, 0.2, -0.3, 1.0
        U = [18.0, 0.2, -0.1, 0.01]
        ref = xdot(plant, context_at(plant, x, U))
        ad = plant.ToAutoDiffXd()
        ad_ctx = ad.CreateDefaultContext()
        ad_ctx.SetContinuousState(x)
        ad.get_input_port(0).FixValue(ad_ctx, np.array(U))
        got = [v.value() for v in
               ad.EvalTimeDerivatives(ad_ctx).CopyToVector()]
        np.testing.assert_allclose(got, ref, rtol=1e-12)
        sym = plant.ToSymbolic()
        s_ctx = sym.CreateDefaultContext()
        xs = [Variable(f"x{i}") for i in range(12)]
        s_ctx.SetContinuousState([Expression(v) for v in xs])
        sym.get_input_port(0).FixValue(s_ctx, np.array(U, dtype=float))
        expr = sym.EvalTimeDerivatives(s_ctx).CopyToVector()
        env = dict(zip(xs, x))
        got = [e.Evaluate(env) for e in expr]
        np.testing.assert_allclose(got, ref, rtol=1e-10, atol=1e-12)
        # The kinematic rows are exact.
        for i in range(0, 12, 2):
            assert expr[i].EqualTo(Expression(xs[i + 1]))
