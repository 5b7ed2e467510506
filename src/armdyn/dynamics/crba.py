"""Composite rigid body algorithm: the joint-space mass matrix B(q) (Featherstone 2008 §6.2).

B is filled whole and symmetric (both triangles), with the armature added on the diagonal
when asked. Composite inertias are kept as (m, h = m·c, Ī about the joint frame origin) and
moved to the parent frame with the parallel-axis rule, so no 6x6 matrix is formed.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn.model.packed import ARMATURE, AXIS, INERTIA_WIDTH, JTYPE, MASS

from armdyn.kinematics._spatial import finite_all, cross3, finite_batch, finite_vector, joint_rp


@njit(cache=True)
def crba_core(packed, q, B):  # pragma: no cover - compiled
    """Write into B (n, n) the mass matrix at q (extended packed model, no input checks).

    W[i] holds joint i's R (0:9, row-major) and p (9:12); K[i] the composite inertia of links
    i..n-1 about J_i: m (0), h (1:4), Ī (4:13, row-major).
    """
    n = packed.shape[0] - 1
    WK = np.empty((n, 12 + INERTIA_WIDTH))     # one allocation for both work arrays
    W = WK[:, :12]
    K = WK[:, 12:]
    for i in range(n):
        joint_rp(packed, i, q[i], W)
        for k in range(13):
            K[i, k] = packed[i, MASS + k]   # m, h, Ī (INERTIA_WIDTH columns)
    for i in range(n - 1, -1, -1):
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        m = K[i, 0]
        h0, h1, h2 = K[i, 1], K[i, 2], K[i, 3]
        # F = Ic_i S_i
        if packed[i, JTYPE] == 0.0:
            fl0, fl1, fl2 = cross3(a0, a1, a2, h0, h1, h2)
            fa0 = K[i, 4] * a0 + K[i, 5] * a1 + K[i, 6] * a2
            fa1 = K[i, 7] * a0 + K[i, 8] * a1 + K[i, 9] * a2
            fa2 = K[i, 10] * a0 + K[i, 11] * a1 + K[i, 12] * a2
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
            # Ic_{i-1} += X* Ic_i X: h' = R h + m p;
            # Ī' = R Ī Rᵀ + m(|p|² 1 − p pᵀ) + 2 (p·Rh) 1 − (Rh pᵀ + p (Rh)ᵀ)
            p0, p1, p2 = W[i, 9], W[i, 10], W[i, 11]
            r0 = W[i, 0] * h0 + W[i, 1] * h1 + W[i, 2] * h2
            r1 = W[i, 3] * h0 + W[i, 4] * h1 + W[i, 5] * h2
            r2 = W[i, 6] * h0 + W[i, 7] * h1 + W[i, 8] * h2
            pp = p0 * p0 + p1 * p1 + p2 * p2
            ph = p0 * r0 + p1 * r1 + p2 * r2
            diag = m * pp + 2.0 * ph
            pv = (p0, p1, p2)
            rv = (r0, r1, r2)
            for r in range(3):
                # row r of R Ī
                s0 = W[i, 3 * r] * K[i, 4] + W[i, 3 * r + 1] * K[i, 7] + W[i, 3 * r + 2] * K[i, 10]
                s1 = W[i, 3 * r] * K[i, 5] + W[i, 3 * r + 1] * K[i, 8] + W[i, 3 * r + 2] * K[i, 11]
                s2 = W[i, 3 * r] * K[i, 6] + W[i, 3 * r + 1] * K[i, 9] + W[i, 3 * r + 2] * K[i, 12]
                for c in range(3):
                    val = s0 * W[i, 3 * c] + s1 * W[i, 3 * c + 1] + s2 * W[i, 3 * c + 2]
                    val -= m * pv[r] * pv[c] + rv[r] * pv[c] + pv[r] * rv[c]
                    if r == c:
                        val += diag
                    K[i - 1, 4 + 3 * r + c] += val
            K[i - 1, 1] += r0 + m * p0
            K[i - 1, 2] += r1 + m * p1
            K[i - 1, 3] += r2 + m * p2
            K[i - 1, 0] += m


@kernel("void(float64[:, ::1], float64[::1], float64[:, ::1])")
def crba(packed, q, B):  # pragma: no cover - compiled
    """Write into B (n, n) the mass matrix; raises ValueError on a wrong length or a
    non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and B.shape[0] == n and B.shape[1] == n):
        raise ValueError("crba: bad input")
    crba_core(packed, q, B)
    if not finite_all(B):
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
