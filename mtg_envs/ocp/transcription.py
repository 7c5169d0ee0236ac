"""Direct collocation of an optimal control problem into a sparse NLP (CasADi + IPOPT).

A problem gives, on a mesh of ``N`` intervals:

* states ``x`` (``nx``) with dynamics ``xdot = f(x, u, p)``, controls ``u`` (``nu``),
  per-point data ``p`` (e.g. measured GRF and reference coordinates at that time);
* algebraic path constraints ``g(x, u, p) = 0`` and a running cost ``L(x, u, p)``.

Schemes (``scheme``):

* ``"trapezoidal"``: points at the mesh nodes; ``x[k+1] - x[k] = h/2 (f[k] + f[k+1])``;
  cost by the trapezoidal rule;
* ``"hermite-simpson"`` (separated form): points at nodes and interval midpoints;
  ``x[m] = (x[k] + x[k+1])/2 + h/8 (f[k] - f[k+1])``,
  ``x[k+1] - x[k] = h/6 (f[k] + 4 f[m] + f[k+1])``; cost by Simpson's rule;
* ``"radau"`` (Legendre-Gauss-Radau, the family GPOPS-II uses; degree
  :data:`RADAU_DEGREE` = 3 per interval): points at the nodes and the interior Radau
  roots; in each interval the state is the degree-3 polynomial through its start and its
  3 Radau points (the last is the next node), collocated at those 3 points; cost by
  Radau quadrature. The mesh's first node is not a collocation point: its control is
  the extrapolation of the first interval's controls, and neither dynamics nor path
  constraints are imposed there (``Solution.collocated`` is False there).

The final time is fixed (mesh given in s) or free (``T`` a decision variable, the mesh
scaled by it). Optional boundary constraints ``b(x_0, x_T, T) = 0`` and a cost ``phi(J,
x_0, x_T, T)`` of the integrated running cost ``J`` (predictive gait: a mirrored half
cycle, effort per distance). Everything is built as SX and solved by IPOPT with exact second
derivatives (MUMPS with METIS ordering); variables and constraints are laid out point by
point, so the KKT matrix is banded. :class:`Solution` carries the solver's statistics,
and a solve that did not converge is marked so (``success`` False, ``status`` IPOPT's message).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from . import checks

SCHEMES = ("trapezoidal", "hermite-simpson", "radau")
RADAU_DEGREE = 3


def radau_matrices(d: int = RADAU_DEGREE):
    """Radau collocation on [0, 1]: roots ``tau`` (``d``, the last 1), the derivative
    matrix ``D`` (``d x (d+1)``: ``D @ [x(0), x(tau_1..d)] = dx/ds`` at the roots), the
    quadrature weights ``w`` (``d``) and the extrapolation ``e`` (``d``) of a polynomial
    through the roots to 0."""
    tau = np.asarray(ca.collocation_points(d, "radau"), float)
    pts = np.r_[0.0, tau]
    D = np.zeros((d, d + 1))
    for j in range(d + 1):
        lj = np.poly1d([1.0])
        for r in range(d + 1):
            if r != j:
                lj *= np.poly1d([1.0, -pts[r]]) / (pts[j] - pts[r])
        D[:, j] = lj.deriv()(tau)
    w = np.zeros(d)
    e = np.zeros(d)
    for j in range(d):
        mj = np.poly1d([1.0])
        for r in range(d):
            if r != j:
                mj *= np.poly1d([1.0, -tau[r]]) / (tau[j] - tau[r])
        w[j] = mj.integ()(1.0)  # Radau quadrature: exact to degree 2 d - 2
        e[j] = mj(0.0)
    return tau, D, w, e


@dataclass
class Solution:
    """Result of one NLP solve.

    Attributes:
        success: IPOPT reported convergence (``Solve_Succeeded`` or ``Solved_To_Acceptable_Level``).
        status: IPOPT's return status.
        iterations: IPOPT iterations.
        setup_s, solve_s: wall time to build the NLP and solver, and of the solve, s.
        cost: objective value.
        t: times of the points (nodes, and the midpoints or interior Radau points), s.
        node: boolean mask of the mesh nodes among the points.
        collocated: mask of the points where dynamics and path constraints are imposed
            (all but the first for ``"radau"``; all for the other schemes).
        x, u: states and controls at the points, ``(n_points, nx)`` / ``(n_points, nu)``.
        T: final time (s).
        extra: problem-specific outputs (e.g. MTG torques), arrays over the points.
    """

    success: bool
    status: str
    iterations: int
    setup_s: float
    solve_s: float
    cost: float
    t: np.ndarray
    node: np.ndarray
    x: np.ndarray
    u: np.ndarray
    T: float
    extra: dict = field(default_factory=dict)
    collocated: np.ndarray | None = None

    def summary(self) -> dict:
        return {"success": self.success, "status": self.status, "iterations": self.iterations,
                "setup_s": self.setup_s, "solve_s": self.solve_s, "cost": self.cost,
                "final_time_s": self.T}


@dataclass
class Problem:
    """An OCP to transcribe.

    Attributes:
        f: CasADi Function ``(x, u, p) -> xdot``.
        g: CasADi Function ``(x, u, p) -> path constraint values`` (== 0), or None.
        L: CasADi Function ``(x, u, p) -> running cost`` (scalar).
        mesh: fractions of the horizon at the nodes, in [0, 1], increasing (``N + 1``).
        p_at: callable ``s -> p`` (``s`` the fraction of the horizon) giving the data at
            any point of the scheme; or None if ``np == 0``.
        x_bounds, u_bounds: ``(lower, upper)`` arrays, broadcastable to the points.
        x_guess, u_guess: callables ``s -> value``.
        T: final time (s) if fixed, or ``(T_min, T_max, T_guess)`` if free.
        x_initial, x_final: fixed boundary values (NaN = free), or None.
        boundary: optional ``Function (x_0, x_T, T) -> values`` constrained ``== 0`` (e.g.
            a periodic or mirrored gait); ``boundary_scale`` its typical magnitudes.
        objective: optional ``Function (J, x_0, x_T, T) -> cost`` of the integrated
            running cost ``J`` (e.g. effort per distance travelled); default ``J``.
        outputs: optional ``{name: Function (x, u, p) -> value}`` evaluated on the solution.
        x_scale, u_scale, g_scale: typical magnitudes of the states, controls and path
            constraints (default 1): IPOPT sees ``x / x_scale``, ``g / g_scale``, and the
            defects scaled like the states.
    """

    f: ca.Function
    g: ca.Function | None
    L: ca.Function
    mesh: np.ndarray
    p_at: object
    x_bounds: tuple
    u_bounds: tuple
    x_guess: object
    u_guess: object
    T: object
    x_initial: np.ndarray | None = None
    x_final: np.ndarray | None = None
    outputs: dict = field(default_factory=dict)
    x_scale: np.ndarray | None = None
    u_scale: np.ndarray | None = None
    g_scale: np.ndarray | None = None
    boundary: ca.Function | None = None
    boundary_scale: np.ndarray | None = None
    objective: ca.Function | None = None


def check_problem(problem: Problem) -> None:
    """``ValueError`` naming what is wrong with a Problem (mesh, bounds, times, ends)."""
    nx, nu = problem.f.size1_in(0), problem.f.size1_in(1)
    checks.mesh(problem.mesh)
    xlo, xhi = checks.bounds("x_bounds", problem.x_bounds, nx)
    checks.bounds("u_bounds", problem.u_bounds, nu)
    for name, scale, n in (("x_scale", problem.x_scale, nx), ("u_scale", problem.u_scale, nu)):
        if scale is None:
            continue
        v = np.asarray(scale, dtype=float)
        if v.shape != (n,) or not np.all(np.isfinite(v)) or np.any(v <= 0):
            raise ValueError(f"{name} must be {n} finite positive magnitudes (one per "
                             f"variable), got {np.array2string(v, threshold=8)}")
    for name, guess, n in (("x_guess", problem.x_guess, nx), ("u_guess", problem.u_guess, nu)):
        if not callable(guess):
            raise TypeError(f"{name} must be a callable s -> value (s in [0, 1]), got "
                            f"{type(guess).__name__}")
        for s_ in (0.0, 1.0):
            v = np.asarray(guess(s_), dtype=float).ravel()
            if v.size != n or not np.all(np.isfinite(v)):
                raise ValueError(f"{name}({s_:g}) must be {n} finite values, got "
                                 f"{v.size} ({np.array2string(v, threshold=8)})")
    if isinstance(problem.T, (tuple, list)):
        if len(problem.T) != 3:
            raise ValueError(f"T must be a fixed time or (T_min, T_max, T_guess), got "
                             f"{problem.T!r}")
        t_min, t_max, t_guess = (checks.real(n, v) for n, v in
                                 zip(("T_min", "T_max", "T_guess"), problem.T))
        if not 0 < t_min < t_max:
            raise ValueError(f"the final time bounds must satisfy 0 < T_min < T_max, got "
                             f"({t_min:g}, {t_max:g})")
        if not t_min <= t_guess <= t_max:
            raise ValueError(f"T_guess {t_guess:g} is outside [{t_min:g}, {t_max:g}]")
    else:
        checks.real("T (final time, s)", problem.T, low=0, low_open=True)
    for name, fun, sizes in (("boundary", problem.boundary, (nx, nx, 1)),
                             ("objective", problem.objective, (1, nx, nx, 1))):
        if fun is not None and tuple(fun.size1_in(i) for i in range(fun.n_in())) != sizes:
            raise ValueError(f"{name} must be a Function of inputs sized {sizes}, got "
                             f"{tuple(fun.size1_in(i) for i in range(fun.n_in()))}")
    for name, fixed in (("x_initial", problem.x_initial), ("x_final", problem.x_final)):
        if fixed is None:
            continue
        v = np.asarray(fixed, dtype=float)
        if v.shape != (nx,):
            raise ValueError(f"{name} must have {nx} values (NaN for free), got {v.shape}")
        out = ~np.isnan(v) & ((v < xlo) | (v > xhi))
        if out.any():
            k = int(np.flatnonzero(out)[0])
            raise ValueError(f"{name}[{k}] = {v[k]:g} is outside the state bounds "
                             f"[{xlo[k]:g}, {xhi[k]:g}]")


def points(mesh, scheme):
    """Fractions of the horizon of the collocation points and the mask of the nodes."""
    mesh = np.asarray(mesh, dtype=float)
    if scheme == "trapezoidal":
        return mesh.copy(), np.ones(len(mesh), bool)
    if scheme == "hermite-simpson":
        s = np.empty(2 * len(mesh) - 1)
        s[0::2] = mesh
        s[1::2] = 0.5 * (mesh[:-1] + mesh[1:])
        node = np.zeros(len(s), bool)
        node[0::2] = True
        return s, node
    if scheme == "radau":
        tau = radau_matrices()[0]
        h = np.diff(mesh)
        s = np.r_[mesh[0], (mesh[:-1, None] + h[:, None] * tau[None, :]).ravel()]
        s[RADAU_DEGREE::RADAU_DEGREE] = mesh[1:]  # exact node values
        node = np.zeros(len(s), bool)
        node[0::RADAU_DEGREE] = True
        return s, node
    raise ValueError(f"unknown scheme {scheme!r}; choose one of {SCHEMES}")


def _collocate(scheme, mesh, T, X, F, Lv, inv_xs, per_point):
    """Append each interval's (scaled) defects to ``per_point`` at the point where they
    are collocated; return the cost integrated by the scheme's quadrature."""
    cost = 0
    if scheme == "radau":
        _, D, w, _ = radau_matrices()
    for k in range(len(mesh) - 1):
        h = T * (mesh[k + 1] - mesh[k])
        if scheme == "trapezoidal":
            a, b = k, k + 1
            per_point[a].append((X[:, b] - X[:, a] - h / 2 * (F[a] + F[b])) * inv_xs)
            cost += h / 2 * (Lv[a] + Lv[b])
        elif scheme == "radau":
            a = k * RADAU_DEGREE
            for j in range(RADAU_DEGREE):
                c = a + 1 + j
                dx = sum(D[j, r] * X[:, a + r] for r in range(RADAU_DEGREE + 1))
                per_point[c].append((dx - h * F[c]) * inv_xs)
                cost += h * w[j] * Lv[c]
        else:
            a, m, b = 2 * k, 2 * k + 1, 2 * k + 2
            per_point[a].append((X[:, b] - X[:, a] - h / 6 * (F[a] + 4 * F[m] + F[b])) * inv_xs)
            per_point[m].append((X[:, m] - (X[:, a] + X[:, b]) / 2 - h / 8 * (F[a] - F[b]))
                                * inv_xs)
            cost += h / 6 * (Lv[a] + 4 * Lv[m] + Lv[b])
    return cost


