"""Multibody dynamics in CasADi, built from compiled MuJoCo models."""

from .rnea import inverse_dynamics
from .trial_id import compare_with_opensim, rmse, trial_inverse_dynamics

__all__ = ["inverse_dynamics", "compare_with_opensim", "rmse", "trial_inverse_dynamics"]
