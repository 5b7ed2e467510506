"""Coriolis matrix C(q, q̇) with C q̇ the velocity-product torques and Ḃ − 2C skew-symmetric.

This is the Christoffel-consistent factorisation (C_ij = Σ_k Γ_ijk q̇_k, Γ the Christoffel
symbols of B), the one Pinocchio's computeCoriolisMatrix returns, computed the same recursive
way. In world-frame spatial coordinates (at the base origin, [linear; angular]), with S_k the
axis of joint k, V_k the velocity of link k, J̇_k = V_k × S_k and Y_i the inertia of link i:

    C_jk = S_jᵀ [ Yc_m J̇_k + Bc_m S_k ],   m = max(j, k),
    Yc_m = Σ_{i≥m} Y_i,   Bc_m = Σ_{i≥m} B_i,   B_i = ½[(V_i ×*) Y_i − Y_i (V_i ×) + (Y_i V_i) ×̄*],

where (f ×̄*) μ = μ ×* f (Featherstone 2008; Echeandia & Wensing 2021). With Y = [[m 1,
−[h]×], [[h]×, Ī]] (h the first moment, Ī the rotational inertia, both about the base origin),
V = [v; ω] and the momentum [p; L] = Y V, B has the closed form

    B = [[0, −[p]×], [0, (v·h) 1 − ½(v hᵀ + h vᵀ) + ½([ω]× Ī − Ī [ω]×) − ½[L]×]],

linear in Y, so the composites Yc, Bc are running sums of (m, h, Ī) and (p, lower-right
block). One inward pass then fills column i above the diagonal (S_jᵀ F_i, F_i = Yc_i J̇_i +
Bc_i S_i) and row i left of it ((Yc_i S_i)·J̇_k + (Bc_iᵀ S_i)·S_k): O(n) 6-vector work per joint
plus O(1) per entry of C.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn._stack import STACK_JOINTS, stack_rows, work_rows
from armdyn.model.packed import AXIS, H, IBAR, JTYPE, MASS

from armdyn.kinematics._spatial import compose, finite_matrix, finite_states2, finite_vector

# columns of the work array (one row per joint)
_S = 0        # S_i, world motion of joint i's axis (6)
_DJ = 6       # J̇_i = V_i × S_i (6)
_V = 12       # V_i (6)
_M = 18       # m_i
_HW = 19      # h_i about the base origin, base axes (3)
_IW = 22      # Ī_i about the base origin, base axes, row-major (9)
CORIOLIS_WIDTH = 31
# row n: the composites Yc = (mc, hc, Ic) and Bc = (pc, BRc) of links i..n-1
_HC = 0       # hc (3)
_IC = 3       # Ic, row-major (9)
_PC = 12      # pc (3)
_BR = 15      # BRc, row-major (9)


@njit(cache=True, inline="always")
def coriolis_work(packed, q, qd, C, W):  # pragma: no cover - compiled
    """Write into C (n, n) the Coriolis matrix at (q, q̇) (extended packed model, no input
    checks), with W an (n + 1, CORIOLIS_WIDTH) work array (overwritten): rows 0..n-1 per
    joint, row n the composites (mc kept in a scalar)."""
    n = packed.shape[0] - 1
    A00 = A11 = A22 = 1.0      # joint i's pose in the base frame, composed on the way out
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    p0 = p1 = p2 = 0.0
    v0 = v1 = v2 = w0 = w1 = w2 = 0.0
    for i in range(n):
        A00, A01, A02, A10, A11, A12, A20, A21, A22, p0, p1, p2 = compose(
            A00, A01, A02, A10, A11, A12, A20, A21, A22, p0, p1, p2, packed, i, q[i])
        R = ((A00, A01, A02), (A10, A11, A12), (A20, A21, A22))
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        z0 = A00 * a0 + A01 * a1 + A02 * a2
        z1 = A10 * a0 + A11 * a1 + A12 * a2
        z2 = A20 * a0 + A21 * a1 + A22 * a2
        if packed[i, JTYPE] == 0.0:
            # a revolute axis through p, as a motion at the base origin: [p × z; z]
            s0, s1, s2 = p1 * z2 - p2 * z1, p2 * z0 - p0 * z2, p0 * z1 - p1 * z0
            s3, s4, s5 = z0, z1, z2
        else:
            s0, s1, s2 = z0, z1, z2
            s3 = s4 = s5 = 0.0
        qdi = qd[i]
        v0 += s0 * qdi
        v1 += s1 * qdi
        v2 += s2 * qdi
        w0 += s3 * qdi
        w1 += s4 * qdi
        w2 += s5 * qdi
        W[i, _S], W[i, _S + 1], W[i, _S + 2] = s0, s1, s2
        W[i, _S + 3], W[i, _S + 4], W[i, _S + 5] = s3, s4, s5
        W[i, _V], W[i, _V + 1], W[i, _V + 2] = v0, v1, v2
        W[i, _V + 3], W[i, _V + 4], W[i, _V + 5] = w0, w1, w2
        # J̇_i = V × S = [ω × s_l + v × s_a; ω × s_a]
        W[i, _DJ] = w1 * s2 - w2 * s1 + v1 * s5 - v2 * s4
        W[i, _DJ + 1] = w2 * s0 - w0 * s2 + v2 * s3 - v0 * s5
        W[i, _DJ + 2] = w0 * s1 - w1 * s0 + v0 * s4 - v1 * s3
        W[i, _DJ + 3] = w1 * s5 - w2 * s4
        W[i, _DJ + 4] = w2 * s3 - w0 * s5
        W[i, _DJ + 5] = w0 * s4 - w1 * s3
        # link inertia about the base origin, base axes
        m = packed[i, MASS]
        hl0, hl1, hl2 = packed[i, H], packed[i, H + 1], packed[i, H + 2]
        h0 = R[0][0] * hl0 + R[0][1] * hl1 + R[0][2] * hl2
        h1 = R[1][0] * hl0 + R[1][1] * hl1 + R[1][2] * hl2
        h2 = R[2][0] * hl0 + R[2][1] * hl1 + R[2][2] * hl2
        pp = p0 * p0 + p1 * p1 + p2 * p2
        ph = p0 * h0 + p1 * h1 + p2 * h2
        pv = (p0, p1, p2)
        hv = (h0, h1, h2)
        for r in range(3):
            t0 = (R[r][0] * packed[i, IBAR] + R[r][1] * packed[i, IBAR + 3]
                  + R[r][2] * packed[i, IBAR + 6])
            t1 = (R[r][0] * packed[i, IBAR + 1] + R[r][1] * packed[i, IBAR + 4]
                  + R[r][2] * packed[i, IBAR + 7])
            t2 = (R[r][0] * packed[i, IBAR + 2] + R[r][1] * packed[i, IBAR + 5]
                  + R[r][2] * packed[i, IBAR + 8])
            for c in range(3):
                val = t0 * R[c][0] + t1 * R[c][1] + t2 * R[c][2]
                val -= m * pv[r] * pv[c] + hv[r] * pv[c] + pv[r] * hv[c]
                if r == c:
                    val += m * pp + 2.0 * ph
                W[i, _IW + 3 * r + c] = val
        W[i, _M] = m
        W[i, _HW] = h0 + m * p0
        W[i, _HW + 1] = h1 + m * p1
        W[i, _HW + 2] = h2 + m * p2
    # inward: composites Yc = (mc, hc, Ic) and Bc = (pc, BRc)
    mc = 0.0
    hc = W[n, _HC:_HC + 3]
    Ic = W[n, _IC:_IC + 9]
    pc = W[n, _PC:_PC + 3]
    BR = W[n, _BR:_BR + 9]
    for k in range(_HC, _BR + 9):
        W[n, k] = 0.0
    for i in range(n - 1, -1, -1):
        m = W[i, _M]
        h0, h1, h2 = W[i, _HW], W[i, _HW + 1], W[i, _HW + 2]
        v0, v1, v2 = W[i, _V], W[i, _V + 1], W[i, _V + 2]
        w0, w1, w2 = W[i, _V + 3], W[i, _V + 4], W[i, _V + 5]
        I00, I01, I02 = W[i, _IW], W[i, _IW + 1], W[i, _IW + 2]
        I10, I11, I12 = W[i, _IW + 3], W[i, _IW + 4], W[i, _IW + 5]
        I20, I21, I22 = W[i, _IW + 6], W[i, _IW + 7], W[i, _IW + 8]
        # momentum p = m v − h × ω, L = h × v + Ī ω
        pl0 = m * v0 - (h1 * w2 - h2 * w1)
        pl1 = m * v1 - (h2 * w0 - h0 * w2)
        pl2 = m * v2 - (h0 * w1 - h1 * w0)
        L0 = h1 * v2 - h2 * v1 + I00 * w0 + I01 * w1 + I02 * w2
        L1 = h2 * v0 - h0 * v2 + I10 * w0 + I11 * w1 + I12 * w2
        L2 = h0 * v1 - h1 * v0 + I20 * w0 + I21 * w1 + I22 * w2
        # ½([ω]× Ī − Ī [ω]×): ([ω]× Ī)_rc = (ω × Ī_:c)_r ;  (Ī [ω]×)_rc = −(ω × Ī_r:)_c
        A00 = w1 * I20 - w2 * I10
        A01 = w1 * I21 - w2 * I11
        A02 = w1 * I22 - w2 * I12
        A10 = w2 * I00 - w0 * I20
        A11 = w2 * I01 - w0 * I21
        A12 = w2 * I02 - w0 * I22
        A20 = w0 * I10 - w1 * I00
        A21 = w0 * I11 - w1 * I01
        A22 = w0 * I12 - w1 * I02
        # Ī symmetric: Ī[ω]× = −([ω]× Ī)ᵀ, so [ω]×Ī − Ī[ω]× = A + Aᵀ
        vh = v0 * h0 + v1 * h1 + v2 * h2
        BR[0] += vh - v0 * h0 + A00
        BR[4] += vh - v1 * h1 + A11
        BR[8] += vh - v2 * h2 + A22
        BR[1] += -0.5 * (v0 * h1 + h0 * v1) + 0.5 * (A01 + A10) + 0.5 * L2
        BR[3] += -0.5 * (v1 * h0 + h1 * v0) + 0.5 * (A10 + A01) - 0.5 * L2
        BR[2] += -0.5 * (v0 * h2 + h0 * v2) + 0.5 * (A02 + A20) - 0.5 * L1
        BR[6] += -0.5 * (v2 * h0 + h2 * v0) + 0.5 * (A20 + A02) + 0.5 * L1
        BR[5] += -0.5 * (v1 * h2 + h1 * v2) + 0.5 * (A12 + A21) + 0.5 * L0
        BR[7] += -0.5 * (v2 * h1 + h2 * v1) + 0.5 * (A21 + A12) - 0.5 * L0
        pc[0] += pl0
        pc[1] += pl1
        pc[2] += pl2
        mc += m
        hc[0] += h0
        hc[1] += h1
        hc[2] += h2
        for k in range(9):
            Ic[k] += W[i, _IW + k]
        s0, s1, s2 = W[i, _S], W[i, _S + 1], W[i, _S + 2]
        s3, s4, s5 = W[i, _S + 3], W[i, _S + 4], W[i, _S + 5]
        d0, d1, d2 = W[i, _DJ], W[i, _DJ + 1], W[i, _DJ + 2]
        d3, d4, d5 = W[i, _DJ + 3], W[i, _DJ + 4], W[i, _DJ + 5]
        # F = Yc J̇_i + Bc S_i
        F0 = mc * d0 - (hc[1] * d5 - hc[2] * d4) - (pc[1] * s5 - pc[2] * s4)
        F1 = mc * d1 - (hc[2] * d3 - hc[0] * d5) - (pc[2] * s3 - pc[0] * s5)
        F2 = mc * d2 - (hc[0] * d4 - hc[1] * d3) - (pc[0] * s4 - pc[1] * s3)
        F3 = (hc[1] * d2 - hc[2] * d1 + Ic[0] * d3 + Ic[1] * d4 + Ic[2] * d5
              + BR[0] * s3 + BR[1] * s4 + BR[2] * s5)
        F4 = (hc[2] * d0 - hc[0] * d2 + Ic[3] * d3 + Ic[4] * d4 + Ic[5] * d5
              + BR[3] * s3 + BR[4] * s4 + BR[5] * s5)
        F5 = (hc[0] * d1 - hc[1] * d0 + Ic[6] * d3 + Ic[7] * d4 + Ic[8] * d5
              + BR[6] * s3 + BR[7] * s4 + BR[8] * s5)
        for j in range(i + 1):
            C[j, i] = (W[j, _S] * F0 + W[j, _S + 1] * F1 + W[j, _S + 2] * F2
                       + W[j, _S + 3] * F3 + W[j, _S + 4] * F4 + W[j, _S + 5] * F5)
        if i == 0:
            break
        # r1 = Yc S_i;  r2 = Bcᵀ S_i = [0; pc × s_l + BRcᵀ s_a]
        r0 = mc * s0 - (hc[1] * s5 - hc[2] * s4)
        r1 = mc * s1 - (hc[2] * s3 - hc[0] * s5)
        r2 = mc * s2 - (hc[0] * s4 - hc[1] * s3)
        r3 = hc[1] * s2 - hc[2] * s1 + Ic[0] * s3 + Ic[1] * s4 + Ic[2] * s5
        r4 = hc[2] * s0 - hc[0] * s2 + Ic[3] * s3 + Ic[4] * s4 + Ic[5] * s5
        r5 = hc[0] * s1 - hc[1] * s0 + Ic[6] * s3 + Ic[7] * s4 + Ic[8] * s5
        u3 = pc[1] * s2 - pc[2] * s1 + BR[0] * s3 + BR[3] * s4 + BR[6] * s5
        u4 = pc[2] * s0 - pc[0] * s2 + BR[1] * s3 + BR[4] * s4 + BR[7] * s5
        u5 = pc[0] * s1 - pc[1] * s0 + BR[2] * s3 + BR[5] * s4 + BR[8] * s5
        for k in range(i):
            C[i, k] = (r0 * W[k, _DJ] + r1 * W[k, _DJ + 1] + r2 * W[k, _DJ + 2]
                       + r3 * W[k, _DJ + 3] + r4 * W[k, _DJ + 4] + r5 * W[k, _DJ + 5]
                       + u3 * W[k, _S + 3] + u4 * W[k, _S + 4] + u5 * W[k, _S + 5])


@njit(cache=True)
def coriolis_core(packed, q, qd, C):  # pragma: no cover - compiled
    """:func:`coriolis_work` for any number of joints, the work array from
    :func:`armdyn._stack.work_rows` (on the stack while it fits: no allocation)."""
    coriolis_work(packed, q, qd, C, work_rows(packed.shape[0], CORIOLIS_WIDTH))


@kernel("void(float64[:, ::1], float64[::1], float64[::1], float64[:, ::1])", nrt=False)
def coriolis(packed, q, qd, C):  # pragma: no cover - compiled
    """Write into C (n, n) the Coriolis matrix, the work array on the stack; raises
    ValueError on a wrong length, a non-finite value or more than STACK_JOINTS joints."""
    n = packed.shape[0] - 1
    if not (n <= STACK_JOINTS and finite_vector(q, n) and finite_vector(qd, n)
            and C.shape[0] == n and C.shape[1] == n):
        raise ValueError("coriolis_matrix: bad input")
    coriolis_work(packed, q, qd, C, stack_rows(n + 1, CORIOLIS_WIDTH))
    if not finite_matrix(C):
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
