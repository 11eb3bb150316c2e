"""The vectorised Hermite-Simpson transcription against independent
references: the generated f and df/d(x, u) against the plant's
quadrotor_dynamics (values, and AutoDiff through it), the hand-written
defect Jacobian against AutoDiff of a scalar re-statement of the defects,
the iterate cache against the uncached chunk, and the optimum against
Drake's DirectCollocation on the same small problem (not timed)."""

import math

import numpy as np
import pytest
from pydrake.autodiffutils import (ExtractGradient, ExtractValue,
                                   InitializeAutoDiff)

from drake_quad.planning import TrajectoryProblem, solve_trajectory
from drake_quad.planning.dynamics import plant_a_dynamics
from drake_quad.planning.vectorised import (NU, NX, CachedChunkDefect,
                                            ChunkDefect, DefectCache,
                                            TrapezoidCost,
                                            dynamics_and_jacobian)
from drake_quad.plants.quadrotor import PlantConfig, hover_state

CONFIG = PlantConfig(model="A", ground_contact=False)


def _random_knots(n, seed=0):
    rng = np.random.default_rng(seed)
    X = rng.normal(size=(NX, n)) * 0.4
    U = np.array([[16.0], [0.0], [0.0], [0.0]]) + rng.normal(size=(NU, n))
    return X, U


def test_generated_dynamics_and_jacobian_match_the_plant_autodiff():
    fj = dynamics_and_jacobian(CONFIG)
    X, U = _random_knots(7)
    F, J = fj(X, U)
    for k in range(X.shape[1]):
        z = InitializeAutoDiff(np.concatenate([X[:, k], U[:, k]])).ravel()
        f = np.array(plant_a_dynamics(z[:NX], z[NX:], CONFIG))
        np.testing.assert_allclose(F[:, k], ExtractValue(f).ravel(),
                                   rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(J[k], ExtractGradient(f), rtol=1e-9,
                                   atol=1e-9)


def _defects_scalar(z, nk):
    """Drake's derivative-form Hermite-Simpson defects, restated segment by
    segment on the plant's own function (works on floats and AutoDiff)."""
    h = z[0]
    X = [z[1 + NX * k:1 + NX * (k + 1)] for k in range(nk)]
    U = [z[1 + NX * nk + NU * k:1 + NX * nk + NU * (k + 1)]
         for k in range(nk)]
    out = []
    for k in range(nk - 1):
        f0 = np.array(plant_a_dynamics(X[k], U[k], CONFIG))
        f1 = np.array(plant_a_dynamics(X[k + 1], U[k + 1], CONFIG))
        xc = 0.5 * (X[k] + X[k + 1]) + h / 8 * (f0 - f1)
        fc = np.array(plant_a_dynamics(xc, 0.5 * (U[k] + U[k + 1]), CONFIG))
        out.extend(1.5 / h * (X[k + 1] - X[k]) - 0.25 * (f0 + f1) - fc)
    return np.array(out)


def test_chunk_defect_jacobian_matches_autodiff_of_the_defects():
    fj = dynamics_and_jacobian(CONFIG)
    c = ChunkDefect(3, 6, fj)          # segments 3, 4, 5: knots 3..6
    X, U = _random_knots(4, seed=1)
    z = np.concatenate([[0.07], X.T.ravel(), U.T.ravel()])
    v, J = c.value_and_jacobian(z)
    ref = _defects_scalar(InitializeAutoDiff(z).ravel(), c.nk)
    np.testing.assert_allclose(v, ExtractValue(ref).ravel(), rtol=1e-10,
                               atol=1e-10)
    np.testing.assert_allclose(J, ExtractGradient(ref), rtol=1e-8,
                               atol=1e-8)
    # Only the declared sparsity pattern may be non-zero.
    mask = np.zeros_like(J, bool)
    rows, cols = zip(*c.sparsity())
    mask[list(rows), list(cols)] = True
    assert not np.any(J[~mask])
    # Drake's AutoDiff entry point: a non-identity input gradient chains.
    G = np.random.default_rng(2).normal(size=(c.num_vars, 3))
    out = c(InitializeAutoDiff(z, G).ravel())
    np.testing.assert_allclose(ExtractGradient(out), J @ G, rtol=1e-10,
                               atol=1e-9)


def test_cached_chunks_equal_uncached_and_fall_back_on_a_stale_cache():
    fj = dynamics_and_jacobian(CONFIG)
    N = 11
    X, U = _random_knots(N, seed=3)
    z = np.concatenate([[0.05], X.T.ravel(), U.T.ravel()])
    cache = DefectCache(N, fj)
    cache.update(z)
    for a, b in ((0, 5), (5, 10)):
        zc = np.concatenate([[z[0]], X[:, a:b + 1].T.ravel(),
                             U[:, a:b + 1].T.ravel()])
        plain = ChunkDefect(a, b, fj).value_and_jacobian(zc)
        cached = CachedChunkDefect(a, b, fj, cache)
        for want, got in zip(plain, cached.value_and_jacobian(zc)):
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
        zc2 = zc.copy()
        zc2[3] += 0.01                      # not the cached iterate
        for want, got in zip(ChunkDefect(a, b, fj).value_and_jacobian(zc2),
                             cached.value_and_jacobian(zc2)):
            np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13)
    assert cache.hits == 2 and cache.misses == 2


