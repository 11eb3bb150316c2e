"""Plant A's Hermite-Simpson NLP with an exact Lagrangian Hessian, solved by
the project's interior-point method
(:mod:`drake_quad.planning.interior_point`):
``solve_trajectory(..., solver="newton")``.

The same NLP as the "vectorised" transcription and Drake's
DirectCollocation (compressed Hermite-Simpson in Drake's derivative form,
first-order-hold input, equal segments h, trapezoidal running cost), in one
linear change of variables: the inputs are the normalised squared rotor
speeds omega = W^2 / W_max^2, U = M W_max^2 omega (Eq 3.7), so the rotor
limits 0 <= M^-1 U <= f W_max^2 become the bounds 0 <= omega <= f and the
program has only bounds and the defects. Knot-major variables
z = [h, x_0..x_{N-1}, omega_0..omega_{N-1}].

The Hessian of the Lagrangian (cost + lam' d) comes from the generated
second derivatives of f
(:func:`drake_quad.planning.vectorised.dynamics_hessian`, Drake symbolic
differentiation of :func:`plant_a_dynamics`) with the chain
rule through the midpoint written out, per segment k with multiplier lam
(v = (x, u), G = d(x_c, u_c)/d(h, v_k, v_k1), mu = (df/dx at c)' lam):

    d_k = 1.5/h (x_k1 - x_k) - (f_k + f_k1)/4 - f(x_c, u_c)
    x_c = (x_k + x_k1)/2 + h/8 (f_k - f_k1),  u_c = (u_k + u_k1)/2

    d2(lam'd_k) = - G' H_f(c; lam) G
                  - H_f(k; lam/4 + h mu/8) - H_f(k1; lam/4 - h mu/8)
                  + [h,h]: 3/h^3 lam'(x_k1 - x_k)
                  + [h,x_k]: 1.5/h^2 lam, [h,x_k1]: -1.5/h^2 lam
                  + [h,v_k]: -(df_k/dv)' mu/8, [h,v_k1]: +(df_k1/dv)' mu/8

with H_f(p; w) = sum_i w_i d2 f_i/dv2 at p. The tests check it against
finite differences of the Lagrangian gradient.
"""

from __future__ import annotations

import numpy as np

from drake_quad.plants.mixer import mixer_matrix
from drake_quad.planning import vectorised as vec

NX, NU = vec.NX, vec.NU
NV = NX + NU


