"""Model-based controllers that drive the envs in their own dynamics.

* :mod:`.linearize`: a gait env's one-step dynamics as a function of its state, and
  its finite-difference linearisation;
* :mod:`.tvlqr`: periodic time-varying LQR around the tracking OCP's cycle
  (:class:`CycleLQR`);
* :mod:`.pendulum_expert`: the pendulum's OCP re-solved from each state
  (:class:`PendulumOCPExpert`).
"""

from .linearize import get_state, linearize, set_state, transition
from .pendulum_expert import PendulumOCPExpert
from .tvlqr import CycleLQR, NominalCycleError, periodic_lqr

__all__ = ["CycleLQR", "NominalCycleError", "PendulumOCPExpert", "get_state", "linearize", "periodic_lqr", "set_state", "transition"]
