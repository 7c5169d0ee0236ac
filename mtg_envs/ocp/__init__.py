"""Optimal control with CasADi + IPOPT: direct collocation and the thesis' problems.

* :mod:`.transcription`: trapezoidal and Hermite-Simpson direct collocation, exact
  Hessians, solver statistics;
* :mod:`.pendulum`: the predictive pendulum problem (Table 1), simulations I-IV;
* :mod:`.tracking`: tracking of subject01's walking with the HAT model (Tables 4-6).
"""

from .pendulum import predict
from .tracking import COST_FUNCTIONS, TrackingData, track
from .transcription import SCHEMES, Problem, Solution, Transcription, solve, transcribe

__all__ = ["predict", "COST_FUNCTIONS", "TrackingData", "track", "SCHEMES", "Problem",
           "Solution", "Transcription", "solve", "transcribe"]
