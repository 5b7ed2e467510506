"""Time derivative of the geometric Jacobian.

``jdqd``: J̇(q, q̇) q̇, the end frame's classical linear and angular acceleration when q̈ = 0
and gravity is off, expressed in the base frame (thesis §4.2.4, Khalil & Dombre 2004),
summed in one outward pass from the base-frame joint rates (see :func:`jdqd_core`).

``jacobian_dot``: the whole matrix J̇(q, q̇) (6, n), column by column:
revolute  [ż_i × (p_e − p_i) + z_i × (ṗ_e − ṗ_i); ż_i],  prismatic [ż_i; 0],  ż_i = ω_i × z_i.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn.model.packed import AXIS, END_POS, JTYPE

from armdyn.kinematics._spatial import (finite_all, compose, cross3, finite_states2, finite_vector,
                                        store_pose)


@njit(cache=True)
def _world_rates(packed, q, qd, Rw, pw, z, w, pdot):  # pragma: no cover - compiled
    """Joint frame poses, axes z (n,3), angular velocities w (n,3) and origin velocities
    pdot (n,3), all in the base frame (running pose and rates kept in scalars)."""
    n = Rw.shape[0]
    A00 = A11 = A22 = 1.0
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    t0 = t1 = t2 = 0.0
    w0 = w1 = w2 = 0.0
    v0 = v1 = v2 = 0.0
    for i in range(n):
        o0, o1, o2 = t0, t1, t2
        A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2 = compose(
            A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2, packed, i, q[i])
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        z0 = A00 * a0 + A01 * a1 + A02 * a2
        z1 = A10 * a0 + A11 * a1 + A12 * a2
        z2 = A20 * a0 + A21 * a1 + A22 * a2
        x0, x1, x2 = cross3(w0, w1, w2, t0 - o0, t1 - o1, t2 - o2)
        v0 += x0
        v1 += x1
        v2 += x2
        qdi = qd[i]
        if packed[i, JTYPE] == 0.0:
            w0 += z0 * qdi
            w1 += z1 * qdi
            w2 += z2 * qdi
        else:
            v0 += z0 * qdi
            v1 += z1 * qdi
            v2 += z2 * qdi
        store_pose(Rw, pw, i, A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2)
        z[i, 0] = z0
        z[i, 1] = z1
        z[i, 2] = z2
        w[i, 0] = w0
        w[i, 1] = w1
        w[i, 2] = w2
        pdot[i, 0] = v0
        pdot[i, 1] = v1
        pdot[i, 2] = v2


@njit(cache=True)
def jacobian_dot_core(packed, q, qd, Jd):  # pragma: no cover - compiled
    """Write into Jd (6, n) the time derivative of the geometric Jacobian (base frame)."""
    n = packed.shape[0] - 1
    Rw = np.empty((n, 3, 3))
    V = np.empty((4, n, 3))
    pw = V[0]
    z = V[1]
    w = V[2]
    pdot = V[3]
    _world_rates(packed, q, qd, Rw, pw, z, w, pdot)
    L = n - 1
    e0, e1, e2 = packed[n, END_POS], packed[n, END_POS + 1], packed[n, END_POS + 2]
    r0 = Rw[L, 0, 0] * e0 + Rw[L, 0, 1] * e1 + Rw[L, 0, 2] * e2
    r1 = Rw[L, 1, 0] * e0 + Rw[L, 1, 1] * e1 + Rw[L, 1, 2] * e2
    r2 = Rw[L, 2, 0] * e0 + Rw[L, 2, 1] * e1 + Rw[L, 2, 2] * e2
    pe0 = pw[L, 0] + r0
    pe1 = pw[L, 1] + r1
    pe2 = pw[L, 2] + r2
    x0, x1, x2 = cross3(w[L, 0], w[L, 1], w[L, 2], r0, r1, r2)
    ve0 = pdot[L, 0] + x0
    ve1 = pdot[L, 1] + x1
    ve2 = pdot[L, 2] + x2
    for i in range(n):
        zd0, zd1, zd2 = cross3(w[i, 0], w[i, 1], w[i, 2], z[i, 0], z[i, 1], z[i, 2])
        if packed[i, JTYPE] == 0.0:
            x0, x1, x2 = cross3(zd0, zd1, zd2, pe0 - pw[i, 0], pe1 - pw[i, 1], pe2 - pw[i, 2])
            y0, y1, y2 = cross3(z[i, 0], z[i, 1], z[i, 2],
                                ve0 - pdot[i, 0], ve1 - pdot[i, 1], ve2 - pdot[i, 2])
            Jd[0, i] = x0 + y0
            Jd[1, i] = x1 + y1
            Jd[2, i] = x2 + y2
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


@njit(cache=True, inline="always")
def rate_step(revolute, z0, z1, z2, o0, o1, o2, t0, t1, t2, w0, w1, w2, v0, v1, v2,
              s10, s11, s12, s20, s21, s22, s40, s41, s42,
              l0, l1, l2):  # pragma: no cover - compiled
    """One joint of the J̇q̇ sums: from joint i's axis times q̇_i (z, base frame), its origin
    t and the previous origin o, update ω (w), ṗ (v) and the sums S1 = Σ_rev ż q̇,
    S2 = Σ_rev ż q̇ × p, S4 = Σ_rev z q̇ × ṗ, L = Σ_pri ż q̇ (see :func:`jdqd_core`).
    Returns the 18 updated scalars w, v, S1, S2, S4, L."""
    x0, x1, x2 = cross3(w0, w1, w2, t0 - o0, t1 - o1, t2 - o2)
    v0 += x0
    v1 += x1
    v2 += x2
    d0, d1, d2 = cross3(w0, w1, w2, z0, z1, z2)      # ż_i q̇_i (ω_{i−1} × z_i = ω_i × z_i)
    if revolute:
        w0 += z0
        w1 += z1
        w2 += z2
        s10 += d0
        s11 += d1
        s12 += d2
        x0, x1, x2 = cross3(d0, d1, d2, t0, t1, t2)
        s20 += x0
        s21 += x1
        s22 += x2
        x0, x1, x2 = cross3(z0, z1, z2, v0, v1, v2)
        s40 += x0
        s41 += x1
        s42 += x2
    else:
        v0 += z0
        v1 += z1
        v2 += z2
        l0 += d0
        l1 += d1
        l2 += d2
    return (w0, w1, w2, v0, v1, v2, s10, s11, s12, s20, s21, s22, s40, s41, s42, l0, l1, l2)


@njit(cache=True, inline="always")
def jdqd_sum(r0, r1, r2, pe0, pe1, pe2, w0, w1, w2, v0, v1, v2, s10, s11, s12,
             s20, s21, s22, s40, s41, s42, l0, l1, l2):  # pragma: no cover - compiled
    """J̇q̇ (6-tuple) from the sums of :func:`rate_step`, the last joint frame's rates w, v,
    the end offset r (base frame) and the end point pe: S1 × p_e − S2 + ω_e × ṗ_e − S4 + L
    (linear) and S1 (angular)."""
    x0, x1, x2 = cross3(w0, w1, w2, r0, r1, r2)
    ve0 = v0 + x0
    ve1 = v1 + x1
    ve2 = v2 + x2
    x0, x1, x2 = cross3(s10, s11, s12, pe0, pe1, pe2)
    y0, y1, y2 = cross3(w0, w1, w2, ve0, ve1, ve2)
    return (x0 - s20 + y0 - s40 + l0, x1 - s21 + y1 - s41 + l1, x2 - s22 + y2 - s42 + l2,
            s10, s11, s12)


@njit(cache=True)
def jdqd_core(packed, q, qd, out):  # pragma: no cover - compiled
    """Write into out (6,) J̇ q̇ of the end frame in the base frame (no input checks).

    One outward pass in the base frame with everything in scalars. With ż_i = ω_i × z_i,
    J̇q̇ = Σ_rev [ż_i × (p_e − p_i) + z_i × (ṗ_e − ṗ_i)] q̇_i + Σ_pri ż_i q̇_i (linear) and
    Σ_rev ż_i q̇_i (angular); the p_e and ṗ_e terms are factored out of the sums
    (S1 × p_e − S2 + ω_e × ṗ_e − S4), so no per-joint storage is needed. Equals the classical
    acceleration of the end-frame origin for q̈ = 0 without gravity.
    """
    n = packed.shape[0] - 1
    A00 = A11 = A22 = 1.0
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    t0 = t1 = t2 = 0.0
    w0 = w1 = w2 = 0.0          # ω_i (also Σ_rev z_i q̇_i)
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
        qdi = qd[i]
        z0 = (A00 * a0 + A01 * a1 + A02 * a2) * qdi
        z1 = (A10 * a0 + A11 * a1 + A12 * a2) * qdi
        z2 = (A20 * a0 + A21 * a1 + A22 * a2) * qdi
        (w0, w1, w2, v0, v1, v2, s10, s11, s12, s20, s21, s22, s40, s41, s42,
         l0, l1, l2) = rate_step(packed[i, JTYPE] == 0.0, z0, z1, z2, o0, o1, o2, t0, t1, t2,
                                 w0, w1, w2, v0, v1, v2, s10, s11, s12, s20, s21, s22,
                                 s40, s41, s42, l0, l1, l2)
    e0, e1, e2 = packed[n, END_POS], packed[n, END_POS + 1], packed[n, END_POS + 2]
    r0 = A00 * e0 + A01 * e1 + A02 * e2
    r1 = A10 * e0 + A11 * e1 + A12 * e2
    r2 = A20 * e0 + A21 * e1 + A22 * e2
    out[0], out[1], out[2], out[3], out[4], out[5] = jdqd_sum(
        r0, r1, r2, t0 + r0, t1 + r1, t2 + r2, w0, w1, w2, v0, v1, v2, s10, s11, s12,
        s20, s21, s22, s40, s41, s42, l0, l1, l2)


_SIG1 = "void(float64[:, ::1], float64[::1], float64[::1], float64[::1])"


@kernel(_SIG1, nrt=False)
def jdqd(packed, q, qd, out):  # pragma: no cover - compiled
    """Write into out (6,) J̇q̇; raises ValueError on a wrong length or a non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n) and out.shape[0] == 6):
        raise ValueError("jacobian_dot_qdot: bad input")
    jdqd_core(packed, q, qd, out)
    if not finite_vector(out, 6):
        raise ValueError("jacobian_dot_qdot: result not finite")


@kernel("float64[:, ::1](float64[:, ::1], float64[:, ::1], float64[:, ::1])", parallel=True)
def jdqd_batch(packed, q, qd):  # pragma: no cover - compiled
    """(N, 6) J̇q̇ for a batch (N, n)."""
    n = packed.shape[0] - 1
    if not finite_states2(n, q, qd):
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
    if not finite_all(Jd):
        raise ValueError("jacobian_dot: result not finite")
    return Jd
