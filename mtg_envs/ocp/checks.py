"""Argument checks of the optimal control entry points, before anything is built.

The scalar checks are :mod:`mtg_envs.checks`' (shared with the environments); here are
the optimal control's own: solver options, meshes, bounds. Each check raises ``ValueError`` (``TypeError`` for a wrong type) with one line that
names the argument, what it was and what is allowed, instead of an error from deep in
CasADi or numpy (or, worse, a "successful" solve of a degenerate problem).
"""

from __future__ import annotations

import numpy as np

from ..checks import choice, positive_int, real  # noqa: F401  (checks.real, ...)

#: IPOPT linear solvers that CasADi's wheels carry. The HSL solvers (ma27, ma57, ma86,
#: ma97) and pardiso are absent: IPOPT fails with a bogus iteration count, and ma97
#: kills the process (measured-facts).
LINEAR_SOLVERS = ("mumps", "spral")


def solver_options(tol=1e-6, max_iter=1000, print_level=0, linear_solver="mumps",
                   ipopt_options=None):
    real("tol", tol, low=0, low_open=True)
    positive_int("max_iter", max_iter)
    if positive_int("print_level", print_level, minimum=0) > 12:
        raise ValueError(f"print_level must be an integer in [0, 12], got {print_level!r}")
    choice("linear_solver", linear_solver, LINEAR_SOLVERS)
    if ipopt_options is not None and not isinstance(ipopt_options, dict):
        raise TypeError(f"ipopt_options must be a dict of IPOPT options, got "
                        f"{type(ipopt_options).__name__}")


def mesh(values):
    """A mesh of horizon fractions: at least 2 nodes, from 0 to 1, strictly increasing."""
    m = np.asarray(values, dtype=float)
    if m.ndim != 1 or m.size < 2:
        raise ValueError(f"mesh must have at least 2 nodes (1 interval), got {m.size}")
    if not np.all(np.isfinite(m)):
        raise ValueError("mesh must be finite")
    if m[0] != 0.0 or m[-1] != 1.0:
        raise ValueError(f"mesh must run from 0 to 1 (fractions of the horizon), got "
                         f"{m[0]:g} to {m[-1]:g}")
    if np.any(np.diff(m) <= 0):
        k = int(np.flatnonzero(np.diff(m) <= 0)[0])
        raise ValueError(f"mesh must increase strictly; node {k + 1} ({m[k + 1]:g}) is not "
                         f"after node {k} ({m[k]:g})")
    return m


def bounds(name, pair, n):
    """``(lower, upper)`` broadcastable to ``n`` values, finite or infinite, lower <= upper."""
    try:
        lo, hi = pair
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a pair (lower, upper)") from None
    out = []
    for side, v in (("lower", lo), ("upper", hi)):
        a = np.asarray(v, dtype=float)
        try:
            a = np.broadcast_to(a, (n,)) if a.ndim <= 1 else None
        except ValueError:
            a = None
        if a is None:
            raise ValueError(f"{name} {side} bound has shape {np.shape(v)}; expected {n} "
                             "values (or one for all)")
        if np.any(np.isnan(a)):
            raise ValueError(f"{name} {side} bound has NaN")
        out.append(a)
    bad = np.flatnonzero(out[0] > out[1])
    if bad.size:
        k = int(bad[0])
        raise ValueError(f"{name}: lower bound {out[0][k]:g} > upper bound {out[1][k]:g} at "
                         f"index {k}")
    return out
