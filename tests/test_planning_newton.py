"""The exact-Hessian interior-point path (solver="newton") against
independent references: its defects against the vectorised transcription's
(the same NLP), its Jacobian and Lagrangian Hessian against central finite
differences, its optimum against Drake's IPOPT on the same problem with a
KKT residual computed here from the returned multipliers, the generic
interior-point method on the minimum-time double integrator (Pontryagin:
bang-bang), and the failure paths (never a trajectory from a failed solve).
Not timed."""

import math

import numpy as np
import pytest

from drake_quad.planning import (TrajectoryOptimizationError,
                                 TrajectoryProblem, solve_trajectory)
from drake_quad.planning import interior_point as ip
from drake_quad.planning.newton import HermiteSimpsonNLP
from drake_quad.planning.vectorised import NU, NX, ChunkDefect
from drake_quad.plants.quadrotor import PlantConfig, hover_state

CONFIG = PlantConfig(model="A", ground_contact=False)


def _nlp(N, x_lower=None, x_upper=None):
    lo = np.full((NX, N), -np.inf) if x_lower is None else x_lower
    hi = np.full((NX, N), np.inf) if x_upper is None else x_upper
    return HermiteSimpsonNLP(CONFIG, N, (0.01, 1.0), lo, hi)


def _random_point(nlp, seed=0):
    rng = np.random.default_rng(seed)
    z = rng.normal(size=nlp.n) * 0.3
    z[0] = 0.1
    z[1 + NX * nlp.N:nlp.n_core] = 0.35 + 0.1 * rng.normal(size=NU * nlp.N)
    return z


def _dense(nlp, z):
    f, g, c, jv = nlp.evaluate(z)
    J = np.zeros((nlp.m, nlp.n))
    np.add.at(J, nlp.jacobian_structure(), jv)
    return f, g, c, J


def test_defects_are_the_vectorised_transcriptions_with_u_from_omega():
    nlp = _nlp(5)
    z = _random_point(nlp)
    h, X, Om = nlp.unpack(z)
    U = nlp.inputs(Om)
    # U = M W_max^2 omega is Eq 3.7 with omega = W^2 / W_max^2.
    q = CONFIG.quad
    np.testing.assert_allclose(
        U[0], q.k_f * q.max_rotor_speed ** 2 * Om.sum(axis=0), rtol=1e-12)
    ref = ChunkDefect(0, 4, nlp.fj).value_and_jacobian(
        np.concatenate([[h], X.T.ravel(), U.T.ravel()]))[0]
    np.testing.assert_allclose(nlp.evaluate(z)[2], ref, rtol=1e-12,
                               atol=1e-12)


def test_jacobian_and_lagrangian_hessian_match_finite_differences():
    # With one keep-out half-space row (a slack variable) at knot 2.
    nlp = HermiteSimpsonNLP(CONFIG, 4, (0.01, 1.0), np.full((NX, 4), -np.inf),
                            np.full((NX, 4), np.inf),
                            linear_rows=[(2, {8: 0.6, 10: -0.8}, 0.3)])
    z = _random_point(nlp, seed=3)
    lam = np.random.default_rng(4).normal(size=nlp.m)
    sigma = 0.7
    _, g, _, J = _dense(nlp, z)
    eps = 1e-6
    Jn = np.zeros_like(J)
    Hn = np.zeros((nlp.n, nlp.n))
    for i in range(nlp.n):
        zp, zm = z.copy(), z.copy()
        zp[i] += eps
        zm[i] -= eps
        _, gp, cp, Jp = _dense(nlp, zp)
        _, gm, cm, Jm = _dense(nlp, zm)
        Jn[:, i] = (cp - cm) / (2 * eps)
        # Gradient of the Lagrangian sigma f + lam'c, differenced.
        Hn[:, i] = (sigma * (gp - gm) + (Jp - Jm).T @ lam) / (2 * eps)
    np.testing.assert_allclose(J, Jn, atol=1e-6 * np.abs(J).max())
    # The half-space row is 0.6 x_2 - 0.8 y_2 - s.
    _, X, _ = nlp.unpack(z)
    assert _dense(nlp, z)[2][-1] == pytest.approx(
        0.6 * X[8, 2] - 0.8 * X[10, 2] - z[-1], abs=1e-14)
    H = np.zeros((nlp.n, nlp.n))
    r, c = nlp.hessian_structure()
    assert np.all(r >= c)               # the lower triangle only
    np.add.at(H, (r, c), nlp.hessian(z, lam, sigma))
    H = H + H.T - np.diag(np.diag(H))
    np.testing.assert_allclose(H, Hn, atol=1e-7 * np.abs(Hn).max())


def test_kkt_order_is_a_permutation_of_the_free_unknowns():
    N = 6
    lo = np.full((NX, N), -np.inf)
    hi = np.full((NX, N), np.inf)
    lo[:, 0] = hi[:, 0] = 0.0           # fixed start
    nlp = HermiteSimpsonNLP(CONFIG, N, (0.01, 1.0), lo, hi,
                            linear_rows=[(0, {8: 1.0}, 0.0),
                                         (3, {10: 1.0}, 1.0)])
    fixed = nlp.x_lower == nlp.x_upper
    fmap = -np.ones(nlp.n, int)
    fmap[~fixed] = np.arange(np.sum(~fixed))
    order = nlp.kkt_order(fmap)
    assert sorted(order) == list(range(np.sum(~fixed) + nlp.m))


