"""Everything a task-space controller needs from kinematics, in one pass over the chain:
the end-frame pose, the geometric Jacobian and J̇(q, q̇) q̇, all in the base frame.

J̇q̇ here is summed from the world-frame joint rates (ż_i = ω_i × z_i):
    revolute  i: [ż_i × (p_e − p_i) + z_i × (ṗ_e − ṗ_i); ż_i] q̇_i,   prismatic i: [ż_i; 0] q̇_i,
which equals the recursive Newton–Euler result of :mod:`armdyn.kinematics.jacobian_dot`.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from armdyn._jit import kernel

from armdyn.kinematics._spatial import end_offset_of, finite_vector
from armdyn.kinematics.jacobian import _columns
from armdyn.kinematics.jacobian_dot import _world_rates


@njit(cache=True)
def task_terms_core(packed, q, qd, T, J, jdqd):  # pragma: no cover - compiled
    """Write the end pose T (4,4), Jacobian J (6,n) and J̇q̇ (6,) (no input checks)."""
    n = packed.shape[0] - 1
    Rw = np.empty((n, 3, 3))
    W = np.empty((4, n, 3))
    pw = W[0]
    z = W[1]
    w = W[2]
    pdot = W[3]
    _world_rates(packed, q, qd, Rw, pw, z, w, pdot)
    end = np.empty((4, 4))
    end_offset_of(packed, end)
    L = n - 1
    for r in range(3):
        for c in range(3):
            T[r, c] = Rw[L, r, 0] * end[0, c] + Rw[L, r, 1] * end[1, c] + Rw[L, r, 2] * end[2, c]
        T[r, 3] = pw[L, r] + Rw[L, r, 0] * end[0, 3] + Rw[L, r, 1] * end[1, 3] + Rw[L, r, 2] * end[2, 3]
        T[3, r] = 0.0
    T[3, 3] = 1.0
    pe = T[:3, 3]
    _columns(packed, Rw, pw, pe, J)
    # end point velocity
    re0 = pe[0] - pw[L, 0]
    re1 = pe[1] - pw[L, 1]
    re2 = pe[2] - pw[L, 2]
    ve0 = pdot[L, 0] + w[L, 1] * re2 - w[L, 2] * re1
    ve1 = pdot[L, 1] + w[L, 2] * re0 - w[L, 0] * re2
    ve2 = pdot[L, 2] + w[L, 0] * re1 - w[L, 1] * re0
    for k in range(6):
        jdqd[k] = 0.0
    for i in range(n):
        zd0 = (w[i, 1] * z[i, 2] - w[i, 2] * z[i, 1]) * qd[i]
        zd1 = (w[i, 2] * z[i, 0] - w[i, 0] * z[i, 2]) * qd[i]
        zd2 = (w[i, 0] * z[i, 1] - w[i, 1] * z[i, 0]) * qd[i]
        if packed[i, 15] == 0.0:
            d0 = pe[0] - pw[i, 0]
            d1 = pe[1] - pw[i, 1]
            d2 = pe[2] - pw[i, 2]
            e0 = (ve0 - pdot[i, 0]) * qd[i]
            e1 = (ve1 - pdot[i, 1]) * qd[i]
            e2 = (ve2 - pdot[i, 2]) * qd[i]
            jdqd[0] += zd1 * d2 - zd2 * d1 + z[i, 1] * e2 - z[i, 2] * e1
            jdqd[1] += zd2 * d0 - zd0 * d2 + z[i, 2] * e0 - z[i, 0] * e2
            jdqd[2] += zd0 * d1 - zd1 * d0 + z[i, 0] * e1 - z[i, 1] * e0
            jdqd[3] += zd0
            jdqd[4] += zd1
            jdqd[5] += zd2
        else:
            jdqd[0] += zd0
            jdqd[1] += zd1
            jdqd[2] += zd2


@kernel("void(float64[:, ::1], float64[::1], float64[::1], float64[:, ::1], float64[:, ::1], "
      "float64[::1])")
def task_terms(packed, q, qd, T, J, jdqd):  # pragma: no cover - compiled
    """Checked :func:`task_terms_core`; raises ValueError on a wrong length or a NaN."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n)):
        raise ValueError("task_terms: bad input")
    task_terms_core(packed, q, qd, T, J, jdqd)
