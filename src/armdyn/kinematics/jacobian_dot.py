"""Time derivative of the geometric Jacobian.

``jdqd_kernel``: J̇(q, q̇) q̇ computed recursively (thesis §4.2.4, Khalil & Dombre 2004): the
end frame's classical linear and angular acceleration when q̈ = 0 and gravity is off,
expressed in the base frame.

``jacobian_dot_kernel``: the whole matrix J̇(q, q̇) (6, n), column by column:
revolute  [ż_i × (p_e − p_i) + z_i × (ṗ_e − ṗ_i); ż_i],  prismatic [ż_i; 0],  ż_i = ω_i × z_i.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel

from armdyn.kinematics._spatial import (chain_poses, cross, end_offset_of, finite_batch,
                                        finite_vector, joint_transform, mul, mul_t)


@njit(cache=True)
def _world_rates(packed, q, qd, Rw, pw, z, w, pdot):  # pragma: no cover - compiled
    """Joint frame poses, axes z (n,3), angular velocities w (n,3) and origin velocities
    pdot (n,3), all in the base frame."""
    n = Rw.shape[0]
    chain_poses(packed, q, Rw, pw)
    for i in range(n):
        a = packed[i, 12:15]
        for r in range(3):
            z[i, r] = Rw[i, r, 0] * a[0] + Rw[i, r, 1] * a[1] + Rw[i, r, 2] * a[2]
        if i == 0:
            wp0 = 0.0
            wp1 = 0.0
            wp2 = 0.0
            v0 = 0.0
            v1 = 0.0
            v2 = 0.0
            d0 = pw[0, 0]
            d1 = pw[0, 1]
            d2 = pw[0, 2]
        else:
            wp0 = w[i - 1, 0]
            wp1 = w[i - 1, 1]
            wp2 = w[i - 1, 2]
            v0 = pdot[i - 1, 0]
            v1 = pdot[i - 1, 1]
            v2 = pdot[i - 1, 2]
            d0 = pw[i, 0] - pw[i - 1, 0]
            d1 = pw[i, 1] - pw[i - 1, 1]
            d2 = pw[i, 2] - pw[i - 1, 2]
        pdot[i, 0] = v0 + wp1 * d2 - wp2 * d1
        pdot[i, 1] = v1 + wp2 * d0 - wp0 * d2
        pdot[i, 2] = v2 + wp0 * d1 - wp1 * d0
        if packed[i, 15] == 0.0:
            w[i, 0] = wp0 + z[i, 0] * qd[i]
            w[i, 1] = wp1 + z[i, 1] * qd[i]
            w[i, 2] = wp2 + z[i, 2] * qd[i]
        else:
            w[i, 0] = wp0
            w[i, 1] = wp1
            w[i, 2] = wp2
            for r in range(3):
                pdot[i, r] += z[i, r] * qd[i]


@njit(cache=True)
def jacobian_dot_core(packed, q, qd, Jd):  # pragma: no cover - compiled
    """Write into Jd (6, n) the time derivative of the geometric Jacobian (base frame)."""
    n = packed.shape[0] - 1
    end = np.empty((4, 4))
    end_offset_of(packed, end)
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    z = np.empty((n, 3))
    w = np.empty((n, 3))
    pdot = np.empty((n, 3))
    _world_rates(packed, q, qd, Rw, pw, z, w, pdot)
    L = n - 1
    r_e = np.empty(3)
    for r in range(3):
        r_e[r] = Rw[L, r, 0] * end[0, 3] + Rw[L, r, 1] * end[1, 3] + Rw[L, r, 2] * end[2, 3]
    pe = pw[L] + r_e
    pe_dot = np.empty(3)
    pe_dot[0] = pdot[L, 0] + w[L, 1] * r_e[2] - w[L, 2] * r_e[1]
    pe_dot[1] = pdot[L, 1] + w[L, 2] * r_e[0] - w[L, 0] * r_e[2]
    pe_dot[2] = pdot[L, 2] + w[L, 0] * r_e[1] - w[L, 1] * r_e[0]
    for i in range(n):
        zd0 = w[i, 1] * z[i, 2] - w[i, 2] * z[i, 1]
        zd1 = w[i, 2] * z[i, 0] - w[i, 0] * z[i, 2]
        zd2 = w[i, 0] * z[i, 1] - w[i, 1] * z[i, 0]
        if packed[i, 15] == 0.0:
            d0 = pe[0] - pw[i, 0]
            d1 = pe[1] - pw[i, 1]
            d2 = pe[2] - pw[i, 2]
            e0 = pe_dot[0] - pdot[i, 0]
            e1 = pe_dot[1] - pdot[i, 1]
            e2 = pe_dot[2] - pdot[i, 2]
            Jd[0, i] = zd1 * d2 - zd2 * d1 + z[i, 1] * e2 - z[i, 2] * e1
            Jd[1, i] = zd2 * d0 - zd0 * d2 + z[i, 2] * e0 - z[i, 0] * e2
            Jd[2, i] = zd0 * d1 - zd1 * d0 + z[i, 0] * e1 - z[i, 1] * e0
            Jd[3, i] = zd0
            Jd[4, i] = zd1
            Jd[5, i] = zd2
        else:
            Jd[0, i] = zd0
            Jd[1, i] = zd1
            Jd[2, i] = zd2
            Jd[3, i] = 0.0
            Jd[4, i] = 0.0
            Jd[5, i] = 0.0


@njit(cache=True)
def jdqd_core(packed, q, qd, out):  # pragma: no cover - compiled
    """Write into out (6,) J̇ q̇ of the end frame in the base frame, by the Newton–Euler
    forward recursion with q̈ = 0 (body-frame spatial accelerations, converted at the end to
    the classical acceleration a = a_spatial + ω × v)."""
    n = packed.shape[0] - 1
    Rw = np.empty((3, 3))
    R = np.empty((3, 3))
    Rn = np.empty((3, 3))
    p = np.empty(3)
    w = np.zeros(3)
    v = np.zeros(3)
    al = np.zeros(3)
    ac = np.zeros(3)
    nw = np.empty(3)
    nv = np.empty(3)
    nal = np.empty(3)
    nac = np.empty(3)
    t1 = np.empty(3)
    t2 = np.empty(3)
    for i in range(n):
        row = packed[i]
        a = row[12:15]
        joint_transform(row, q[i], R, p)
        cross(w, p, t1)
        for k in range(3):
            t1[k] += v[k]
        mul_t(R, t1, nv)
        mul_t(R, w, nw)
        cross(al, p, t1)
        for k in range(3):
            t1[k] += ac[k]
        mul_t(R, t1, nac)
        mul_t(R, al, nal)
        if row[15] == 0.0:
            for k in range(3):
                nw[k] += a[k] * qd[i]
            cross(nw, a, t1)
            cross(nv, a, t2)
            for k in range(3):
                nal[k] += t1[k] * qd[i]
                nac[k] += t2[k] * qd[i]
        else:
            for k in range(3):
                nv[k] += a[k] * qd[i]
            cross(nw, a, t1)
            for k in range(3):
                nac[k] += t1[k] * qd[i]
        if i == 0:
            for r in range(3):
                for c in range(3):
                    Rn[r, c] = R[r, c]
        else:
            for r in range(3):
                for c in range(3):
                    Rn[r, c] = Rw[r, 0] * R[0, c] + Rw[r, 1] * R[1, c] + Rw[r, 2] * R[2, c]
        for r in range(3):
            for c in range(3):
                Rw[r, c] = Rn[r, c]
        for k in range(3):
            w[k] = nw[k]
            v[k] = nv[k]
            al[k] = nal[k]
            ac[k] = nac[k]
    # move to the end frame origin (same body): r = end offset in J_{n-1}
    r_e = packed[n, 12:15]
    cross(w, r_e, t1)
    for k in range(3):
        v[k] += t1[k]
    cross(al, r_e, t1)
    for k in range(3):
        ac[k] += t1[k]
    cross(w, v, t1)
    for k in range(3):
        ac[k] += t1[k]          # classical linear acceleration, J_{n-1} axes
    mul(Rw, ac, t1)
    mul(Rw, al, t2)
    for k in range(3):
        out[k] = t1[k]
        out[3 + k] = t2[k]


_SIG1 = "void(float64[:, ::1], float64[::1], float64[::1], float64[::1])"


@kernel(_SIG1)
def jdqd(packed, q, qd, out):  # pragma: no cover - compiled
    """Write into out (6,) J̇q̇; raises ValueError on a wrong length or a non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n)):
        raise ValueError("jacobian_dot_qdot: bad input")
    jdqd_core(packed, q, qd, out)


@kernel("float64[:, ::1](float64[:, ::1], float64[:, ::1], float64[:, ::1])", parallel=True)
def jdqd_batch(packed, q, qd):  # pragma: no cover - compiled
    """(N, 6) J̇q̇ for a batch (N, n)."""
    n = packed.shape[0] - 1
    if not (finite_batch(q, n) and qd.shape[0] == q.shape[0] and finite_batch(qd, n)):
        raise ValueError("jacobian_dot_qdot: bad input")
    out = np.empty((q.shape[0], 6))
    for b in prange(q.shape[0]):
        jdqd_core(packed, q[b], qd[b], out[b])
    return out


@kernel("float64[:, ::1](float64[:, ::1], float64[::1], float64[::1])")
def jacobian_dot(packed, q, qd):  # pragma: no cover - compiled
    """(6, n) J̇(q, q̇); raises ValueError on a wrong length or a non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n)):
        raise ValueError("jacobian_dot: bad input")
    Jd = np.empty((6, n))
    jacobian_dot_core(packed, q, qd, Jd)
    return Jd