SMALL = TrajectoryProblem(start=tuple(hover_state(1.0)),
                          goal=tuple(hover_state(2.0, 1.0, 1.5)),
                          num_segments=10, duration_bounds=(0.5, 10.0))


def test_newton_reaches_the_ipopt_optimum_with_a_small_kkt_residual():
    a = solve_trajectory(SMALL, solver="newton",
                         initial_guess="straight_line")
    b = solve_trajectory(SMALL, solver="ipopt",
                         initial_guess="straight_line")
    assert a.solver == "newton" and a.status.startswith("kSolutionFound")
    assert a.cost == pytest.approx(b.cost, rel=1e-6)
    assert a.final_time == pytest.approx(b.final_time, rel=1e-5)
    np.testing.assert_allclose(a.knot_states[:, [0, -1]],
                               np.column_stack([SMALL.start, SMALL.goal]),
                               atol=1e-12)
    # The KKT conditions of the returned point, computed here.
    N, S = SMALL.num_knots, SMALL.num_segments
    lo = np.full((NX, N), -np.inf)
    hi = np.full((NX, N), np.inf)
    lo[6] = SMALL.min_altitude
    lo[[0, 2]], hi[[0, 2]] = -SMALL.max_tilt, SMALL.max_tilt
    lo[:, 0] = hi[:, 0] = SMALL.start
    lo[:, -1] = hi[:, -1] = SMALL.goal
    nlp = HermiteSimpsonNLP(CONFIG, N, (0.05, 1.0), lo, hi)
    x0, xf = np.array(SMALL.start), np.array(SMALL.goal)
    X0 = np.column_stack([x0 + (xf - x0) * s for s in np.linspace(0, 1, N)])
    U0 = np.tile([[CONFIG.hover_thrust()], [0], [0], [0]], (1, N))
    r = ip.solve(nlp, nlp.pack(4.0 / S, X0, nlp.omega(U0)))
    assert r.success, r.status
    _, g, c, J = _dense(nlp, r.x)
    free = nlp.x_lower < nlp.x_upper
    grad_L = (g + J.T @ r.lam - r.z_lower + r.z_upper)[free]
    assert np.max(np.abs(grad_L)) <= 1e-6 * np.max(np.abs(g))
    assert np.max(np.abs(c)) <= 1e-8
    lo_gap = (r.x - nlp.x_lower)[free]
    hi_gap = (nlp.x_upper - r.x)[free]
    finite = np.isfinite(lo_gap)
    assert np.all(lo_gap[finite] >= 0) and np.all(r.z_lower >= 0)
    assert np.max(lo_gap[finite] * r.z_lower[free][finite]) <= 1e-7
    finite = np.isfinite(hi_gap)
    assert np.max(hi_gap[finite] * r.z_upper[free][finite],
                  initial=0.0) <= 1e-7
    np.testing.assert_allclose(nlp.inputs(nlp.unpack(r.x)[2]),
                               a.knot_inputs, atol=1e-5)


class _MinTimeDoubleIntegrator:
    """x'' = u, |u| <= 1, rest at 0 -> rest at d, minimise T = S h;
    trapezoidal collocation x_k1 - x_k - h/2 (f_k + f_k1) = 0,
    z = [h, (p_k, v_k) for k, u_k for k]. No kkt_order: the dense path."""

    def __init__(self, N, d):
        self.N, self.S = N, N - 1
        self.n, self.m = 1 + 3 * N, 2 * (N - 1)
        lo = np.concatenate([[0.01], np.full(2 * N, -np.inf),
                             -np.ones(N)])
        hi = np.concatenate([[0.5], np.full(2 * N, np.inf), np.ones(N)])
        lo[1:3] = hi[1:3] = 0.0
        lo[2 * N - 1:2 * N + 1] = hi[2 * N - 1:2 * N + 1] = [d, 0.0]
        self.x_lower, self.x_upper = lo, hi
        rows, cols = [], []
        for k in range(self.S):
            for i in range(2):
                r = 2 * k + i
                for col in (0, 1 + 2 * k, 2 + 2 * k, 3 + 2 * k, 4 + 2 * k,
                            1 + 2 * N + k, 2 + 2 * N + k):
                    rows.append(r)
                    cols.append(col)
        self._jr, self._jc = np.array(rows), np.array(cols)
        hr, hc = [], []
        for k in range(self.S):
            for col in (2 + 2 * k, 4 + 2 * k, 1 + 2 * N + k, 2 + 2 * N + k):
                hr.append(col)
                hc.append(0)
        self._hr, self._hc = np.array(hr), np.array(hc)

    def jacobian_structure(self):
        return self._jr, self._jc

    def hessian_structure(self):
        return self._hr, self._hc

    def _split(self, z):
        N = self.N
        return z[0], z[1:1 + 2 * N:2], z[2:2 + 2 * N:2], z[1 + 2 * N:]

    def evaluate(self, z):
        h, p, v, u = self._split(z)
        c = np.empty(self.m)
        c[0::2] = p[1:] - p[:-1] - h / 2 * (v[:-1] + v[1:])
        c[1::2] = v[1:] - v[:-1] - h / 2 * (u[:-1] + u[1:])
        jv = []
        for k in range(self.S):
            jv += [-(v[k] + v[k + 1]) / 2, -1, -h / 2, 1, -h / 2, 0, 0]
            jv += [-(u[k] + u[k + 1]) / 2, 0, -1, 0, 1, -h / 2, -h / 2]
        g = np.zeros(self.n)
        g[0] = self.S
        return self.S * h, g, c, np.array(jv, float)

    def hessian(self, z, lam, obj_factor):
        L = lam.reshape(self.S, 2)
        out = np.empty((self.S, 4))
        out[:, 0] = out[:, 1] = -L[:, 0] / 2
        out[:, 2] = out[:, 3] = -L[:, 1] / 2
        return out.ravel()


