"""Everything a task-space controller needs from kinematics, in one pass over the chain:
the end-frame pose, the geometric Jacobian and J̇(q, q̇) q̇, all in the base frame.

J̇q̇ here is summed from the world-frame joint rates (ż_i = ω_i × z_i):
    revolute  i: [ż_i × (p_e − p_i) + z_i × (ṗ_e − ṗ_i); ż_i] q̇_i,   prismatic i: [ż_i; 0] q̇_i,
the same sums as :func:`armdyn.kinematics.jacobian_dot.jdqd_core`.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn.model.packed import AXIS, JTYPE

from armdyn.kinematics._spatial import compose, finite_matrix, finite_states2, finite_vector
from armdyn.kinematics.jacobian import finish_columns
from armdyn.kinematics.jacobian_dot import jdqd_sum, rate_step


@njit(cache=True)
def task_terms_core(packed, q, qd, T, J, jdqd):  # pragma: no cover - compiled
    """Write the end pose T (4,4), Jacobian J (6,n) and J̇q̇ (6,) (no input checks).

    One outward pass with the running pose and rates in scalars; p_i and z_i wait in J's
    columns until the end point is known, and J̇q̇ is summed as in
    :func:`armdyn.kinematics.jacobian_dot.jdqd_core` (no temporaries).
    """
    n = packed.shape[0] - 1
    A00 = A11 = A22 = 1.0
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    t0 = t1 = t2 = 0.0
    w0 = w1 = w2 = 0.0          # ω_i
    v0 = v1 = v2 = 0.0          # ṗ_i
    s10 = s11 = s12 = 0.0       # Σ_rev ż_i q̇_i
    s20 = s21 = s22 = 0.0       # Σ_rev ż_i q̇_i × p_i
    s40 = s41 = s42 = 0.0       # Σ_rev z_i q̇_i × ṗ_i
    l0 = l1 = l2 = 0.0          # Σ_pri ż_i q̇_i
    for i in range(n):
        o0, o1, o2 = t0, t1, t2
        A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2 = compose(
            A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2, packed, i, q[i])
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        z0 = A00 * a0 + A01 * a1 + A02 * a2
        z1 = A10 * a0 + A11 * a1 + A12 * a2
        z2 = A20 * a0 + A21 * a1 + A22 * a2
        J[0, i] = t0
        J[1, i] = t1
        J[2, i] = t2
        J[3, i] = z0
        J[4, i] = z1
        J[5, i] = z2
        qdi = qd[i]
        z0 *= qdi
        z1 *= qdi
        z2 *= qdi
        (w0, w1, w2, v0, v1, v2, s10, s11, s12, s20, s21, s22, s40, s41, s42,
         l0, l1, l2) = rate_step(packed[i, JTYPE] == 0.0, z0, z1, z2, o0, o1, o2, t0, t1, t2,
                                 w0, w1, w2, v0, v1, v2, s10, s11, s12, s20, s21, s22,
                                 s40, s41, s42, l0, l1, l2)
    E = packed[n]
    for r in range(3):
        b0 = A00 if r == 0 else (A10 if r == 1 else A20)
        b1 = A01 if r == 0 else (A11 if r == 1 else A21)
        b2 = A02 if r == 0 else (A12 if r == 1 else A22)
        for c in range(3):
            T[r, c] = b0 * E[3 + c] + b1 * E[6 + c] + b2 * E[9 + c]
        T[3, r] = 0.0
    T[3, 3] = 1.0
    r0 = A00 * E[12] + A01 * E[13] + A02 * E[14]
    r1 = A10 * E[12] + A11 * E[13] + A12 * E[14]
    r2 = A20 * E[12] + A21 * E[13] + A22 * E[14]
    pe0 = t0 + r0
    pe1 = t1 + r1
    pe2 = t2 + r2
    T[0, 3] = pe0
    T[1, 3] = pe1
    T[2, 3] = pe2
    finish_columns(packed, pe0, pe1, pe2, J)
    jdqd[0], jdqd[1], jdqd[2], jdqd[3], jdqd[4], jdqd[5] = jdqd_sum(
        r0, r1, r2, pe0, pe1, pe2, w0, w1, w2, v0, v1, v2, s10, s11, s12,
        s20, s21, s22, s40, s41, s42, l0, l1, l2)


@kernel("void(float64[:, ::1], float64[::1], float64[::1], float64[:, ::1], float64[:, ::1], "
        "float64[::1])", nrt=False)
def task_terms(packed, q, qd, T, J, jdqd):  # pragma: no cover - compiled
    """Checked :func:`task_terms_core`; raises ValueError on a wrong length or a NaN."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n) and T.shape[0] == 4
            and T.shape[1] == 4 and J.shape[0] == 6 and J.shape[1] == n and jdqd.shape[0] == 6):
        raise ValueError("task_terms: bad input")
    task_terms_core(packed, q, qd, T, J, jdqd)
    if not (finite_matrix(T) and finite_matrix(J) and finite_vector(jdqd, 6)):
        raise ValueError("task_terms: result not finite")


@kernel("void(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, :, ::1], "
        "float64[:, :, ::1], float64[:, ::1])", parallel=False)
def task_terms_batch(packed, q, qd, T, J, jdqd):  # pragma: no cover - compiled
    """:func:`task_terms_core` over a batch: q, qd (N, n) -> T (N, 4, 4), J (N, 6, n),
    jdqd (N, 6); raises ValueError on a wrong shape or a NaN."""
    n = packed.shape[0] - 1
    N = q.shape[0]
    if not (finite_states2(n, q, qd)
            and T.shape[0] == N and J.shape[0] == N and jdqd.shape[0] == N):
        raise ValueError("task_terms: bad input")
    for b in prange(N):
        task_terms_core(packed, q[b], qd[b], T[b], J[b], jdqd[b])
