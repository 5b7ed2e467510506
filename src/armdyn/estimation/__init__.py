"""Estimation of inertial parameters: online payload estimation (recursive least squares with
forgetting, with an identifiability check) and offline identification of an arm's base
parameters from an exciting trajectory.

- :mod:`~armdyn.estimation.rls` — recursive least squares in information form.
- :mod:`~armdyn.estimation.payload` — the payload's mass, centre of mass and inertia from the
  wrist F/T sensor or from joint torques through the regressor.
- :mod:`~armdyn.estimation.identify` — ``armdyn identify``: a Fourier-series joint trajectory,
  simulated, then least squares on the base regressor.
"""

from armdyn.estimation.payload import PayloadEstimate, PayloadEstimator
from armdyn.estimation.rls import RecursiveLeastSquares

__all__ = ["PayloadEstimate", "PayloadEstimator", "RecursiveLeastSquares"]