def solve(problem: Problem, scheme: str = "hermite-simpson", tol: float = 1e-6,
          max_iter: int = 1000, print_level: int = 0, linear_solver: str = "mumps",
          ipopt_options: dict | None = None) -> Solution:
    """Transcribe and solve ``problem``; see the module docstring.

    ``ipopt_options``: further IPOPT options by name (e.g. ``{"mu_strategy": "adaptive"}``).
    The problem and options are checked first (:func:`check_problem`): a degenerate
    problem raises ``ValueError`` instead of "solving".
    """
    return transcribe(problem, scheme, tol, max_iter, print_level, linear_solver,
                      ipopt_options).solve()


def transcribe(problem: Problem, scheme: str = "hermite-simpson", tol: float = 1e-6,
               max_iter: int = 1000, print_level: int = 0, linear_solver: str = "mumps",
               ipopt_options: dict | None = None) -> Transcription:
    """``problem`` as an NLP and its IPOPT solver, built once (arguments as :func:`solve`):
    :meth:`Transcription.solve` solves it, again and again, with other fixed initial and
    final states and initial guesses (a controller that re-solves from each state)."""
    t0 = time.perf_counter()
    checks.choice("scheme", scheme, SCHEMES)
    checks.solver_options(tol, max_iter, print_level, linear_solver, ipopt_options)
    check_problem(problem)
    f, g, L = problem.f, problem.g, problem.L
    nx, nu = f.size1_in(0), f.size1_in(1)
    s, node = points(problem.mesh, scheme)
    npts = len(s)
    xs = np.ones(nx) if problem.x_scale is None else np.asarray(problem.x_scale, float)
    us = np.ones(nu) if problem.u_scale is None else np.asarray(problem.u_scale, float)
    Xs = ca.SX.sym("X", nx, npts)  # the NLP's (scaled) variables
    Us = ca.SX.sym("U", nu, npts)
    X = ca.diag(ca.DM(xs)) @ Xs
    U = ca.diag(ca.DM(us)) @ Us
    inv_xs = ca.DM(1.0 / xs)
    free_T = isinstance(problem.T, (tuple, list))
    Tvar = ca.SX.sym("T") if free_T else ca.SX(float(problem.T))
    P = [ca.DM(problem.p_at(si)) if problem.p_at is not None else ca.DM.zeros(0, 1) for si in s]

    F = [f(X[:, i], U[:, i], P[i]) for i in range(npts)]
    Lv = [L(X[:, i], U[:, i], P[i]) for i in range(npts)]
    # constraints grouped by point: the path constraints of point i, then the defects
    # collocated there (variables are ordered by point too)
    collocated = np.ones(npts, bool)
    collocated[0] = scheme != "radau"
    per_point = [[] for _ in range(npts)]
    if g is not None:
        gs = 1.0 if problem.g_scale is None else ca.DM(1.0 / np.asarray(problem.g_scale, float))
        for i in np.flatnonzero(collocated):
            per_point[i].append(g(X[:, i], U[:, i], P[i]) * gs)
    cost = _collocate(scheme, np.asarray(problem.mesh, float), Tvar, X, F, Lv, inv_xs, per_point)
    if problem.objective is not None:
        cost = problem.objective(cost, X[:, 0], X[:, -1], Tvar)
    if problem.boundary is not None:  # imposed with the last point's constraints
        bs = 1.0 if problem.boundary_scale is None else \
            ca.DM(1.0 / np.asarray(problem.boundary_scale, float))
        per_point[-1].append(problem.boundary(X[:, 0], X[:, -1], Tvar) * bs)
    if scheme == "radau":  # the first node's control: extrapolated from its interval's
        e = radau_matrices()[3]
        per_point[0].append(Us[:, 0] - sum(e[j] * Us[:, 1 + j] for j in range(RADAU_DEGREE)))
    cons = [c for group in per_point for c in group]
    n_cons = sum(c.numel() for c in cons)
    lbg = np.zeros(n_cons)  # equality constraints: ubg = lbg

    def bounds(b, n):
        lo, hi = (np.broadcast_to(np.asarray(v, float), (npts, n)).copy() for v in b)
        return lo, hi

    xlo, xhi = bounds(problem.x_bounds, nx)
    ulo, uhi = bounds(problem.u_bounds, nu)
    box = (xlo.copy() / xs, xhi.copy() / xs)  # the state bounds before the ends are fixed
    for fixed, idx in ((problem.x_initial, 0), (problem.x_final, npts - 1)):
        if fixed is not None:
            fixed = np.asarray(fixed, float)
            mask = ~np.isnan(fixed)
            xlo[idx, mask] = xhi[idx, mask] = fixed[mask]
    x0 = np.array([problem.x_guess(si) for si in s], float).reshape(npts, nx)
    u0 = np.array([problem.u_guess(si) for si in s], float).reshape(npts, nu)
    # variables point by point (vec() is column-major): x_i, u_i; bounds and guess scaled
    w = [ca.vec(ca.vertcat(Xs, Us))]
    lbw = [np.hstack([xlo / xs, ulo / us]).ravel()]
    ubw = [np.hstack([xhi / xs, uhi / us]).ravel()]
    w0 = [np.hstack([np.clip(x0, xlo, xhi) / xs, np.clip(u0, ulo, uhi) / us]).ravel()]
    if free_T:
        T_min, T_max, T_guess = problem.T
        w.append(Tvar)
        lbw.append([T_min])
        ubw.append([T_max])
        w0.append([T_guess])
    nlp = {"x": ca.vertcat(*w), "f": cost, "g": ca.vertcat(*cons)}
    opts = {"ipopt.tol": tol, "ipopt.max_iter": max_iter, "ipopt.print_level": print_level,
            "ipopt.linear_solver": linear_solver, "print_time": False,
            "ipopt.sb": "yes"}
    if linear_solver == "mumps":
        # METIS ordering: on the MTG tracking KKT (7500 rows, tau substituted) 58, not 88 ms per
        # iteration against MUMPS' automatic choice (measured, full gait cycle). Without
        # MUMPS' permuting scaling and with a pivot tolerance of 1e-8 (default 1e-6), MTG
        # tracking (cost B, 80 % window) took 106 instead of 125 iterations and 3.5
        # instead of 4.3 s to the same optimum.
        opts["ipopt.mumps_pivot_order"] = 5
        opts["ipopt.mumps_permuting_scaling"] = 0
        opts["ipopt.mumps_pivtol"] = 1e-8
    opts.update({f"ipopt.{k}": v for k, v in (ipopt_options or {}).items()})
    solver = ca.nlpsol("ocp", "ipopt", nlp, opts)
    setup = time.perf_counter() - t0
    return Transcription(problem, solver, setup, np.concatenate([np.ravel(v) for v in w0]),
                         np.concatenate([np.ravel(v) for v in lbw]),
                         np.concatenate([np.ravel(v) for v in ubw]), lbg, s, node,
                         collocated, P, xs, us, free_T, box)


