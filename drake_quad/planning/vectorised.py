"""Plant A's Hermite-Simpson defects as a few vectorised constraints with an
exact analytic Jacobian (the fast transcription of :func:`solve_trajectory`).

The same NLP as Drake's DirectCollocation (compressed Hermite-Simpson,
thesis Eq 4.93; first-order-hold input; equal segments h; the defect in
Drake's derivative form)::

    x_c = (x_k + x_k1)/2 + h/8 (f_k - f_k1),   u_c = (u_k + u_k1)/2
    d_k = 1.5 (x_k1 - x_k)/h - (f_k + f_k1)/4 - f(x_c, u_c)  = 0

The right-hand side f and its Jacobian df/d(x, u) come once from Drake
symbolic Expressions of :func:`plant_a_dynamics` (the plant's one
implementation), printed as numpy code that evaluates every knot and every
midpoint in one pass; the chain rule through x_c is written by hand.

Why chunks: pydrake hands a Python constraint bound to n variables n
AutoDiffXd scalars with n-wide gradients, so one binding over all 817
variables costs ~9 ms per call before any work (n^2 conversion), while 50
per-segment bindings pay ~40 us of call overhead each plus un-vectorised
numpy. Chunks of a few segments balance the two (see ``CHUNK``).
"""

from __future__ import annotations

import time

import numpy as np
from pydrake.autodiffutils import (ExtractGradient, ExtractValue,
                                   InitializeAutoDiff)
from pydrake.symbolic import (Expression, ExpressionKind,
                              MakeVectorContinuousVariable, Jacobian,
                              Variable)

from drake_quad.planning.dynamics import plant_a_dynamics
from drake_quad.plants.quadrotor import PlantConfig

NX, NU = 12, 4
# Segments per constraint binding (measured: 5 is the best trade-off).
CHUNK = 5

_UNARY = {ExpressionKind.Sin: "np.sin", ExpressionKind.Cos: "np.cos",
          ExpressionKind.Sqrt: "np.sqrt", ExpressionKind.Tan: "np.tan",
          ExpressionKind.Exp: "np.exp", ExpressionKind.Log: "np.log",
          ExpressionKind.Abs: "np.abs", ExpressionKind.Asin: "np.arcsin",
          ExpressionKind.Acos: "np.arccos", ExpressionKind.Atan: "np.arctan"}


class _Printer:
    """Drake Expression -> numpy statements with common subexpressions
    shared (keyed by the expression's string)."""

    def __init__(self, names):
        self.names = names          # Variable id -> source name
        self.memo = {}
        self.lines = []

    def emit(self, e) -> str:
        if isinstance(e, Variable):
            e = Expression(e)
        if not isinstance(e, Expression):
            return repr(float(e))
        kind = e.get_kind()
        if kind == ExpressionKind.Constant:
            return repr(float(e.Evaluate()))
        if kind == ExpressionKind.Var:
            return self.names[list(e.GetVariables())[0].get_id()]
        key = e.to_string()
        if key in self.memo:
            return self.memo[key]
        _, args = e.Unapply()
        a = [self.emit(x) for x in args]
        if kind == ExpressionKind.Add:
            terms = [t for t in a if t != "0.0"] or ["0.0"]
            src = " + ".join(terms).replace("+ -1.0 * ", "- ")
        elif kind == ExpressionKind.Mul:
            src = " * ".join(a)
            if a[0] == "-1.0" and len(a) > 1:
                src = "-(" + " * ".join(a[1:]) + ")"
        elif kind == ExpressionKind.Div:
            src = f"{a[0]} / {a[1]}"
        elif kind == ExpressionKind.Pow:
            src = (f"{a[0]} * {a[0]}" if a[1] == "2.0" else
                   f"np.sqrt({a[0]})" if a[1] == "0.5" else
                   f"{a[0]} ** {a[1]}")
        elif kind in _UNARY:
            src = f"{_UNARY[kind]}({a[0]})"
        else:
            raise NotImplementedError(f"no numpy printer for {kind}")
        name = f"t{len(self.memo)}"
        self.lines.append(f"    {name} = {src}")
        self.memo[key] = name
        return name


