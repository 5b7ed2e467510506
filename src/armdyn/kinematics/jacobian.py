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
from armdyn.model.packed import AXIS, END_POS, JTYPE

from armdyn.kinematics._spatial import compose, finite_batch, finite_matrix, finite_vector


@njit(cache=True, inline="always")
def finish_columns(packed, pe0, pe1, pe2, J):  # pragma: no cover - compiled
    """Turn J (6, n) holding p_i (rows 0:3) and z_i (rows 3:6) of every joint (base frame)
    into the Jacobian columns, given the end-frame origin pe."""
    n = J.shape[1]
    for i in range(n):
        z0 = J[3, i]
        z1 = J[4, i]
        z2 = J[5, i]
        if packed[i, JTYPE] == 0.0:
            d0 = pe0 - J[0, i]
            d1 = pe1 - J[1, i]
            d2 = pe2 - J[2, i]
            J[0, i] = z1 * d2 - z2 * d1
            J[1, i] = z2 * d0 - z0 * d2
            J[2, i] = z0 * d1 - z1 * d0
        else:
            J[0, i] = z0
            J[1, i] = z1
            J[2, i] = z2
            J[3, i] = 0.0
            J[4, i] = 0.0
            J[5, i] = 0.0


@njit(cache=True)
def jacobian_core(packed, q, J):  # pragma: no cover - compiled
    """Write into J (6, n) the geometric Jacobian of the end frame (base frame).

    One pass with the running pose in scalars stores p_i and z_i in J's columns, then
    :func:`finish_columns` forms the columns once the end point is known (no temporaries).
    """
    n = packed.shape[0] - 1
    A00 = A11 = A22 = 1.0
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    t0 = t1 = t2 = 0.0
    for i in range(n):
        A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2 = compose(
            A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2, packed, i, q[i])
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        J[0, i] = t0
        J[1, i] = t1
        J[2, i] = t2
        J[3, i] = A00 * a0 + A01 * a1 + A02 * a2
        J[4, i] = A10 * a0 + A11 * a1 + A12 * a2
        J[5, i] = A20 * a0 + A21 * a1 + A22 * a2
    e0, e1, e2 = packed[n, END_POS], packed[n, END_POS + 1], packed[n, END_POS + 2]
    finish_columns(packed, t0 + A00 * e0 + A01 * e1 + A02 * e2,
                   t1 + A10 * e0 + A11 * e1 + A12 * e2,
                   t2 + A20 * e0 + A21 * e1 + A22 * e2, J)


@kernel("void(float64[:, ::1], float64[::1], float64[:, ::1])", nrt=False)
def jacobian(packed, q, J):  # pragma: no cover - compiled
    """Write into J (6, n) the Jacobian; raises ValueError on a wrong length or a non-finite
    value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and J.shape[0] == 6 and J.shape[1] == n):
        raise ValueError("jacobian: bad input")
    jacobian_core(packed, q, J)
    if not finite_matrix(J):
        raise ValueError("jacobian: result not finite")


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
