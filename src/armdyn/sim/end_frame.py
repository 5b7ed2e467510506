"""End-frame terms and plant accelerations of a whole run's log, each in one serial compiled
pass.

:func:`end_frame_terms` is :func:`armdyn.kinematics.task_terms.task_terms_core` row by row
(the same core, so the same values bit for bit as ``Robot.task_terms`` on the batch), and
:func:`forward_dynamics_rows` is :func:`armdyn.dynamics.aba.aba_core` row by row (as
``Robot.forward_dynamics`` on a batch), on one thread: a log of a few thousand rows costs a few milliseconds, and a serial loop does not
wait on a thread pool when the machine is busy.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from numpy.typing import NDArray

from armdyn.dynamics.aba import ABA_WIDTH, aba_core
from armdyn.kinematics.task_terms import task_terms_core

FloatArray = NDArray[np.float64]

__all__ = ["end_frame_terms", "forward_dynamics_rows"]


@njit(cache=True)
def _terms(packed, Q, QD, T, J, jd):  # pragma: no cover - compiled
    for b in range(Q.shape[0]):
        task_terms_core(packed, Q[b], QD[b], T[b], J[b], jd[b])


def end_frame_terms(packed: FloatArray, Q: FloatArray,
                    QD: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(N, 4, 4) end poses, (N, 6, n) Jacobians and (N, 6) J̇q̇ (base frame) at the rows of
    ``Q``, ``QD`` (N, n), finite float64 states, for the extended packed model ``packed``."""
    N, n = Q.shape
    T = np.empty((N, 4, 4))
    J = np.empty((N, 6, n))
    jd = np.empty((N, 6))
    _terms(packed, np.ascontiguousarray(Q, dtype=np.float64),
           np.ascontiguousarray(QD, dtype=np.float64), T, J, jd)
    return T, J, jd


@njit(cache=True)
def _accelerations(packed, Q, QD, TAU, qdd):  # pragma: no cover - compiled
    ok = True
    W = np.empty((Q.shape[1] + 1, ABA_WIDTH))     # the ABA's work array, once for all rows
    for b in range(Q.shape[0]):
        if not aba_core(packed, Q[b], QD[b], TAU[b], qdd[b], W):
            ok = False
    return ok


def forward_dynamics_rows(packed: FloatArray, Q: FloatArray, QD: FloatArray,
                          TAU: FloatArray) -> FloatArray | None:
    """(N, n) q̈ by the ABA (:func:`armdyn.dynamics.aba.aba_core`, row by row, one thread) at
    the rows of ``Q``, ``QD``, ``TAU`` for the extended packed model ``packed``; None if a row
    is not finite or its mass matrix is singular."""
    arrays = [np.ascontiguousarray(a, dtype=np.float64) for a in (Q, QD, TAU)]
    if not all(np.isfinite(a).all() for a in arrays):
        return None
    qdd = np.empty_like(arrays[0])
    return qdd if _accelerations(packed, *arrays, qdd) else None
