"""A primal-dual interior-point method with an exact Hessian for sparse
equality-constrained NLPs with simple bounds (the project's Newton solver
for the vectorised Hermite-Simpson program, :mod:`drake_quad.planning.newton`).

    min f(x)  s.t.  c(x) = 0,  x_L <= x <= x_U    (x_L = x_U fixes x_i)

It follows IPOPT's algorithm (Waechter & Biegler, Math. Program. 106, 2006)
in its default settings where they matter for the path: gradient-based
scaling of the objective and of each constraint row (at most 100 / largest
gradient entry), bound push 1e-2, least-squares equality multipliers,
monotone (Fiacco-McCormick) barrier update mu <- max(tol/10, min(0.2 mu,
mu^1.5)) once the barrier problem is solved to 10 mu, fraction-to-the-
boundary max(0.99, 1 - mu), the filter line search with the switching
condition and Armijo rule, up to four second-order corrections, and the
inertia correction of the KKT matrix (primal regularisation delta_w until
the matrix has n positive and m negative eigenvalues; delta_c when it is
singular). The termination test is IPOPT's scaled one (tol 1e-8). One
deliberate difference: while the last regularisation is above 1e-12 the
first trial is delta_w = last / 3 instead of 0 (IPOPT tries 0 first), which
saves a factorisation per iteration.

When the filter line search fails, a simplified restoration phase runs
(Newton steps towards c(x) = 0 close to the point where it started, with
an Armijo rule on |c|_1; IPOPT's has elastic slacks and the constraint
curvature), then the equality multipliers are re-estimated. What it does
not have: IPOPT's elastic restoration problem, the watchdog, general
inequalities (write them as slack variables with bounds). When the
restoration cannot make progress either it stops with status "line search
failed, restoration failed" and the caller decides (the planner falls back
to IPOPT); nothing is returned as a solution unless the termination test
passed.

The KKT matrix [[W + Sigma + delta_w I, J'], [J, -delta_c I]] is factorised
with SuperLU (scipy) in symmetric mode, diagonal pivots and a symmetric
ordering given by the caller (a band ordering for optimal control): then
L U = P K P' has U = D L' and the inertia is the signs of diag(U)
(Sylvester). If SuperLU had to pivot off the diagonal, the factorisation is
rejected like a wrong inertia and delta_w grows. Without an ordering
(small NLPs) the inertia comes from the dense eigenvalues and the solves
from SuperLU with threshold pivoting.

The NLP is an object with::

    n, m, x_lower, x_upper                    (arrays, +-inf for none)
    jacobian_structure() -> (rows, cols)      (m x n, fixed pattern)
    hessian_structure() -> (rows, cols)       (lower triangle, rows >= cols,
                                               duplicates are summed)
    evaluate(x) -> (f, grad f (n,), c (m,), jacobian values)
    hessian(x, lam, obj_factor) -> values     (of obj_factor f + lam' c)
    kkt_order(fmap) -> permutation of the KKT unknowns (optional; fmap:
                       variable -> free-variable index or -1 if fixed)
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu


@dataclass
class InteriorPointResult:
    x: np.ndarray
    lam: np.ndarray             # multipliers of c (unscaled, L = f + lam'c)
    z_lower: np.ndarray
    z_upper: np.ndarray
    f: float
    status: str                 # "optimal" or the reason it stopped
    success: bool
    iterations: int
    kkt_error: float            # IPOPT's scaled optimality error at exit
    constraint_violation: float  # max |c(x)| (unscaled)
    timing: dict = field(default_factory=dict)


@dataclass(frozen=True, kw_only=True)
class InteriorPointOptions:
    tol: float = 1e-8           # IPOPT "tol" (scaled NLP error)
    max_iter: int = 300
    mu_init: float = 0.1
    bound_push: float = 1e-2
    bound_frac: float = 1e-2
    max_soc: int = 4
    verbose: bool = False

    def __post_init__(self):
        if not 0.0 < self.tol < 1.0:
            raise ValueError(f"InteriorPointOptions.tol = {self.tol!r}; "
                             f"allowed range: (0, 1)")
        if not 1 <= self.max_iter <= 100000:
            raise ValueError(f"InteriorPointOptions.max_iter = "
                             f"{self.max_iter!r}; allowed range: 1..100000")


class _KKT:
    """Fixed-pattern assembly of the KKT matrix in CSC form."""

    def __init__(self, nf, m, jr, jc, hr, hc, order):
        self.nf, self.m = nf, m
        N = nf + m
        diag = np.arange(N)
        off = hr != hc
        rows = np.concatenate([hr, hc[off], nf + jr, jc, diag])
        cols = np.concatenate([hc, hr[off], jc, nf + jr, diag])
        if order is not None:
            inv = np.empty(N, int)
            inv[order] = np.arange(N)
            rows, cols = inv[rows], inv[cols]
        self.order = order
        self.inv = None if order is None else inv
        key = cols.astype(np.int64) * N + rows
        uniq, slot = np.unique(key, return_inverse=True)
        self.slot = slot
        self.nnz = len(uniq)
        self.indices = (uniq % N).astype(np.int32)
        self.indptr = np.searchsorted(uniq // N, np.arange(N + 1)) \
            .astype(np.int32)
        self.off = off
        self.N = N

    def matrix(self, hv, jv, dx, dc):
        vals = np.concatenate([hv, hv[self.off], jv, jv, dx, dc])
        data = np.bincount(self.slot, weights=vals, minlength=self.nnz)
        return sp.csc_matrix((data, self.indices, self.indptr),
                             shape=(self.N, self.N))


class _Factor:
    """With the caller's ordering: SuperLU in symmetric mode (diagonal
    pivots, no fill-reducing reordering); without one (small NLPs): the
    dense symmetric eigenvalues for the inertia and SuperLU with threshold
    pivoting for the solves. Both with iterative refinement against the
    assembled matrix."""

    def __init__(self, K, kkt):
        self.kkt, self.K = kkt, K
        self.lu = self.dense = None
        if kkt.order is None:
            A = K.toarray()
            ev = np.linalg.eigvalsh(A)
            tiny = 1e-13 * max(np.max(np.abs(ev), initial=0.0), 1.0)
            self._inertia = (int(np.sum(ev > tiny)), int(np.sum(ev < -tiny)),
                             int(np.sum(np.abs(ev) <= tiny)))
            if self._inertia[2] == 0:
                self.dense = splu(K)    # threshold pivoting
        else:
            self.lu = splu(K, permc_spec="NATURAL", diag_pivot_thresh=0.0,
                           options={"SymmetricMode": True})

    def inertia(self):
        """(positive, negative, zero) eigenvalues, or None if SuperLU
        pivoted off the diagonal (then its pivots are not the inertia)."""
        if self.lu is None:
            return self._inertia
        lu = self.lu
        if not np.array_equal(lu.perm_r, lu.perm_c):
            return None
        d = lu.U.diagonal()
        if not np.all(np.isfinite(d)):
            return None
        return int(np.sum(d > 0)), int(np.sum(d < 0)), int(np.sum(d == 0))

    def _solve(self, b):
        return (self.lu if self.lu is not None else self.dense).solve(b)

    def solve(self, rhs, refinements=3):
        """K^-1 rhs; sets ``residual``, the relative residual left."""
        order, inv = self.kkt.order, self.kkt.inv
        b = rhs if order is None else rhs[order]
        x = self._solve(b)
        scale = max(np.max(np.abs(b), initial=0.0), 1.0)
        for _ in range(refinements + 1):
            r = b - self.K @ x
            self.residual = np.max(np.abs(r), initial=0.0) / scale
            if not np.isfinite(self.residual) or self.residual <= 1e-12:
                break
            x = x + self._solve(r)
        return x if order is None else x[inv]


def solve(nlp, x0, options: InteriorPointOptions | None = None
          ) -> InteriorPointResult:
    """Minimise ``nlp`` from ``x0``; see the module docstring."""
    o = InteriorPointOptions() if options is None else options
    timing = {"evaluate": 0.0, "hessian": 0.0, "factorise": 0.0,
              "backsolve": 0.0, "evaluations": 0}
    t_all = time.perf_counter()
    n, m = nlp.n, nlp.m
    xl = np.asarray(nlp.x_lower, float)
    xu = np.asarray(nlp.x_upper, float)
    if np.any(xl > xu):
        raise ValueError("solve: x_lower > x_upper for some variable")
    fixed = xl == xu
    F = np.flatnonzero(~fixed)
    nf = len(F)
    fmap = -np.ones(n, int)
    fmap[F] = np.arange(nf)
    x = np.array(x0, float)
    x[fixed] = xl[fixed]
    l, u = xl[F], xu[F]
    hl, hu = np.isfinite(l), np.isfinite(u)
    # Bound push (IPOPT bound_push / bound_frac).
    xf = x[F]
    pl = np.minimum(o.bound_push * np.maximum(1.0, np.abs(l)),
                    o.bound_frac * (u - l))
    pu = np.minimum(o.bound_push * np.maximum(1.0, np.abs(u)),
                    o.bound_frac * (u - l))
    xf = np.where(hl, np.maximum(xf, l + pl), xf)
    xf = np.where(hu, np.minimum(xf, u - pu), xf)
    x[F] = xf

    jr, jc = (np.asarray(a) for a in nlp.jacobian_structure())
    hr, hc = (np.asarray(a) for a in nlp.hessian_structure())
    jkeep = fmap[jc] >= 0
    hkeep = (fmap[hr] >= 0) & (fmap[hc] >= 0)
    order = nlp.kkt_order(fmap) if hasattr(nlp, "kkt_order") else None
    kkt = _KKT(nf, m, jr[jkeep], fmap[jc[jkeep]], fmap[hr[hkeep]],
               fmap[hc[hkeep]], order)

    def evaluate(xv):
        t = time.perf_counter()
        out = nlp.evaluate(xv)
        timing["evaluate"] += time.perf_counter() - t
        timing["evaluations"] += 1
        return out

    f, g, c, jv = evaluate(x)
    # Gradient-based scaling (IPOPT nlp_scaling_max_gradient = 100).
    gmax = np.max(np.abs(g[F])) if nf else 0.0
    sf = min(1.0, 100.0 / gmax) if gmax > 0 else 1.0
    rowmax = np.zeros(m)
    np.maximum.at(rowmax, jr[jkeep], np.abs(jv[jkeep]))
    sc = np.where(rowmax > 100.0, 100.0 / np.maximum(rowmax, 1e-300), 1.0)
    jscale = sc[jr[jkeep]]

    def scaled(f, g, c, jv):
        return sf * f, sf * g[F], sc * c, jscale * jv[jkeep]

    fs, gs, cs, Js = scaled(f, g, c, jv)

    def jmat(Jv):
        return sp.csr_matrix((Jv, (jr[jkeep], fmap[jc[jkeep]])),
                             shape=(m, nf))

    J = jmat(Js)
    zl = np.where(hl, 1.0, 0.0)
    zu = np.where(hu, 1.0, 0.0)
    sl = np.where(hl, xf - l, 1.0)
    su = np.where(hu, u - xf, 1.0)

    def factor(hv, sigma, dw, dc):
        t = time.perf_counter()
        K = kkt.matrix(hv, Js, sigma + dw, np.full(m, -dc))
        try:
            fac = _Factor(K, kkt)
        except (RuntimeError, ArithmeticError, ValueError, Warning,
                np.linalg.LinAlgError):
            fac = None              # singular (or not finite)
        timing["factorise"] += time.perf_counter() - t
        timing["factorisations"] = timing.get("factorisations", 0) + 1
        if o.verbose:
            print(f"   factor dw {np.max(dw):.1e} dc {dc:.1e}",
                  None if fac is None else fac.inertia())
        return fac

    def backsolve(fac, rhs):
        t = time.perf_counter()
        s = fac.solve(rhs)
        timing["backsolve"] += time.perf_counter() - t
        return s

    def least_squares_multipliers(gs, zl, zu):
        """IPOPT's equality multiplier estimate (constr_mult_init_max
        1e3: zero if larger)."""
        if not m:
            return np.zeros(0)
        fac = factor(np.zeros(len(kkt.off)), np.ones(nf), 0.0, 0.0)
        if fac is not None:
            sol = backsolve(fac, np.concatenate([-(gs - zl + zu),
                                                 np.zeros(m)]))
            if np.max(np.abs(sol[nf:])) <= 1e3:
                return sol[nf:]
        return np.zeros(m)

    lam = least_squares_multipliers(gs, zl, zu)
    mu = o.mu_init
    tau = max(0.99, 1.0 - mu)
    theta0 = np.sum(np.abs(cs))
    theta_max = 1e4 * max(1.0, theta0)
    theta_min = 1e-4 * max(1.0, theta0)
    filt = []
    dw_last = 0.0
    status, it = "maximum iterations", 0
    s_max = 100.0

    def errors(gs, cs, J, lam, zl, zu, sl, su, mu):
        dual = gs + J.T @ lam - zl + zu
        nz = np.sum(zl) + np.sum(zu)
        s_d = max(s_max, (np.sum(np.abs(lam)) + nz) / max(m + nf, 1)) / s_max
        s_c = max(s_max, nz / max(nf, 1)) / s_max
        comp = max(np.max(np.abs(np.where(hl, sl * zl - mu, 0.0)),
                          initial=0.0),
                   np.max(np.abs(np.where(hu, su * zu - mu, 0.0)),
                          initial=0.0))
        return max(np.max(np.abs(dual), initial=0.0) / s_d,
                   np.max(np.abs(cs), initial=0.0), comp / s_c)

    def barrier(fs, sl, su, mu):
        return fs - mu * (np.sum(np.log(sl[hl])) + np.sum(np.log(su[hu])))

    def max_step(s, ds, mask):
        neg = mask & (ds < 0)
        if not np.any(neg):
            return 1.0
        return min(1.0, float(np.min(-tau * s[neg] / ds[neg])))

    def restore(x, xf, sl, su, mu, theta_r, filt):
        """Feasibility restoration, simplified from IPOPT's: Newton steps
        on min zeta/2 |D (x - x_R)|^2 + barrier s.t. c(x) = 0 (zeta =
        sqrt(mu), D = 1 / max(1, |x_R|); the constraint curvature is left
        out so the KKT matrix needs no inertia correction), with an Armijo
        rule on |c|_1, until |c|_1 <= 0.9 theta_R and the point is
        acceptable to the filter. Returns (x, evaluation) or None."""
        zeta = np.sqrt(mu)
        xr = xf.copy()
        D2 = 1.0 / np.maximum(1.0, np.abs(xr)) ** 2
        out = evaluate(x)
        cs_c = scaled(*out)[2]
        th = np.sum(np.abs(cs_c))
        for _ in range(50):
            sigma = np.where(hl, mu / sl ** 2, 0.0) \
                + np.where(hu, mu / su ** 2, 0.0)
            grad = zeta * D2 * (xf - xr) - np.where(hl, mu / sl, 0.0) \
                + np.where(hu, mu / su, 0.0)
            dc = 0.0
            for _ in range(3):
                fac = factor(np.zeros(int(np.sum(hkeep))), sigma,
                             zeta * D2, dc)
                if fac is not None and fac.inertia() == (nf, m, 0):
                    d = backsolve(fac, -np.concatenate([grad, cs_c]))[:nf]
                    if fac.residual <= 1e-8:
                        break
                fac = None
                dc = 1e-8 if dc == 0.0 else dc * 100.0
            if fac is None:
                return None
            a = min(max_step(sl, d, hl), max_step(su, -d, hu))
            while a > 1e-8:
                xt = x.copy()
                xt[F] = xf + a * d
                o_t = evaluate(xt)
                fs_t, _, cs_t, _ = scaled(*o_t)
                th_t = np.sum(np.abs(cs_t))
                if np.isfinite(th_t) and th_t <= (1.0 - 1e-4 * a) * th:
                    break
                a *= 0.5
            else:
                return None
            x, xf, out, cs_c, th = xt, xt[F], o_t, cs_t, th_t
            sl = np.where(hl, xf - l, 1.0)
            su = np.where(hu, u - xf, 1.0)
            ph = barrier(fs_t, sl, su, mu)
            if th <= 0.9 * theta_r and np.isfinite(ph) and not any(
                    th >= a_ and ph >= b_ for a_, b_ in filt):
                return x, out
        return None

    err0 = np.inf
    for it in range(o.max_iter + 1):
        err0 = errors(gs, cs, J, lam, zl, zu, sl, su, 0.0)
        if err0 <= o.tol:
            status = "optimal"
            break
        if it == o.max_iter:
            break
        # Barrier update (monotone), possibly several times.
        while errors(gs, cs, J, lam, zl, zu, sl, su, mu) <= 10.0 * mu \
                and mu > o.tol / 10.0 * 1.0000001:
            mu = max(o.tol / 10.0, min(0.2 * mu, mu ** 1.5))
            tau = max(0.99, 1.0 - mu)
            filt = []
        # Exact Hessian of the scaled Lagrangian.
        t = time.perf_counter()
        hv = nlp.hessian(x, sc * lam, sf)[hkeep]
        timing["hessian"] += time.perf_counter() - t
        sigma = np.where(hl, zl / sl, 0.0) + np.where(hu, zu / su, 0.0)
        # Inertia correction (IPOPT Algorithm IC, first trial as in the
        # module docstring).
        grad_phi = gs - np.where(hl, mu / sl, 0.0) + np.where(hu, mu / su,
                                                                0.0)
        r_dual = grad_phi + J.T @ lam
        rhs = -np.concatenate([r_dual, cs])
        dc = 0.0
        dw = 0.0 if dw_last < 3e-12 else dw_last / 3.0
        while True:
            fac = factor(hv, sigma, dw, dc)
            inert = None if fac is None else fac.inertia()
            if inert == (nf, m, 0):
                sol = backsolve(fac, rhs)
                if fac.residual <= 1e-8:
                    break
                # Pivots too small for an accurate solve even after
                # refinement: regularise as if the matrix were singular.
                inert = None
            if (inert is None or inert[2] > 0) and dc == 0.0:
                dc = 1e-8 * mu ** 0.25  # singular: retry with delta_c
                continue
            if dw == 0.0:
                dw = 1e-4 if dw_last == 0.0 else max(1e-20, dw_last / 3.0)
            else:
                dw *= 100.0 if dw_last == 0.0 else 8.0
            if dw > 1e40:
                break
        if inert != (nf, m, 0):
            status = "inertia correction failed"
            break
        dw_last = dw
        dx, dlam = sol[:nf], sol[nf:]
        dzl = np.where(hl, mu / sl - zl - (zl / sl) * dx, 0.0)
        dzu = np.where(hu, mu / su - zu + (zu / su) * dx, 0.0)
        a_max = min(max_step(sl, dx, hl), max_step(su, -dx, hu))
        a_z = min(max_step(zl, dzl, hl), max_step(zu, dzu, hu))
        # Filter line search.
        theta = np.sum(np.abs(cs))
        phi = barrier(fs, sl, su, mu)
        gd = float(grad_phi @ dx)
        # IPOPT's gamma_theta, gamma_phi, s_theta, s_phi, eta_phi, delta
        # and alpha_min (with gamma_alpha = 0.05).
        g_th, g_ph, s_th, s_ph, eta = 1e-5, 1e-8, 1.1, 2.3, 1e-8
        switching_base = 1.0 * theta ** s_th
        a_min = g_th
        if gd < 0:
            a_min = min(a_min, g_ph * theta / -gd)
            if theta <= theta_min:
                a_min = min(a_min, switching_base / (-gd) ** s_ph)
        a_min *= 0.05

        def accept(out, xt, alpha):
            """(f-type?) if the trial is acceptable to the filter, else
            None (alpha: the step length of the original direction)."""
            fs_t, _, cs_t, _ = scaled(*out)
            xft = xt[F]
            sl_t = np.where(hl, xft - l, 1.0)
            su_t = np.where(hu, u - xft, 1.0)
            th_t = np.sum(np.abs(cs_t))
            ph_t = barrier(fs_t, sl_t, su_t, mu)
            if not (np.isfinite(ph_t) and np.isfinite(th_t)) \
                    or th_t >= theta_max:
                return None
            if any(th_t >= a_ and ph_t >= b_ for a_, b_ in filt):
                return None
            if gd < 0 and alpha * (-gd) ** s_ph > switching_base \
                    and theta <= theta_min:
                return True if ph_t <= phi + eta * alpha * gd else None
            if th_t <= (1 - g_th) * theta or ph_t <= phi - g_ph * theta:
                return False
            return None

        alpha = a_max
        accepted = None
        while alpha >= a_min:
            xt = x.copy()
            xt[F] = xf + alpha * dx
            out = evaluate(xt)
            ftype = accept(out, xt, alpha)
            if ftype is not None:
                accepted = (xt, out, alpha, ftype)
                break
            th_t = np.sum(np.abs(scaled(*out)[2]))
            if alpha == a_max and th_t >= theta and o.max_soc > 0:
                # Second-order corrections (IPOPT max_soc 4, kappa_soc
                # 0.99).
                c_soc, a_prev, th_old = cs, alpha, theta
                for _ in range(o.max_soc):
                    c_soc = a_prev * c_soc + scaled(*out)[2]
                    dxs = backsolve(fac, -np.concatenate(
                        [r_dual, c_soc]))[:nf]
                    a_prev = min(max_step(sl, dxs, hl),
                                 max_step(su, -dxs, hu))
                    xs = x.copy()
                    xs[F] = xf + a_prev * dxs
                    out = evaluate(xs)
                    ftype = accept(out, xs, alpha)
                    if ftype is not None:
                        accepted = (xs, out, a_prev, ftype)
                        timing["soc"] = timing.get("soc", 0) + 1
                        break
                    th_s = np.sum(np.abs(scaled(*out)[2]))
                    if th_s > 0.99 * th_old:
                        break
                    th_old = th_s
                if accepted is not None:
                    break
            alpha *= 0.5
        restored = False
        if accepted is None:
            filt.append(((1 - g_th) * theta, phi - g_ph * theta))
            out = None if timing.get("restorations", 0) >= 10 else \
                restore(x, xf, sl, su, mu, theta, filt)
            if out is None:
                status = "line search failed, restoration failed"
                break
            accepted = (out[0], out[1], 0.0, True)
            restored = True
            timing["restorations"] = timing.get("restorations", 0) + 1
        xt, out, alpha_p, ftype = accepted
        if not ftype:
            filt.append(((1 - g_th) * theta, phi - g_ph * theta))
        x = xt
        xf = x[F]
        f, g, c, jv = out
        fs, gs, cs, Js = scaled(*out)
        J = jmat(Js)
        sl = np.where(hl, xf - l, 1.0)
        su = np.where(hu, u - xf, 1.0)
        if restored:
            # IPOPT after restoration: bound multipliers kept, equality
            # multipliers re-estimated.
            lam = least_squares_multipliers(gs, zl, zu)
        else:
            lam = lam + alpha_p * dlam
            zl = zl + a_z * dzl
            zu = zu + a_z * dzu
        # Keep z within kappa_Sigma = 1e10 of the primal-dual relation.
        zl = np.where(hl, np.clip(zl, mu / (1e10 * sl), 1e10 * mu / sl), 0.0)
        zu = np.where(hu, np.clip(zu, mu / (1e10 * su), 1e10 * mu / su), 0.0)
        if o.verbose:
            print(f"{it:3d} f {f:.8e} theta {theta:.2e} err {err0:.2e} "
                  f"mu {mu:.1e} dw {dw:.1e} a {alpha_p:.2e}")

    timing["total"] = time.perf_counter() - t_all
    lam_u = sc * lam / sf
    zL = np.zeros(n)
    zU = np.zeros(n)
    zL[F], zU[F] = zl / sf, zu / sf
    return InteriorPointResult(
        x=x, lam=lam_u, z_lower=zL, z_upper=zU, f=float(f), status=status,
        success=status == "optimal", iterations=it, kkt_error=float(err0),
        constraint_violation=float(np.max(np.abs(c), initial=0.0)),
        timing=timing)
