"""Geometric Jacobian of the end frame's origin in the base frame (thesis eq. 2.19–2.21;
Siciliano et al. 2009 eq. 3.30). Rows [J_P; J_O]: v = J_P q̇, ω = J_O q̇.

Column i: revolute  [z_i × (p_e − p_i); z_i],  prismatic [z_i; 0],
with z_i the joint axis and p_i the joint frame's origin in the base frame.
(Pinocchio calls this frame LOCAL_WORLD_ALIGNED.)
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel

from armdyn.kinematics._spatial import chain_poses, end_offset_of, finite_batch, finite_vector


@njit(cache=True, inline="always")
def _columns(packed, Rw, pw, pe, J):  # pragma: no cover - compiled
    n = Rw.shape[0]
    for i in range(n):
        a = packed[i, 12:15]
        z0 = Rw[i, 0, 0] * a[0] + Rw[i, 0, 1] * a[1] + Rw[i, 0, 2] * a[2]
        z1 = Rw[i, 1, 0] * a[0] + Rw[i, 1, 1] * a[1] + Rw[i, 1, 2] * a[2]
        z2 = Rw[i, 2, 0] * a[0] + Rw[i, 2, 1] * a[1] + Rw[i, 2, 2] * a[2]
        if packed[i, 15] == 0.0:
            d0 = pe[0] - pw[i, 0]
            d1 = pe[1] - pw[i, 1]
            d2 = pe[2] - pw[i, 2]
            J[0, i] = z1 * d2 - z2 * d1
            J[1, i] = z2 * d0 - z0 * d2
            J[2, i] = z0 * d1 - z1 * d0
            J[3, i] = z0
            J[4, i] = z1
            J[5, i] = z2
        else:
            J[0, i] = z0
            J[1, i] = z1
            J[2, i] = z2
            J[3, i] = 0.0
            J[4, i] = 0.0
            J[5, i] = 0.0


@njit(cache=True)
def jacobian_core(packed, q, J):  # pragma: no cover - compiled
    """Write into J (6, n) the geometric Jacobian of the end frame (base frame)."""
    n = packed.shape[0] - 1
    end = np.empty((4, 4))
    end_offset_of(packed, end)
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    chain_poses(packed, q, Rw, pw)
    pe = np.empty(3)
    for r in range(3):
        pe[r] = pw[n - 1, r] + Rw[n - 1, r, 0] * end[0, 3] + Rw[n - 1, r, 1] * end[1, 3] + Rw[n - 1, r, 2] * end[2, 3]
    _columns(packed, Rw, pw, pe, J)


@kernel("void(float64[:, ::1], float64[::1], float64[:, ::1])")
def jacobian(packed, q, J):  # pragma: no cover - compiled
    """Write into J (6, n) the Jacobian; raises ValueError on a wrong length or a non-finite
    value."""
    n = packed.shape[0] - 1
    if not finite_vector(q, n):
        raise ValueError("jacobian: bad input")
    jacobian_core(packed, q, J)


@kernel("float64[:, :, ::1](float64[:, ::1], float64[:, ::1])", parallel=True)
def jacobian_batch(packed, q):  # pragma: no cover - compiled
    """(N, 6, n) Jacobians for q (N, n)."""
    n = packed.shape[0] - 1
    if not finite_batch(q, n):
        raise ValueError("jacobian: bad input")
    J = np.empty((q.shape[0], 6, n))
    for b in prange(q.shape[0]):
        jacobian_core(packed, q[b], J[b])
    return J