def _generate(config: PlantConfig, gyroscopic: bool):
    """numpy function (X (12, M), U (4, M)) -> (F (12, M), J (M, 12, 16))."""
    xv = MakeVectorContinuousVariable(NX, "x")
    uv = MakeVectorContinuousVariable(NU, "u")
    f = np.array(plant_a_dynamics(xv, uv, config, gyroscopic=gyroscopic))
    J = Jacobian(f, np.concatenate([xv, uv]))
    names = {v.get_id(): f"X[{i}]" for i, v in enumerate(xv)}
    names.update({v.get_id(): f"U[{i}]" for i, v in enumerate(uv)})
    pr = _Printer(names)
    out = ["    F = np.empty((12, X.shape[1]))"]
    for i, e in enumerate(f):
        out.append(f"    F[{i}] = {pr.emit(e)}")
    out.append("    J = np.zeros((X.shape[1], 12, 16))")
    for i in range(NX):
        for j in range(NX + NU):
            e = J[i, j]
            if e.get_kind() == ExpressionKind.Constant \
                    and float(e.Evaluate()) == 0.0:
                continue
            out.append(f"    J[:, {i}, {j}] = {pr.emit(e)}")
    src = "def fj(X, U):\n" + "\n".join(pr.lines + out) + "\n    return F, J\n"
    scope = {"np": np}
    exec(compile(src, "<plant_a_fj>", "exec"), scope)  # noqa: S102
    return scope["fj"]


def _generate_hessian(config: PlantConfig, gyroscopic: bool):
    """numpy function (X (12, M), U (4, M), W (12, M)) -> H (M, 16, 16),
    H[m] = sum_i W[i, m] d^2 f_i / d(x, u)^2 at (X[:, m], U[:, m]): the
    second derivatives of f contracted with multiplier weights."""
    xv = MakeVectorContinuousVariable(NX, "x")
    uv = MakeVectorContinuousVariable(NU, "u")
    v = np.concatenate([xv, uv])
    f = np.array(plant_a_dynamics(xv, uv, config, gyroscopic=gyroscopic))
    J = Jacobian(f, v)
    names = {var.get_id(): f"X[{i}]" for i, var in enumerate(xv)}
    names.update({var.get_id(): f"U[{i}]" for i, var in enumerate(uv)})
    pr = _Printer(names)
    terms = {}                     # (a, b), a <= b -> [(i, source)]
    for i in range(NX):
        # Only the entries of df_i that depend on a variable at all.
        for a in range(NX + NU):
            e = J[i, a]
            if not isinstance(e, Expression) or e.get_kind() \
                    == ExpressionKind.Constant:
                continue
            dep = {var.get_id() for var in e.GetVariables()}
            for b in range(a, NX + NU):
                if v[b].get_id() not in dep:
                    continue
                d2 = e.Differentiate(v[b])
                if d2.get_kind() == ExpressionKind.Constant \
                        and float(d2.Evaluate()) == 0.0:
                    continue
                terms.setdefault((a, b), []).append((i, pr.emit(d2)))
    out = ["    H = np.zeros((X.shape[1], 16, 16))"]
    for (a, b), ts in sorted(terms.items()):
        src = " + ".join(f"W[{i}] * {t}" for i, t in ts)
        out.append(f"    H[:, {a}, {b}] = {src}")
        if a != b:
            out.append(f"    H[:, {b}, {a}] = H[:, {a}, {b}]")
    src = "def hf(X, U, W):\n" + "\n".join(pr.lines + out) \
        + "\n    return H\n"
    scope = {"np": np}
    exec(compile(src, "<plant_a_hessian>", "exec"), scope)  # noqa: S102
    return scope["hf"]


_CACHE: dict = {}
_HCACHE: dict = {}


