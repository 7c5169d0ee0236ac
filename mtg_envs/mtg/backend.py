"""Backend switch: one function body for numpy arrays and CasADi symbols.

The MTG equations in :mod:`mtg_envs.mtg.curves` are written against the tiny
namespace below (``exp``, ``sqrt``, ``where``, ``fmin``, ``fmax``, and ``take`` to gather
vector elements by index). Which one is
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

NUMPY = SimpleNamespace(
    name="numpy",
    exp=np.exp,
    sqrt=np.sqrt,
    where=np.where,
    fmin=np.minimum,
    fmax=np.maximum,
    take=lambda x, idx: x[idx],
)

if _ca is not None:
    CASADI = SimpleNamespace(
        name="casadi",
        exp=_ca.exp,
        sqrt=_ca.sqrt,
        where=_ca.if_else,
        fmin=_ca.fmin,
        fmax=_ca.fmax,
        take=lambda x, idx: x[idx, 0],  # a column, also for a 1 x 1 x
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
