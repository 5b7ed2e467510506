"""Composite rigid body algorithm: the joint-space mass matrix B(q) (Featherstone 2008 §6.2).

B is filled whole and symmetric (both triangles), with the armature added on the diagonal
when asked. Composite inertias are kept as (m, h = m·c, Ī about the joint frame origin) and
moved to the parent frame with the parallel-axis rule, so no 6x6 matrix is formed.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn.kinematics._spatial import cross, finite_batch, finite_vector, joint_transform, mul


@njit(cache=True)
def crba_core(packed, q, B):  # pragma: no cover - compiled
    """Write into B (n, n) the mass matrix at q (extended packed model, no input checks)."""
    n = packed.shape[0] - 1
    R = np.empty((n, 3, 3))
    P = np.empty((n, 3))
    m = np.empty(n)
    h = np.empty((n, 3))
    Ib = np.empty((n, 3, 3))
    for i in range(n):
        row = packed[i]
        joint_transform(row, q[i], R[i], P[i])
        m[i] = row[16]
        for k in range(3):
            h[i, k] = row[17 + k]
            for c in range(3):
                Ib[i, k, c] = row[20 + 3 * k + c]
    hr = np.empty(3)
    RI = np.empty((3, 3))
    fl = np.empty(3)
    fa = np.empty(3)
    t1 = np.empty(3)
    t2 = np.empty(3)
    t3 = np.empty(3)
    for i in range(n - 1, -1, -1):
        row = packed[i]
        a = row[12:15]
        # F = Ic_i S_i
        if row[15] == 0.0:
            cross(a, h[i], fl)            # f_lin = a × h
            for k in range(3):
                fa[k] = Ib[i, k, 0] * a[0] + Ib[i, k, 1] * a[1] + Ib[i, k, 2] * a[2]
        else:
            for k in range(3):
                fl[k] = m[i] * a[k]
            cross(h[i], a, fa)            # f_ang = h × a
        if row[15] == 0.0:
            B[i, i] = a[0] * fa[0] + a[1] * fa[1] + a[2] * fa[2]
        else:
            B[i, i] = a[0] * fl[0] + a[1] * fl[1] + a[2] * fl[2]
        B[i, i] += row[29]
        for j in range(i, 0, -1):
            # move F to the parent: lin = R f_lin; ang = R f_ang + p × lin
            mul(R[j], fl, t1)
            mul(R[j], fa, t2)
            cross(P[j], t1, t3)
            for k in range(3):
                fl[k] = t1[k]
                fa[k] = t2[k] + t3[k]
            aj = packed[j - 1, 12:15]
            if packed[j - 1, 15] == 0.0:
                val = aj[0] * fa[0] + aj[1] * fa[1] + aj[2] * fa[2]
            else:
                val = aj[0] * fl[0] + aj[1] * fl[1] + aj[2] * fl[2]
            B[i, j - 1] = val
            B[j - 1, i] = val
        if i > 0:
            # composite inertia into the parent: Ic_{i-1} += X_i* Ic_i X_i
            Ri = R[i]
            p = P[i]
            mul(Ri, h[i], hr)
            for r in range(3):
                for c in range(3):
                    RI[r, c] = Ri[r, 0] * Ib[i, 0, c] + Ri[r, 1] * Ib[i, 1, c] + Ri[r, 2] * Ib[i, 2, c]
            pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
            ph = p[0] * hr[0] + p[1] * hr[1] + p[2] * hr[2]
            mi = m[i]
            for r in range(3):
                for c in range(3):
                    val = RI[r, 0] * Ri[c, 0] + RI[r, 1] * Ri[c, 1] + RI[r, 2] * Ri[c, 2]
                    val -= mi * p[r] * p[c] + hr[r] * p[c] + p[r] * hr[c]
                    if r == c:
                        val += mi * pp + 2.0 * ph
                    Ib[i - 1, r, c] += val
                h[i - 1, r] += hr[r] + mi * p[r]
            m[i - 1] += mi


@njit("void(float64[:, ::1], float64[::1], float64[:, ::1])", cache=True)
def crba(packed, q, B):  # pragma: no cover - compiled
    """Write into B (n, n) the mass matrix; raises ValueError on a wrong length or a
    non-finite value."""
    n = packed.shape[0] - 1
    if not finite_vector(q, n):
        raise ValueError("crba: bad input")
    crba_core(packed, q, B)


@njit("float64[:, :, ::1](float64[:, ::1], float64[:, ::1])", cache=True)
def crba_batch(packed, q):  # pragma: no cover - compiled
    """(N, n, n) mass matrices for a batch q (N, n)."""
    n = packed.shape[0] - 1
    if not finite_batch(q, n):
        raise ValueError("crba: bad input")
    B = np.empty((q.shape[0], n, n))
    for b in range(q.shape[0]):
        crba_core(packed, q[b], B[b])
    return B