def dynamics_hessian(config: PlantConfig, *, gyroscopic: bool = True):
    """Vectorised multiplier-weighted second derivatives of Plant A's f
    (see :func:`_generate_hessian`; generated once per parameter vector)."""
    key = (tuple(float(v) for v in config.parameter_vector()), gyroscopic)
    if key not in _HCACHE:
        _HCACHE[key] = _generate_hessian(config, gyroscopic)
    return _HCACHE[key]


def dynamics_and_jacobian(config: PlantConfig, *, gyroscopic: bool = True):
    """Vectorised f and df/d(x, u) of Plant A for ``config`` (generated once
    per parameter vector)."""
    key = (tuple(float(v) for v in config.parameter_vector()), gyroscopic)
    if key not in _CACHE:
        _CACHE[key] = _generate(config, gyroscopic)
    return _CACHE[key]


def hs_defects(h, X, U, fj):
    """Hermite-Simpson defects of all segments and their Jacobian blocks.

    Args: h (scalar), X (12, N), U (4, N), fj from dynamics_and_jacobian.
    Returns D (S, 12) and the blocks dD/dh (S, 12), dD/dx_k, dD/dx_k1
    (S, 12, 12), dD/du_k, dD/du_k1 (S, 12, 4), S = N - 1.
    """
    F, Jk = fj(X, U)
    A, B = Jk[:, :, :NX], Jk[:, :, NX:]
    f0, f1 = F[:, :-1], F[:, 1:]
    xc = 0.5 * (X[:, :-1] + X[:, 1:]) + (h / 8.0) * (f0 - f1)
    uc = 0.5 * (U[:, :-1] + U[:, 1:])
    fc, Jc = fj(xc, uc)
    Ac, Bc = Jc[:, :, :NX], Jc[:, :, NX:]
    D = (1.5 / h * (X[:, 1:] - X[:, :-1]) - 0.25 * (f0 + f1) - fc).T
    eye = np.eye(NX)
    A0, A1, B0, B1 = A[:-1], A[1:], B[:-1], B[1:]
    # x_c's derivatives, then f_c's by the chain rule.
    dxc_x0 = 0.5 * eye + (h / 8.0) * A0
    dxc_x1 = 0.5 * eye - (h / 8.0) * A1
    dxc_h = ((f0 - f1) / 8.0).T
    dfc_x0 = Ac @ dxc_x0
    dfc_x1 = Ac @ dxc_x1
    dfc_u0 = (h / 8.0) * (Ac @ B0) + 0.5 * Bc
    dfc_u1 = -(h / 8.0) * (Ac @ B1) + 0.5 * Bc
    dfc_h = np.einsum("sij,sj->si", Ac, dxc_h)
    dD_x0 = -1.5 / h * eye - 0.25 * A0 - dfc_x0
    dD_x1 = 1.5 / h * eye - 0.25 * A1 - dfc_x1
    dD_u0 = -0.25 * B0 - dfc_u0
    dD_u1 = -0.25 * B1 - dfc_u1
    dD_h = (-1.5 / h ** 2 * (X[:, 1:] - X[:, :-1])).T - dfc_h
    return D, dD_h, dD_x0, dD_x1, dD_u0, dD_u1


