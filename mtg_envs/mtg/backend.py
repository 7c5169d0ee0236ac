"""Backend switch: one function body for numpy arrays and CasADi symbols.

The MTG equations in :mod:`mtg_envs.mtg.curves` are written against the tiny
namespace below (``exp``, ``expm1``, ``sqrt``, ``tanh``, ``where``, ``fmin``, ``fmax``, ``take`` to gather
vector elements by index along the last axis, ``concat`` to join vectors, and
``directional_derivative``, see :func:`_numpy_directional_derivative`). Which one is
used follows the arguments: any CasADi ``SX``/``MX``/``DM`` selects CasADi,
anything else numpy. Numpy is the simulator's path (vectorised over MTGs);
CasADi is the optimiser's (symbolic, with exact derivatives).
"""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np

try:  # casadi is a core dependency, but keep the simulator importable without it
    import casadi as _ca
except ImportError:  # pragma: no cover - exercised only in broken installs
    _ca = None

#: Complex step of :func:`_numpy_directional_derivative` (any tiny value is exact: the
#: step never meets a subtraction of nearly equal numbers).
COMPLEX_STEP = 1e-20


def _numpy_directional_derivative(f, x):
    """``f(x)`` and ``d/ds f(x + s * ones)`` at ``s = 0``, by a two-sided complex step.

    ``f`` must be written with this namespace's functions (they accept complex
    arguments). It is evaluated once on a stacked ``(2, ...)`` argument,
    ``x + i h`` and ``x - i h``: for an analytic ``f`` each row's imaginary part is
    ``+-h f'`` to rounding, so the derivative is exact. Where ``fmin``/``fmax`` tie (a
    kink) the two rows take opposite sides (numpy orders complex numbers by real, then
    imaginary part), and their mean is the mean of the one-sided slopes, which is the
    value CasADi's derivative of ``fmin``/``fmax`` gives at a tie too.
    """
    x = np.asarray(x, dtype=float)
    h = COMPLEX_STEP
    y = f(np.stack([x + 1j * h, x - 1j * h]))
    return y[0].real, (y[0].imag - y[1].imag) * (0.5 / h)


NUMPY = SimpleNamespace(
    name="numpy",
    exp=np.exp,
    expm1=np.expm1,
    sqrt=np.sqrt,
    tanh=np.tanh,
    where=np.where,
    fmin=np.minimum,
    fmax=np.maximum,
    take=lambda x, idx: x[..., idx],
    concat=lambda parts: np.concatenate(parts, axis=-1),
    directional_derivative=_numpy_directional_derivative,
)

def _casadi_directional_derivative(f, x):
    """``f(x)`` and its forward derivative along ``ones`` (``x`` a CasADi symbol)."""
    y = f(x)
    return y, _ca.jtimes(y, x, _ca.DM.ones(x.shape[0]))


if _ca is not None:
    CASADI = SimpleNamespace(
        name="casadi",
        exp=_ca.exp,
        expm1=_ca.expm1,
        sqrt=_ca.sqrt,
        tanh=_ca.tanh,
        where=_ca.if_else,
        fmin=_ca.fmin,
        fmax=_ca.fmax,
        take=lambda x, idx: x[idx, 0],  # a column, also for a 1 x 1 x
        concat=lambda parts: _ca.vertcat(*parts),
        directional_derivative=_casadi_directional_derivative,
    )
    _SYMBOLIC = (_ca.SX, _ca.MX, _ca.DM)
else:  # pragma: no cover
    CASADI = None
    _SYMBOLIC = ()


def backend_of(*args):
    """Return the CasADi namespace if any argument is a CasADi type, else numpy's."""
    for a in args:
        if type(a) is not np.ndarray and _SYMBOLIC and isinstance(a, _SYMBOLIC):
            return CASADI
    return NUMPY
