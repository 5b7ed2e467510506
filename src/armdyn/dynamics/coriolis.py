"""Coriolis matrix C(q, q̇) with C q̇ the velocity-product torques and Ḃ − 2C skew-symmetric.

This is the Christoffel-consistent factorisation (C_ij = Σ_k Γ_ijk q̇_k, Γ the Christoffel
symbols of B), the one Pinocchio's computeCoriolisMatrix returns. In world-frame spatial
coordinates (at the base origin), with S_k the axis of joint k, V_k the velocity of link k
and I_i the inertia of link i:

    C_jk = S_jᵀ [ Ic_m (V_k × S_k) + Dc_m S_k ],   m = max(j, k),
    Ic_m = Σ_{i≥m} I_i,   Dc_m = Σ_{i≥m} ½[(V_i ×*) I_i − I_i (V_i ×) + (I_i V_i) ×̄*],

where (f ×̄*) m = m ×* f. The bracket is the body term I J̇ + B(V) J of Σ J_iᵀ(...)J_i with the
skew choice B(V) = ½[(V×*)I + I(V×)] + ½(IV)×̄* moved to the world frame (Featherstone 2008;
Echeandia & Wensing 2021). Cost O(n²) with 6x6 blocks.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn.model.packed import AXIS, H, IBAR, JTYPE, MASS

from armdyn.kinematics._spatial import finite_all, chain_poses, finite_states2, finite_vector


@njit(cache=True, inline="always")
def _crm(V, M):  # pragma: no cover - compiled
    """M (6,6) = V× for a motion vector V = [v; ω] ([linear; angular] order)."""
    for r in range(6):
        for c in range(6):
            M[r, c] = 0.0
    v0, v1, v2, w0, w1, w2 = V[0], V[1], V[2], V[3], V[4], V[5]
    for o in (0, 3):
        M[o + 0, o + 1] = -w2
        M[o + 0, o + 2] = w1
        M[o + 1, o + 0] = w2
        M[o + 1, o + 2] = -w0
        M[o + 2, o + 0] = -w1
        M[o + 2, o + 1] = w0
    M[0, 4] = -v2
    M[0, 5] = v1
    M[1, 3] = v2
    M[1, 5] = -v0
    M[2, 3] = -v1
    M[2, 4] = v0


@njit(cache=True)
def coriolis_core(packed, q, qd, C):  # pragma: no cover - compiled
    """Write into C (n, n) the Coriolis matrix at (q, q̇) (extended packed model)."""
    n = packed.shape[0] - 1
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    chain_poses(packed, q, Rw, pw)
    S = np.zeros((n, 6))
    V = np.zeros((n, 6))
    Ic = np.zeros((n, 6, 6))
    Dc = np.zeros((n, 6, 6))
    X = np.empty((6, 6))
    Iw = np.empty((6, 6))
    Vk = np.zeros(6)
    z = np.empty(3)
    for i in range(n):
        a = packed[i, AXIS:AXIS + 3]
        for r in range(3):
            z[r] = Rw[i, r, 0] * a[0] + Rw[i, r, 1] * a[1] + Rw[i, r, 2] * a[2]
        p = pw[i]
        if packed[i, JTYPE] == 0.0:
            # revolute axis through p: [p × z ... ] as a motion at the world origin: v = -z × p
            S[i, 0] = p[1] * z[2] - p[2] * z[1]
            S[i, 1] = p[2] * z[0] - p[0] * z[2]
            S[i, 2] = p[0] * z[1] - p[1] * z[0]
            S[i, 3] = z[0]
            S[i, 4] = z[1]
            S[i, 5] = z[2]
        else:
            S[i, 0] = z[0]
            S[i, 1] = z[1]
            S[i, 2] = z[2]
        for k in range(6):
            Vk[k] += S[i, k] * qd[i]
            V[i, k] = Vk[k]
    # world inertias and their D terms, accumulated from the tip
    h = np.empty(3)
    hw = np.empty(3)
    RI = np.empty((3, 3))
    f = np.empty(6)
    D = np.empty((6, 6))
    for i in range(n - 1, -1, -1):
        R = Rw[i]
        p = pw[i]
        m = packed[i, MASS]
        for r in range(3):
            h[r] = R[r, 0] * packed[i, H] + R[r, 1] * packed[i, H + 1] + R[r, 2] * packed[i, H + 2]
        for r in range(3):
            for c in range(3):
                RI[r, c] = (R[r, 0] * packed[i, IBAR + c] + R[r, 1] * packed[i, IBAR + 3 + c]
                            + R[r, 2] * packed[i, IBAR + 6 + c])
        pp = p[0] * p[0] + p[1] * p[1] + p[2] * p[2]
        ph = p[0] * h[0] + p[1] * h[1] + p[2] * h[2]
        for r in range(6):
            for c in range(6):
                Iw[r, c] = 0.0
        for r in range(3):
            for c in range(3):
                val = RI[r, 0] * R[c, 0] + RI[r, 1] * R[c, 1] + RI[r, 2] * R[c, 2]
                val -= m * p[r] * p[c] + h[r] * p[c] + p[r] * h[c]
                if r == c:
                    val += m * pp + 2.0 * ph
                Iw[3 + r, 3 + c] = val
            Iw[r, r] = m
            hw[r] = h[r] + m * p[r]
        # lin/ang coupling: f_lin = m a_lin − hw × a_ang, f_ang = hw × a_lin + Ī a_ang
        Iw[0, 4] = hw[2]
        Iw[0, 5] = -hw[1]
        Iw[1, 3] = -hw[2]
        Iw[1, 5] = hw[0]
        Iw[2, 3] = hw[1]
        Iw[2, 4] = -hw[0]
        for r in range(3):
            for c in range(3):
                Iw[3 + r, c] = Iw[c, 3 + r]
        # f = I V
        for r in range(6):
            acc = 0.0
            for c in range(6):
                acc += Iw[r, c] * V[i, c]
            f[r] = acc
        _crm(V[i], X)
        # D = ½ (V×*) I − ½ I (V×) + ½ K,  V×* = −(V×)ᵀ,  K m = m ×* f
        for r in range(6):
            for c in range(6):
                acc = 0.0
                for k in range(6):
                    acc += X[k, r] * Iw[k, c] + Iw[r, k] * X[k, c]
                D[r, c] = -0.5 * acc
        fl0, fl1, fl2, n0, n1, n2 = f[0], f[1], f[2], f[3], f[4], f[5]
        # K = −[[0, [f_lin]×], [[f_lin]×, [n]×]]
        D[0, 4] += 0.5 * fl2
        D[0, 5] += -0.5 * fl1
        D[1, 3] += -0.5 * fl2
        D[1, 5] += 0.5 * fl0
        D[2, 3] += 0.5 * fl1
        D[2, 4] += -0.5 * fl0
        D[3, 1] += 0.5 * fl2
        D[3, 2] += -0.5 * fl1
        D[4, 0] += -0.5 * fl2
        D[4, 2] += 0.5 * fl0
        D[5, 0] += 0.5 * fl1
        D[5, 1] += -0.5 * fl0
        D[3, 4] += 0.5 * n2
        D[3, 5] += -0.5 * n1
        D[4, 3] += -0.5 * n2
        D[4, 5] += 0.5 * n0
        D[5, 3] += 0.5 * n1
        D[5, 4] += -0.5 * n0
        for r in range(6):
            for c in range(6):
                if i < n - 1:
                    Ic[i, r, c] = Ic[i + 1, r, c] + Iw[r, c]
                    Dc[i, r, c] = Dc[i + 1, r, c] + D[r, c]
                else:
                    Ic[i, r, c] = Iw[r, c]
                    Dc[i, r, c] = D[r, c]
    VxS = np.empty(6)
    x = np.empty(6)
    for k in range(n):
        _crm(V[k], X)
        for r in range(6):
            s = 0.0
            for c in range(6):
                s += X[r, c] * S[k, c]
            VxS[r] = s
        for j in range(n):
            mm = j if j > k else k
            for r in range(6):
                s = 0.0
                for c in range(6):
                    s += Ic[mm, r, c] * VxS[c] + Dc[mm, r, c] * S[k, c]
                x[r] = s
            C[j, k] = (S[j, 0] * x[0] + S[j, 1] * x[1] + S[j, 2] * x[2]
                       + S[j, 3] * x[3] + S[j, 4] * x[4] + S[j, 5] * x[5])


@kernel("void(float64[:, ::1], float64[::1], float64[::1], float64[:, ::1])")
def coriolis(packed, q, qd, C):  # pragma: no cover - compiled
    """Write into C (n, n) the Coriolis matrix; raises ValueError on a wrong length or a
    non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n)):
        raise ValueError("coriolis_matrix: bad input")
    coriolis_core(packed, q, qd, C)
    if not finite_all(C):
        raise ValueError("coriolis_matrix: result not finite")


@kernel("float64[:, :, ::1](float64[:, ::1], float64[:, ::1], float64[:, ::1])", parallel=True)
def coriolis_batch(packed, q, qd):  # pragma: no cover - compiled
    """(N, n, n) Coriolis matrices for a batch (N, n)."""
    n = packed.shape[0] - 1
    if not finite_states2(n, q, qd):
        raise ValueError("coriolis_matrix: bad input")
    C = np.empty((q.shape[0], n, n))
    for b in prange(q.shape[0]):
        coriolis_core(packed, q[b], qd[b], C[b])
    return C