class ChunkDefect:
    """The defects of segments [a, b) as one constraint on the variables
    [h, x_a..x_b (knot-major), u_a..u_b]."""

    def __init__(self, a: int, b: int, fj):
        self.a, self.b, self.fj = a, b, fj
        self.nk = b - a + 1                     # knots in the chunk
        self.num_vars = 1 + (NX + NU) * self.nk
        self.num_rows = NX * (b - a)
        s = np.arange(b - a)
        # Column index maps for the dense per-segment blocks.
        xcol = 1 + NX * np.arange(self.nk)[:, None] + np.arange(NX)
        ucol = 1 + NX * self.nk + NU * np.arange(self.nk)[:, None] \
            + np.arange(NU)
        self._cols = np.concatenate(
            [np.zeros((b - a, 1), int), xcol[s], xcol[s + 1], ucol[s],
             ucol[s + 1]], axis=1)              # (S, 33)
        self._rows = NX * s[:, None] + np.arange(NX)  # (S, 12)

    def sparsity(self):
        """(row, col) pairs of the structurally non-zero Jacobian entries."""
        r = np.broadcast_to(self._rows[:, :, None],
                            self._rows.shape + (self._cols.shape[1],))
        c = np.broadcast_to(self._cols[:, None, :], r.shape)
        return list(zip(r.ravel().tolist(), c.ravel().tolist()))

    def unpack(self, z):
        h = z[0]
        X = z[1:1 + NX * self.nk].reshape(self.nk, NX).T
        U = z[1 + NX * self.nk:].reshape(self.nk, NU).T
        return h, X, U

    def value_and_jacobian(self, z):
        h, X, U = self.unpack(np.asarray(z, float))
        D, d_h, d_x0, d_x1, d_u0, d_u1 = hs_defects(h, X, U, self.fj)
        blocks = np.concatenate([d_h[:, :, None], d_x0, d_x1, d_u0, d_u1],
                                axis=2)         # (S, 12, 33)
        J = np.zeros((self.num_rows, self.num_vars))
        J[self._rows[:, :, None], self._cols[:, None, :]] = blocks
        return D.ravel(), J

    def __call__(self, z):
        if z.dtype == object:
            v, J = self.value_and_jacobian(ExtractValue(z).ravel())
            return InitializeAutoDiff(v, J @ ExtractGradient(z)).ravel()
        return self.value_and_jacobian(z)[0]


class TrapezoidCost:
    """h * sum_k w_k (u_k'u_k + 1), w = (1/2, 1, ..., 1, 1/2): the trapezoid
    of Eq 4.96 as DirectCollocation's running cost, on [h, u_0..u_{N-1}]."""

    def __init__(self, num_knots: int):
        self.w = np.ones(num_knots)
        self.w[[0, -1]] = 0.5
        self.calls = 0
        self.callback_time = 0.0    # [s]

    def value_and_gradient(self, z):
        h, U = z[0], z[1:].reshape(-1, NU).T
        g = np.sum(U * U, axis=0) + 1.0
        grad = np.concatenate([[self.w @ g], (2.0 * h * self.w * U).T.ravel()])
        return h * (self.w @ g), grad

    def __call__(self, z):
        t0 = time.perf_counter()
        self.calls += 1
        try:
            if z.dtype == object:
                v, g = self.value_and_gradient(ExtractValue(z).ravel())
                return InitializeAutoDiff(
                    [v], g[None, :] @ ExtractGradient(z))[0, 0]
            return self.value_and_gradient(z)[0]
        finally:
            self.callback_time += time.perf_counter() - t0


class DefectCache:
    """One vectorised evaluation of every segment per solver iterate.

    SNOPT (through Drake) calls the program's visualization callbacks with
    the whole iterate as doubles before it evaluates the costs and
    constraints at that iterate; the callback computes all defects and
    Jacobian blocks at once (two numpy passes: knots, midpoints), and each
    narrow per-chunk binding then only copies its slice. A binding whose
    variables do not match the cached iterate (another solver, or a direct
    Eval) computes its own chunk instead, so results never depend on the
    call order.
    """

    def __init__(self, num_knots: int, fj):
        self.N, self.fj = num_knots, fj
        self.key = None
        self.hits = self.misses = 0
        self.callback_time = 0.0    # [s] wall time inside the callbacks

    def update(self, z):
        t0 = time.perf_counter()
        self._update(z)
        self.callback_time += time.perf_counter() - t0

    def _update(self, z):
        # A copy: the solver's buffer is reused after the callback returns.
        z = np.array(z, dtype=float)
        h = z[0]
        X = z[1:1 + NX * self.N].reshape(self.N, NX).T
        U = z[1 + NX * self.N:].reshape(self.N, NU).T
        self.h, self.X, self.U = h, X, U
        self.out = hs_defects(h, X, U, self.fj)
        self.key = z

    def lookup(self, a, b, zc):
        """Cached blocks of segments [a, b) if zc (that chunk's variables)
        matches the cached iterate, else None."""
        if self.key is None:
            return None
        nk = b - a + 1
        if zc[0] != self.h \
                or not np.array_equal(zc[1:1 + NX * nk],
                                      self.X[:, a:b + 1].T.ravel()) \
                or not np.array_equal(zc[1 + NX * nk:],
                                      self.U[:, a:b + 1].T.ravel()):
            return None
        return tuple(o[a:b] for o in self.out)