class HermiteSimpsonNLP:
    """The NLP in the form :func:`interior_point.solve` takes.

    Args: config (Plant A), num_knots N, h bounds, state bounds
    (x_lower, x_upper: (12, N) arrays, equal entries fix a state),
    rotor_limit_fraction f, linear_rows: state half-spaces
    [(knot k, {state index: coefficient}, lower bound b)], each
    a' x_k >= b written as a' x_k - s = 0 with a slack s >= b appended to
    z (the keep-out cylinders).
    """

    def __init__(self, config, num_knots, h_bounds, x_lower, x_upper,
                 rotor_limit_fraction=1.0, linear_rows=()):
        self.N = N = num_knots
        self.S = S = N - 1
        q = config.quad
        self.Mw = mixer_matrix(q.k_f, q.k_m) * q.max_rotor_speed ** 2
        self.fj = vec.dynamics_and_jacobian(config)
        self.hf = vec.dynamics_hessian(config)
        self.rows = list(linear_rows)
        L = len(self.rows)
        self.n_core = 1 + NV * N
        self.n = self.n_core + L
        self.m_def = NX * S
        self.m = self.m_def + L
        lo = np.concatenate([[h_bounds[0]], np.asarray(x_lower).T.ravel(),
                             np.zeros(NU * N),
                             [b for _, _, b in self.rows]])
        hi = np.concatenate([[h_bounds[1]], np.asarray(x_upper).T.ravel(),
                             np.full(NU * N, rotor_limit_fraction),
                             np.full(L, np.inf)])
        self.x_lower, self.x_upper = lo, hi
        self.w = np.ones(N)
        self.w[[0, -1]] = 0.5
        # Global index of each local variable: segment [h, v_k, v_k1]
        # (v = x then omega), knot [h, v_k].
        k = np.arange(N)
        vidx = np.concatenate([1 + NX * k[:, None] + np.arange(NX),
                               1 + NX * N + NU * k[:, None] + np.arange(NU)],
                              axis=1)                       # (N, 16)
        s = np.arange(S)
        self.seg_idx = np.concatenate([np.zeros((S, 1), int), vidx[s],
                                       vidx[s + 1]], axis=1)  # (S, 33)
        self.knot_idx = np.concatenate([np.zeros((N, 1), int), vidx],
                                       axis=1)              # (N, 17)
        jr = np.broadcast_to((NX * s[:, None] + np.arange(NX))
                             [:, :, None], (S, NX, 33)).ravel()
        jc = np.broadcast_to(self.seg_idx[:, None, :], (S, NX, 33)).ravel()
        lr, lc, lv = [], [], []
        for j, (kk, coef, _) in enumerate(self.rows):
            for i, a in coef.items():
                lr.append(self.m_def + j)
                lc.append(1 + NX * kk + i)
                lv.append(float(a))
            lr.append(self.m_def + j)
            lc.append(self.n_core + j)
            lv.append(-1.0)
        self._jr = np.concatenate([jr, np.array(lr, int)])
        self._jc = np.concatenate([jc, np.array(lc, int)])
        self._lin_jac = np.array(lv)
        self._lin_rows = (np.array(lr, int) - self.m_def, np.array(lc, int))
        # Lower triangle of the segment and knot blocks.
        r, c = np.tril_indices(33)
        gr, gc = self.seg_idx[:, r], self.seg_idx[:, c]
        self._seg_tril = (r, c)
        r2, c2 = np.tril_indices(17)
        kr, kc = self.knot_idx[:, r2], self.knot_idx[:, c2]
        self._knot_tril = (r2, c2)
        hr = np.concatenate([gr.ravel(), kr.ravel()])
        hc = np.concatenate([gc.ravel(), kc.ravel()])
        # Global lower triangle: row >= col (swap where needed).
        self._hr, self._hc = np.maximum(hr, hc), np.minimum(hr, hc)
        # Input-coordinate transform of the blocks (u = Mw omega).
        T = np.eye(33)
        T[1 + NX:NV + 1, 1 + NX:NV + 1] = self.Mw
        T[1 + NV + NX:, 1 + NV + NX:] = self.Mw
        self.T33 = T
        self.T17 = T[:17, :17]
        self._cache_key = None

    # --- layout -----------------------------------------------------------
    def unpack(self, z):
        N = self.N
        h = z[0]
        X = z[1:1 + NX * N].reshape(N, NX).T
        Om = z[1 + NX * N:self.n_core].reshape(N, NU).T
        return h, X, Om

    def pack(self, h, X, Om):
        """z from knots; the slacks at their rows' values a' x_k."""
        X = np.asarray(X)
        slacks = [sum(a * X[i, kk] for i, a in coef.items())
                  for kk, coef, _ in self.rows]
        return np.concatenate([[h], X.T.ravel(), np.asarray(Om).T.ravel(),
                               slacks])

    def inputs(self, Om):
        return self.Mw @ Om

    def omega(self, U):
        return np.linalg.solve(self.Mw, U)

    def jacobian_structure(self):
        return self._jr, self._jc

    def hessian_structure(self):
        return self._hr, self._hc

    def kkt_order(self, fmap):
        """Symmetric ordering of the KKT unknowns (free variables, then the
        multipliers, in the solver's numbering) under which every pivot of
        an LDL' factorisation without pivoting is structurally non-zero,
        in a band: knot by knot, first the variables f is non-linear in
        (attitude, rates, omega: they carry Hessian or barrier terms), then
        the previous segment's defect multipliers (non-zero once those are
        eliminated), then the positions and velocities, which enter only
        linearly (their pivots come from the multipliers); the time step,
        coupled to everything, last."""
        nf = int(np.sum(fmap >= 0))
        k = np.arange(self.N)
        nonlin = np.concatenate([1 + NX * k[:, None] + np.arange(6),
                                 1 + NX * self.N + NU * k[:, None]
                                 + np.arange(NU)], axis=1)
        lin = 1 + NX * k[:, None] + np.arange(6, NX)
        seq = []

        def add(idx):
            seq.extend(fmap[idx][fmap[idx] >= 0])

        by_knot = {}
        for r, (kk, _, _) in enumerate(self.rows):
            by_knot.setdefault(kk, []).append(r)

        def add_rows(j):
            # A half-space row after its knot's positions: its slack
            # (barrier pivot), then its multiplier.
            for r in by_knot.get(j, ()):
                add(np.array([self.n_core + r]))
                seq.append(nf + self.m_def + r)

        add(nonlin[0])
        for j in range(1, self.N):
            add(nonlin[j])
            seq.extend(nf + NX * (j - 1) + np.arange(NX))
            if j == 1:
                add(lin[0])
                add_rows(0)
            add(lin[j])
            add_rows(j)
        add(np.array([0]))
        return np.asarray(seq, int)

    # --- evaluation -------------------------------------------------------
    def _terms(self, z):
        """Everything the value, Jacobian and Hessian share, cached per z."""
        if self._cache_key is not None and np.array_equal(z, self._cache_key):
            return self._cache
        h, X, Om = self.unpack(z)
        U = self.inputs(Om)
        F, Jk = self.fj(X, U)
        f0, f1 = F[:, :-1], F[:, 1:]
        xc = 0.5 * (X[:, :-1] + X[:, 1:]) + (h / 8.0) * (f0 - f1)
        uc = 0.5 * (U[:, :-1] + U[:, 1:])
        fc, Jc = self.fj(xc, uc)
        D = (1.5 / h * (X[:, 1:] - X[:, :-1]) - 0.25 * (f0 + f1) - fc).T
        S = self.S
        # G = d(x_c, u_c)/d(h, v_k, v_k1): (S, 16, 33).
        G = np.zeros((S, NV, 33))
        G[:, :NX, 0] = ((f0 - f1) / 8.0).T
        G[:, :NX, 1:1 + NV] = (h / 8.0) * Jk[:-1]
        G[:, :NX, 1 + NV:] = -(h / 8.0) * Jk[1:]
        eye = np.eye(NX)
        G[:, :NX, 1:1 + NX] += 0.5 * eye
        G[:, :NX, 1 + NV:1 + NV + NX] += 0.5 * eye
        G[:, NX:, 1 + NX:1 + NV] = 0.5 * np.eye(NU)
        G[:, NX:, 1 + NV + NX:] = 0.5 * np.eye(NU)
        # dD/d(h, v_k, v_k1) in u coordinates.
        Jd = -(Jc @ G)
        Jd[:, :, 1:1 + NV] -= 0.25 * Jk[:-1]
        Jd[:, :, 1 + NV:] -= 0.25 * Jk[1:]
        Jd[:, :, 1:1 + NX] -= 1.5 / h * eye
        Jd[:, :, 1 + NV:1 + NV + NX] += 1.5 / h * eye
        Jd[:, :, 0] += (-1.5 / h ** 2 * (X[:, 1:] - X[:, :-1])).T
        self._cache = dict(h=h, X=X, U=U, F=F, Jk=Jk, xc=xc, uc=uc, Jc=Jc,
                           D=D, G=G, Jd=Jd)
        self._cache_key = np.array(z, float)
        return self._cache

    def evaluate(self, z):
        t = self._terms(z)
        h, U = t["h"], t["U"]
        g = np.sum(U * U, axis=0) + 1.0
        f = h * (self.w @ g)
        grad = np.zeros(self.n)
        grad[0] = self.w @ g
        grad_u = 2.0 * h * self.w * U
        grad[1 + NX * self.N:self.n_core] = (self.Mw.T @ grad_u).T.ravel()
        jac = t["Jd"] @ self.T33                       # omega coordinates
        c = t["D"].ravel()
        if self.rows:
            lin = np.zeros(len(self.rows))
            np.add.at(lin, self._lin_rows[0],
                      self._lin_jac * z[self._lin_rows[1]])
            c = np.concatenate([c, lin])
        return f, grad, c, np.concatenate([jac.ravel(), self._lin_jac])

    def hessian(self, z, lam, obj_factor):
        t = self._terms(z)
        h, X, U = t["h"], t["X"], t["U"]
        L = lam[:self.m_def].reshape(self.S, NX)       # (S, 12)
        Jk, Jc, G = t["Jk"], t["Jc"], t["G"]
        mu = (L[:, None, :] @ Jc[:, :, :NX])[:, 0]      # (S, 12)
        # Midpoint term -G' H_f(c; lam) G.
        Hc = self.hf(t["xc"], t["uc"], L.T)            # (S, 16, 16)
        Hs = -(G.transpose(0, 2, 1) @ (Hc @ G))
        dx = (X[:, 1:] - X[:, :-1]).T                  # (S, 12)
        Hs[:, 0, 0] += 3.0 / h ** 3 * np.sum(L * dx, axis=1)
        Hs[:, 1:1 + NX, 0] += 1.5 / h ** 2 * L
        Hs[:, 1 + NV:1 + NV + NX, 0] -= 1.5 / h ** 2 * L
        Hs[:, 1:1 + NV, 0] -= (mu[:, None, :] @ Jk[:-1])[:, 0] / 8.0
        Hs[:, 1 + NV:, 0] += (mu[:, None, :] @ Jk[1:])[:, 0] / 8.0
        # Knot terms H_f(k; w_k).
        Wk = np.zeros((self.N, NX))
        Wk[:-1] -= 0.25 * L + (h / 8.0) * mu
        Wk[1:] -= 0.25 * L - (h / 8.0) * mu
        Hk = np.zeros((self.N, 17, 17))
        Hk[:, 1:, 1:] = self.hf(X, U, Wk.T)
        # Cost h sum w_k (u_k'u_k + 1).
        Hk[:, 1 + NX:, 0] += obj_factor * 2.0 * (self.w * U).T
        idx = np.arange(1 + NX, 17)
        Hk[:, idx, idx] += obj_factor * 2.0 * h * self.w[:, None]
        # omega coordinates, symmetric blocks (the [i, 0] columns were
        # filled below the diagonal only: mirror them).
        Hs[:, 0, 1:] = Hs[:, 1:, 0]
        Hk[:, 0, 1:] = Hk[:, 1:, 0]
        Hs = self.T33.T @ Hs @ self.T33
        Hk = self.T17.T @ Hk @ self.T17
        r, c = self._seg_tril
        r2, c2 = self._knot_tril
        return np.concatenate([Hs[:, r, c].ravel(), Hk[:, r2, c2].ravel()])

