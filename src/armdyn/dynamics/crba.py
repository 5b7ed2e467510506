"""Composite rigid body algorithm: the joint-space mass matrix B(q) (Featherstone 2008 §6.2).

B is filled whole and symmetric (both triangles), with the armature added on the diagonal
when asked. Composite inertias are kept as (m, h = m·c, Ī about the joint frame origin) and
moved to the parent frame with the parallel-axis rule, so no 6x6 matrix is formed.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn._stack import STACK_JOINTS, stack_rows, work_rows
from armdyn.model.packed import ARMATURE, AXIS, H, IBAR, JTYPE, MASS

from armdyn.kinematics._spatial import cross3, finite_batch, finite_matrix, finite_vector, joint_rp

CRBA_WIDTH = 12
"""Columns of CRBA's work array: joint i's R (0:9, row-major) and p (9:12)."""


@njit(cache=True, inline="always")
def crba_work(packed, q, B, W):  # pragma: no cover - compiled
    """Write into B (n, n) the mass matrix at q (extended packed model, no input checks),
    with W an (n, CRBA_WIDTH) work array (overwritten).

    W[i] holds joint i's R (0:9, row-major) and p (9:12). The composite inertia of links
    i..n-1 about the J_i origin, in J_i, (m, h, Ī) with Ī symmetric (six numbers), is kept in
    scalars on the way back and moved to J_{i-1} once per link.
    """
    n = packed.shape[0] - 1
    for i in range(n):
        joint_rp(packed, i, q[i], W)
    m = 0.0
    h0 = h1 = h2 = 0.0
    I00 = I01 = I02 = I11 = I12 = I22 = 0.0
    for i in range(n - 1, -1, -1):
        m += packed[i, MASS]
        h0 += packed[i, H]
        h1 += packed[i, H + 1]
        h2 += packed[i, H + 2]
        I00 += packed[i, IBAR]
        I01 += packed[i, IBAR + 1]
        I02 += packed[i, IBAR + 2]
        I11 += packed[i, IBAR + 4]
        I12 += packed[i, IBAR + 5]
        I22 += packed[i, IBAR + 8]
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        # F = Ic_i S_i
        if packed[i, JTYPE] == 0.0:
            fl0, fl1, fl2 = cross3(a0, a1, a2, h0, h1, h2)
            fa0 = I00 * a0 + I01 * a1 + I02 * a2
            fa1 = I01 * a0 + I11 * a1 + I12 * a2
            fa2 = I02 * a0 + I12 * a1 + I22 * a2
            B[i, i] = a0 * fa0 + a1 * fa1 + a2 * fa2 + packed[i, ARMATURE]
        else:
            fl0, fl1, fl2 = m * a0, m * a1, m * a2
            fa0, fa1, fa2 = cross3(h0, h1, h2, a0, a1, a2)
            B[i, i] = a0 * fl0 + a1 * fl1 + a2 * fl2 + packed[i, ARMATURE]
        for j in range(i, 0, -1):
            # move F to J_{j-1}: f = R f;  μ = R μ + p × f
            t0 = W[j, 0] * fl0 + W[j, 1] * fl1 + W[j, 2] * fl2
            t1 = W[j, 3] * fl0 + W[j, 4] * fl1 + W[j, 5] * fl2
            t2 = W[j, 6] * fl0 + W[j, 7] * fl1 + W[j, 8] * fl2
            x0, x1, x2 = cross3(W[j, 9], W[j, 10], W[j, 11], t0, t1, t2)
            u0 = W[j, 0] * fa0 + W[j, 1] * fa1 + W[j, 2] * fa2 + x0
            u1 = W[j, 3] * fa0 + W[j, 4] * fa1 + W[j, 5] * fa2 + x1
            u2 = W[j, 6] * fa0 + W[j, 7] * fa1 + W[j, 8] * fa2 + x2
            fl0, fl1, fl2, fa0, fa1, fa2 = t0, t1, t2, u0, u1, u2
            b0, b1, b2 = packed[j - 1, AXIS], packed[j - 1, AXIS + 1], packed[j - 1, AXIS + 2]
            if packed[j - 1, JTYPE] == 0.0:
                val = b0 * fa0 + b1 * fa1 + b2 * fa2
            else:
                val = b0 * fl0 + b1 * fl1 + b2 * fl2
            B[i, j - 1] = val
            B[j - 1, i] = val
        if i > 0:
            # Ic_{i-1} gets X* Ic_i X: h' = R h + m p;
            # Ī' = R Ī Rᵀ + m(|p|² 1 − p pᵀ) + 2 (p·Rh) 1 − (Rh pᵀ + p (Rh)ᵀ)
            R00, R01, R02 = W[i, 0], W[i, 1], W[i, 2]
            R10, R11, R12 = W[i, 3], W[i, 4], W[i, 5]
            R20, R21, R22 = W[i, 6], W[i, 7], W[i, 8]
            p0, p1, p2 = W[i, 9], W[i, 10], W[i, 11]
            r0 = R00 * h0 + R01 * h1 + R02 * h2
            r1 = R10 * h0 + R11 * h1 + R12 * h2
            r2 = R20 * h0 + R21 * h1 + R22 * h2
            # S = R Ī
            s00 = R00 * I00 + R01 * I01 + R02 * I02
            s01 = R00 * I01 + R01 * I11 + R02 * I12
            s02 = R00 * I02 + R01 * I12 + R02 * I22
            s10 = R10 * I00 + R11 * I01 + R12 * I02
            s11 = R10 * I01 + R11 * I11 + R12 * I12
            s12 = R10 * I02 + R11 * I12 + R12 * I22
            s20 = R20 * I00 + R21 * I01 + R22 * I02
            s21 = R20 * I01 + R21 * I11 + R22 * I12
            s22 = R20 * I02 + R21 * I12 + R22 * I22
            diag = m * (p0 * p0 + p1 * p1 + p2 * p2) + 2.0 * (p0 * r0 + p1 * r1 + p2 * r2)
            mp0, mp1, mp2 = m * p0, m * p1, m * p2
            n00 = s00 * R00 + s01 * R01 + s02 * R02 - (mp0 * p0 + 2.0 * r0 * p0) + diag
            n01 = s00 * R10 + s01 * R11 + s02 * R12 - (mp0 * p1 + r0 * p1 + p0 * r1)
            n02 = s00 * R20 + s01 * R21 + s02 * R22 - (mp0 * p2 + r0 * p2 + p0 * r2)
            n11 = s10 * R10 + s11 * R11 + s12 * R12 - (mp1 * p1 + 2.0 * r1 * p1) + diag
            n12 = s10 * R20 + s11 * R21 + s12 * R22 - (mp1 * p2 + r1 * p2 + p1 * r2)
            n22 = s20 * R20 + s21 * R21 + s22 * R22 - (mp2 * p2 + 2.0 * r2 * p2) + diag
            I00, I01, I02, I11, I12, I22 = n00, n01, n02, n11, n12, n22
            h0, h1, h2 = r0 + mp0, r1 + mp1, r2 + mp2


@njit(cache=True)
def crba_core(packed, q, B):  # pragma: no cover - compiled
    """:func:`crba_work` for any number of joints, the work array from
    :func:`armdyn._stack.work_rows` (on the stack while it fits: no allocation)."""
    crba_work(packed, q, B, work_rows(packed.shape[0] - 1, CRBA_WIDTH))


@kernel("void(float64[:, ::1], float64[::1], float64[:, ::1])", nrt=False)
def crba(packed, q, B):  # pragma: no cover - compiled
    """Write into B (n, n) the mass matrix, its work array on the stack; raises ValueError
    on a wrong length, a non-finite value or more than STACK_JOINTS joints."""
    n = packed.shape[0] - 1
    if not (n <= STACK_JOINTS and finite_vector(q, n) and B.shape[0] == n and B.shape[1] == n):
        raise ValueError("crba: bad input")
    crba_work(packed, q, B, stack_rows(n, CRBA_WIDTH))
    if not finite_matrix(B):
        raise ValueError("mass_matrix: result not finite")


@kernel("float64[:, :, ::1](float64[:, ::1], float64[:, ::1])", parallel=True)
def crba_batch(packed, q):  # pragma: no cover - compiled
    """(N, n, n) mass matrices for a batch q (N, n)."""
    n = packed.shape[0] - 1
    if not finite_batch(q, n):
        raise ValueError("crba: bad input")
    B = np.empty((q.shape[0], n, n))
    for b in prange(q.shape[0]):
        crba_core(packed, q[b], B[b])
    return B