def test_interior_point_minimum_time_double_integrator_is_bang_bang():
    d, N = 1.0, 41
    nlp = _MinTimeDoubleIntegrator(N, d)
    z0 = np.zeros(nlp.n)
    z0[0] = 1.0 / (N - 1)
    z0[1:1 + 2 * N:2] = np.linspace(0, d, N)
    r = ip.solve(nlp, z0)
    assert r.success, r.status
    h, p, v, u = nlp._split(r.x)
    T = h * (N - 1)
    # Pontryagin: T* = 2 sqrt(d), u = +1 then -1, switch at T*/2.
    assert T == pytest.approx(2 * math.sqrt(d), rel=2e-3)
    t = h * np.arange(N)
    np.testing.assert_allclose(u[t < 0.45 * T], 1.0, atol=1e-6)
    np.testing.assert_allclose(u[t > 0.55 * T], -1.0, atol=1e-6)
    assert r.constraint_violation <= 1e-8


def test_restoration_phase_reaches_the_optimum_found_without_it():
    # From the straight-line guess the filter line search stalls at the
    # 30 deg tilt bounds after a few iterations and the restoration phase
    # runs; from the flat guess it does not. Same optimum, and the result
    # satisfies the defects as the vectorised transcription evaluates them.
    p = TrajectoryProblem(start=tuple(hover_state(1.17)),
                          goal=tuple(hover_state(3.07, 3.85, 3.56,
                                                 yaw=-0.59)),
                          num_segments=25, duration=4.02,
                          max_tilt=math.radians(30))
    a = solve_trajectory(p, solver="newton", initial_guess="straight_line")
    b = solve_trajectory(p, solver="newton", initial_guess="flat")
    assert a.timing.get("restorations", 0) >= 1
    assert "restorations" not in b.timing
    assert a.cost == pytest.approx(b.cost, rel=1e-8)
    N = p.num_knots
    z = np.concatenate([[a.knot_times[1]], a.knot_states.T.ravel(),
                        a.knot_inputs.T.ravel()])
    d = ChunkDefect(0, N - 1, HermiteSimpsonNLP(
        CONFIG, N, (0.1, 0.2), np.full((NX, N), -np.inf),
        np.full((NX, N), np.inf)).fj).value_and_jacobian(z)[0]
    assert np.max(np.abs(d)) < 1e-7
    assert np.abs(a.knot_states[[0, 2]]).max() <= p.max_tilt + 1e-12


IMPOSSIBLE = TrajectoryProblem(start=tuple(hover_state(1.0)),
                               goal=tuple(hover_state(10.0, 0.0, 1.0)),
                               num_segments=10, duration=0.3)


def test_newton_failure_raises_and_auto_falls_back_to_ipopt_saying_so():
    # 9 m in 0.3 s is beyond the rotors.
    with pytest.raises(TrajectoryOptimizationError) as e:
        solve_trajectory(IMPOSSIBLE, solver="newton",
                         initial_guess="straight_line")
    assert e.value.solver == "newton" and "newton" in str(e.value)
    with pytest.raises(TrajectoryOptimizationError) as e:
        solve_trajectory(IMPOSSIBLE, initial_guess="straight_line")
    msg = str(e.value)
    assert "ipopt" in msg and "kInfeasibleConstraints" in msg
    assert "the newton solver failed first" in msg


def test_contradictory_bounds_and_bad_solver_are_rejected():
    low = TrajectoryProblem(start=tuple(hover_state(0.1)),
                            goal=tuple(hover_state(1.0)), num_segments=5,
                            min_altitude=0.15)
    with pytest.raises(TrajectoryOptimizationError, match="contradictory"):
        solve_trajectory(low, solver="newton")
    with pytest.raises(ValueError, match="newton"):
        solve_trajectory(TrajectoryProblem(model="altitude", start=(0, 0),
                                           goal=(1, 0)), solver="newton")
    with pytest.raises(ValueError, match="tol"):
        ip.InteriorPointOptions(tol=0.0)
