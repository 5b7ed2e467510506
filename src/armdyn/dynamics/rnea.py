"""Recursive Newton–Euler inverse dynamics (Luh, Walker & Paul 1980; Featherstone 2008 §5.3).

τ = B(q) q̈ + C(q, q̇) q̇ + g(q) [+ armature · q̈], computed in O(n) with body-frame
spatial vectors: a forward pass for link velocities and accelerations (gravity enters as a
base acceleration −g), a backward pass for the link forces.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn.kinematics._spatial import (cross, finite_batch, finite_vector, inertia_times,
                                        joint_transform, mul, mul_t)


@njit(cache=True)
def rnea_core(packed, q, qd, qdd, tau):  # pragma: no cover - compiled
    """Write into ``tau`` (n,) the joint torques for one state (no input checks).

    Args:
        packed: (n + 1, 32) extended packed model (armdyn.model.packed.pack_extended): its
            last row holds gravity; the armature column is zero when armature is off.
        q, qd, qdd: (n,) joint positions, velocities, accelerations.
        tau: (n,) output [N·m or N].
    """
    n = packed.shape[0] - 1
    R = np.empty((n, 3, 3))
    V = np.empty((7, n, 3))
    P = V[0]
    w = V[1]
    v = V[2]
    al = V[3]   # spatial acceleration, angular part
    ac = V[4]   # spatial acceleration, linear part
    fl = V[5]
    fa = V[6]
    T = np.zeros((7, 3))
    t1 = T[0]
    t2 = T[1]
    t3 = T[2]
    wp = T[3]
    vp = T[4]
    alp = T[5]
    acp = T[6]
    for k in range(3):
        acp[k] = -packed[n, k]
    for i in range(n):
        row = packed[i]
        joint_transform(row, q[i], R[i], P[i])
        Ri = R[i]
        pi = P[i]
        a = row[12:15]
        # velocity: w = Rᵀ wp (+ a q̇);  v = Rᵀ (vp + wp × p) (+ a q̇)
        mul_t(Ri, wp, t1)
        cross(wp, pi, t2)
        for k in range(3):
            t2[k] += vp[k]
        mul_t(Ri, t2, t3)
        # acceleration: al = Rᵀ alp;  ac = Rᵀ (acp + alp × p)
        mul_t(Ri, alp, al[i])
        cross(alp, pi, t2)
        for k in range(3):
            t2[k] += acp[k]
        mul_t(Ri, t2, ac[i])
        if row[15] == 0.0:
            for k in range(3):
                w[i, k] = t1[k] + a[k] * qd[i]
                v[i, k] = t3[k]
            # + S q̈ + v × S q̇  (S = (0, a)):  ang += a q̈ + w × a q̇;  lin += v × a q̇
            cross(w[i], a, t1)
            cross(v[i], a, t2)
            for k in range(3):
                al[i, k] += a[k] * qdd[i] + t1[k] * qd[i]
                ac[i, k] += t2[k] * qd[i]
        else:
            for k in range(3):
                w[i, k] = t1[k]
                v[i, k] = t3[k] + a[k] * qd[i]
            # S = (a, 0): lin += a q̈ + w × a q̇
            cross(w[i], a, t1)
            for k in range(3):
                ac[i, k] += a[k] * qdd[i] + t1[k] * qd[i]
        # f = I a + v ×* (I v)
        m = row[16]
        h = row[17:20]
        Ib = row[20:29]
        inertia_times(m, h, Ib, ac[i], al[i], fl[i], fa[i])
        inertia_times(m, h, Ib, v[i], w[i], t1, t2)   # momentum (t1 lin, t2 ang)
        cross(w[i], t1, t3)
        for k in range(3):
            fl[i, k] += t3[k]
        cross(w[i], t2, t3)
        for k in range(3):
            fa[i, k] += t3[k]
        cross(v[i], t1, t3)
        for k in range(3):
            fa[i, k] += t3[k]
        for k in range(3):
            wp[k] = w[i, k]
            vp[k] = v[i, k]
            alp[k] = al[i, k]
            acp[k] = ac[i, k]
    for i in range(n - 1, -1, -1):
        row = packed[i]
        a = row[12:15]
        if row[15] == 0.0:
            tau[i] = a[0] * fa[i, 0] + a[1] * fa[i, 1] + a[2] * fa[i, 2]
        else:
            tau[i] = a[0] * fl[i, 0] + a[1] * fl[i, 1] + a[2] * fl[i, 2]
        tau[i] += row[29] * qdd[i]
        if i > 0:
            # f_parent += X* f:  lin = R f_lin;  ang = R f_ang + p × (R f_lin)
            mul(R[i], fl[i], t1)
            mul(R[i], fa[i], t2)
            cross(P[i], t1, t3)
            for k in range(3):
                fl[i - 1, k] += t1[k]
                fa[i - 1, k] += t2[k] + t3[k]


_SIG1 = "void(float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1])"
_SIG2 = "float64[:, ::1](float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1])"


@njit(_SIG1, cache=True)
def rnea(packed, q, qd, qdd, tau):  # pragma: no cover - compiled
    """Write into tau (n,) the torques for one state; raises ValueError on a wrong length or
    a non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n) and finite_vector(qdd, n)
            and tau.shape[0] == n):
        raise ValueError("rnea: bad input")
    rnea_core(packed, q, qd, qdd, tau)


@njit(_SIG2, cache=True)
def rnea_batch(packed, q, qd, qdd):  # pragma: no cover - compiled
    """(N, n) torques for a batch of states (N, n)."""
    n = packed.shape[0] - 1
    N = q.shape[0]
    if not (finite_batch(q, n) and qd.shape[0] == N and qdd.shape[0] == N
            and finite_batch(qd, n) and finite_batch(qdd, n)):
        raise ValueError("rnea: bad input")
    tau = np.empty((N, n))
    for b in range(N):
        rnea_core(packed, q[b], qd[b], qdd[b], tau[b])
    return tau