class Transcription:
    """A transcribed :class:`Problem` with its solver (from :func:`transcribe`).

    :meth:`solve` runs IPOPT from the problem's initial guess, or from ``guess``, with the
    problem's fixed ends or others (``x_initial``/``x_final``, NaN = free, as in
    :class:`Problem`); the NLP is not rebuilt. ``t_fraction`` are the points' fractions of
    the horizon, ``node`` the mesh nodes among them.
    """

    def __init__(self, problem, solver, setup_s, w0, lbw, ubw, lbg, s, node, collocated, P,
                 xs, us, free_T, box):
        self.problem, self.solver, self.setup_s = problem, solver, setup_s
        self._w0, self._lbw, self._ubw, self._lbg = w0, lbw, ubw, lbg
        self.t_fraction, self.node, self.collocated, self._P = s, node, collocated, P
        self._xs, self._us, self._free_T = xs, us, free_T
        self.nx, self.nu = problem.f.size1_in(0), problem.f.size1_in(1)
        self._box, self._solves = box, 0

    def _fix(self, lbw, ubw, point, value, name):
        """Fix the state at ``point`` to ``value`` (NaN: free within the state bounds)."""
        value = np.asarray(value, float).ravel()
        if value.shape != (self.nx,):
            raise ValueError(f"{name} must have {self.nx} values (NaN for free), got "
                             f"{value.shape}")
        box_lo, box_hi = self._box[0][point], self._box[1][point]
        free = np.isnan(value)
        x = value / self._xs
        out = ~free & ((x < box_lo - 1e-12) | (x > box_hi + 1e-12))
        if out.any():
            j = int(np.flatnonzero(out)[0])
            raise ValueError(f"{name}[{j}] = {value[j]:g} is outside the state bounds "
                             f"[{box_lo[j] * self._xs[j]:g}, {box_hi[j] * self._xs[j]:g}]")
        k = point * (self.nx + self.nu)
        lbw[k:k + self.nx] = np.where(free, box_lo, x)
        ubw[k:k + self.nx] = np.where(free, box_hi, x)

    def _widen_end(self, lbw, ubw, point, tolerance):
        """Let the fixed states at ``point`` lie within ``tolerance`` of their values."""
        tol = np.asarray(tolerance, float).ravel()
        if tol.shape != (self.nx,) or not np.all(np.isfinite(tol)) or np.any(tol < 0):
            raise ValueError(f"final_tolerance must be {self.nx} non-negative finite values "
                             f"(the states' units), got {tolerance!r}")
        k = point * (self.nx + self.nu)
        lo, hi = lbw[k:k + self.nx], ubw[k:k + self.nx]
        fixed = lo == hi
        centre = lo.copy()
        lbw[k:k + self.nx] = np.where(fixed, np.maximum(self._box[0][point],
                                                        centre - tol / self._xs), lo)
        ubw[k:k + self.nx] = np.where(fixed, np.minimum(self._box[1][point],
                                                        centre + tol / self._xs), hi)

    def solve(self, x_initial=None, x_final=None, guess=None,
              final_tolerance=None) -> Solution:
        """Solve; ``x_initial``/``x_final`` replace the problem's fixed ends (NaN = free),
        ``guess`` = ``(x, u)`` at the points (``(n_points, nx)``, ``(n_points, nu)``; with a
        free final time ``(x, u, T)``) replaces its initial guess. ``final_tolerance``
        (one non-negative value per state, the states' units) lets the end lie anywhere
        within that distance of its fixed value (inside the state bounds) instead of on it:
        e.g. the optimum of a task whose success needs only a goal band."""
        t1 = time.perf_counter()
        nx, nu, npts = self.nx, self.nu, len(self.t_fraction)
        lbw, ubw, w0 = self._lbw.copy(), self._ubw.copy(), self._w0.copy()
        if x_initial is not None:
            self._fix(lbw, ubw, 0, x_initial, "x_initial")
        if x_final is not None:
            self._fix(lbw, ubw, npts - 1, x_final, "x_final")
        if final_tolerance is not None:
            self._widen_end(lbw, ubw, npts - 1, final_tolerance)
        if guess is not None:
            gx, gu = (np.asarray(v, float) for v in guess[:2])
            if gx.shape != (npts, nx) or gu.shape != (npts, nu):
                raise ValueError(f"guess must be x {(npts, nx)} and u {(npts, nu)} at the "
                                 f"points, got {gx.shape} and {gu.shape}")
            w0[:(nx + nu) * npts] = np.hstack([gx / self._xs, gu / self._us]).ravel()
            if self._free_T and len(guess) > 2:
                w0[-1] = float(guess[2])
        w0 = np.clip(w0, lbw, ubw)
        sol = self.solver(x0=w0, lbx=lbw, ubx=ubw, lbg=self._lbg, ubg=self._lbg)
        solve_s = time.perf_counter() - t1
        return self._solution(sol, solve_s)

    def _solution(self, sol, solve_s) -> Solution:
        problem, solver, P = self.problem, self.solver, self._P
        nx, nu, npts = self.nx, self.nu, len(self.t_fraction)
        xs, us, free_T = self._xs, self._us, self._free_T
        s, node, collocated, g = self.t_fraction, self.node, self.collocated, problem.g
        setup = self.setup_s if self._solves == 0 else 0.0  # the first solve carries it
        self._solves += 1
        stats = solver.stats()
        wopt = np.asarray(sol["x"]).ravel()
        xu = wopt[:(nx + nu) * npts].reshape(npts, nx + nu)
        x_sol, u_sol = xu[:, :nx] * xs, xu[:, nx:] * us
        T = float(wopt[-1]) if free_T else float(problem.T)
        status = stats.get("return_status", "unknown")
        out = Solution(success=bool(stats.get("success", False)), status=status,
                       iterations=int(stats.get("iter_count", -1)), setup_s=setup, solve_s=solve_s,
                       cost=float(sol["f"]), t=s * T, node=node, x=x_sol, u=u_sol, T=T,
                       collocated=collocated)
        # where the solve's time went (s): IPOPT's own work, mostly the linear solver, is
        # the total less the function evaluations
        out.extra["timings"] = {k[7:]: float(v) for k, v in stats.items()
                                if k.startswith("t_wall_") and isinstance(v, (int, float))}
        regs = stats.get("iterations", {}).get("regularization_size", [])
        out.extra["regularised_iterations"] = int(sum(1 for r in regs if r > 0))
        # outputs at every point in one call of each function (mapped over the points)
        Pm = ca.horzcat(*P)
        for name, fun in problem.outputs.items():
            out.extra[name] = np.asarray(fun.map(npts)(x_sol.T, u_sol.T, Pm)).T.reshape(npts, -1)
        if g is not None:  # at the points where the path constraints are imposed
            idx = np.flatnonzero(collocated)
            out.extra["path_residual"] = np.asarray(g.map(len(idx))(
                x_sol[idx].T, u_sol[idx].T, Pm[:, idx.tolist()])).T.reshape(len(idx), -1)
        return out