def test_trapezoid_cost_gradient_matches_finite_differences():
    cost = TrapezoidCost(6)
    rng = np.random.default_rng(4)
    z = np.concatenate([[0.1], rng.normal(size=24)])
    v, g = cost.value_and_gradient(z)
    U = z[1:].reshape(-1, 4).T
    L = np.sum(U * U, axis=0) + 1.0
    assert v == pytest.approx(0.5 * z[0] * np.sum(L[:-1] + L[1:]), rel=1e-13)
    e = 1e-6
    fd = [(cost.value_and_gradient(z + e * d)[0]
           - cost.value_and_gradient(z - e * d)[0]) / (2 * e)
          for d in np.eye(z.size)]
    np.testing.assert_allclose(g, fd, rtol=1e-7, atol=1e-7)


def test_both_transcriptions_reach_the_same_optimum():
    p = TrajectoryProblem(start=tuple(hover_state(1.0)),
                          goal=tuple(hover_state(2.0, 1.0, 1.5, yaw=0.2)),
                          num_segments=10, duration_bounds=(0.5, 10.0),
                          max_tilt=math.radians(30))
    a = solve_trajectory(p, transcription="drake",
                         initial_guess="straight_line")
    b = solve_trajectory(p, transcription="vectorised",
                         initial_guess="straight_line")
    assert b.cost == pytest.approx(a.cost, rel=1e-6)
    assert b.final_time == pytest.approx(a.final_time, rel=1e-5)
    np.testing.assert_allclose(b.knot_states, a.knot_states, atol=1e-4)
    np.testing.assert_allclose(b.knot_inputs, a.knot_inputs, atol=1e-3)
    # The cubic Hermite reconstruction interpolates the knots and its
    # slope there is the plant's f.
    t = b.knot_times[4]
    np.testing.assert_allclose(b.state_trajectory.value(t).ravel(),
                               b.knot_states[:, 4], atol=1e-12)
    np.testing.assert_allclose(
        b.state_trajectory.EvalDerivative(t, 1).ravel(),
        plant_a_dynamics(b.knot_states[:, 4], b.knot_inputs[:, 4], CONFIG),
        atol=1e-9)


def test_vectorised_rejects_a_channel_problem():
    p = TrajectoryProblem(model="yaw", start=(0.0, 0.0), goal=(0.1, 0.0))
    with pytest.raises(ValueError, match="transcription"):
        solve_trajectory(p, transcription="vectorised")
    with pytest.raises(ValueError, match="transcription"):
        solve_trajectory(p, transcription="fast")