class CachedChunkDefect(ChunkDefect):
    """ChunkDefect that reads its blocks from a :class:`DefectCache`."""

    def __init__(self, a, b, fj, cache: DefectCache):
        super().__init__(a, b, fj)
        self.cache = cache
        self._last = None           # (values, defects, Jacobian)

    def value_and_jacobian(self, z):
        z = np.asarray(z, float)
        out = self.cache.lookup(self.a, self.b, z)
        if out is None:
            self.cache.misses += 1
            return super().value_and_jacobian(z)
        self.cache.hits += 1
        D, d_h, d_x0, d_x1, d_u0, d_u1 = out
        blocks = np.concatenate([d_h[:, :, None], d_x0, d_x1, d_u0, d_u1],
                                axis=2)
        J = np.zeros((self.num_rows, self.num_vars))
        J[self._rows[:, :, None], self._cols[:, None, :]] = blocks
        return D.ravel(), J

    def __call__(self, z):
        t0 = time.perf_counter()
        try:
            return self._call(z)
        finally:
            self.cache.callback_time += time.perf_counter() - t0

    def _memo(self, zv):
        # IPOPT (through Drake) asks twice per iterate, values (double) then
        # the Jacobian (AutoDiff): the second call reuses the first's work.
        if self._last is not None and np.array_equal(zv, self._last[0]):
            self.cache.hits += 1
            return self._last[1], self._last[2]
        v, J = self.value_and_jacobian(zv)
        self._last = (np.array(zv, float), v, J)
        return v, J

    def _call(self, z):
        if z.dtype == object:
            v, J = self._memo(ExtractValue(z).ravel())
            G = ExtractGradient(z)
            if G.shape[0] != G.shape[1] or not np.array_equal(
                    G, np.eye(G.shape[0])):
                J = J @ G
            return InitializeAutoDiff(v, J).ravel()
        return self._memo(np.asarray(z, float))[0]


class KnotProgram:
    """The decision variables of the vectorised transcription with the
    DirectCollocation-like accessors the shared constraint builder uses
    (state(k), input(), AddConstraintToAllKnotPoints, ...)."""

    def __init__(self, prog, num_knots: int):
        from pydrake.symbolic import MakeVectorContinuousVariable as mk
        self._prog, self.N = prog, num_knots
        self.h = prog.NewContinuousVariables(1, "h")
        self.X = prog.NewContinuousVariables(NX, num_knots, "x")
        self.U = prog.NewContinuousVariables(NU, num_knots, "u")
        self._x_ph, self._u_ph = mk(NX, "x_ph"), mk(NU, "u_ph")

    def prog(self):
        return self._prog

    def state(self, k=None):
        return self._x_ph if k is None else self.X[:, k]

    def input(self, k=None):
        return self._u_ph if k is None else self.U[:, k]

    def initial_state(self):
        return self.X[:, 0]

    def final_state(self):
        return self.X[:, -1]

    def decision_vector(self):
        """[h, x_0..x_{N-1} (knot-major), u_0..u_{N-1}]."""
        return np.concatenate([self.h, self.X.T.ravel(), self.U.T.ravel()])

    def AddConstraintToAllKnotPoints(self, f):
        from pydrake.symbolic import Formula
        formulas = [f] if isinstance(f, Formula) else list(np.ravel(f))
        out = []
        for k in range(self.N):
            env = {a: b for a, b in zip(self._x_ph, self.X[:, k])}
            env.update({a: b for a, b in zip(self._u_ph, self.U[:, k])})
            subs = np.array([g.Substitute(env) for g in formulas])
            out.append(self._prog.AddConstraint(subs))
        return out
