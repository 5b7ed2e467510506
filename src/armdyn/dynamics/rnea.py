"""Recursive Newton–Euler inverse dynamics (Luh, Walker & Paul 1980; Featherstone 2008 §5.3).

τ = B(q) q̈ + C(q, q̇) q̇ + g(q) [+ armature · q̈], computed in O(n) with body-frame
spatial vectors: a forward pass for link velocities and accelerations (gravity enters as a
base acceleration −g), a backward pass for the link forces.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn._stack import STACK_JOINTS, stack_rows, work_rows
from armdyn.model.packed import ARMATURE, AXIS, GRAVITY, H, IBAR, JTYPE, MASS

from armdyn.kinematics._spatial import (cross3, finite_states3, finite_vector, joint_rp,
                                        motion_to_child)


@njit(cache=True, inline="always")
def force_to_parent(W, i):  # pragma: no cover - compiled
    """Add link i's force W[i, 12:18] = [f; μ] (frame i, about its origin), moved to frame
    i − 1 (f' = R f, μ' = R μ + p × R f, W[i] holding R (0:9) and p (9:12)), to W[i − 1, 12:18]:
    one step of RNEA's backward pass."""
    f0, f1, f2 = W[i, 12], W[i, 13], W[i, 14]
    g0, g1, g2 = W[i, 15], W[i, 16], W[i, 17]
    r0 = W[i, 0] * f0 + W[i, 1] * f1 + W[i, 2] * f2
    r1 = W[i, 3] * f0 + W[i, 4] * f1 + W[i, 5] * f2
    r2 = W[i, 6] * f0 + W[i, 7] * f1 + W[i, 8] * f2
    x0, x1, x2 = cross3(W[i, 9], W[i, 10], W[i, 11], r0, r1, r2)
    W[i - 1, 12] += r0
    W[i - 1, 13] += r1
    W[i - 1, 14] += r2
    W[i - 1, 15] += W[i, 0] * g0 + W[i, 1] * g1 + W[i, 2] * g2 + x0
    W[i - 1, 16] += W[i, 3] * g0 + W[i, 4] * g1 + W[i, 5] * g2 + x1
    W[i - 1, 17] += W[i, 6] * g0 + W[i, 7] * g1 + W[i, 8] * g2 + x2


RNEA_WIDTH = 18
"""Columns of RNEA's work array: joint i's R (0:9), p (9:12) and link force [f; μ] (12:18)."""


@njit(cache=True, inline="always")
def rnea_work(packed, q, qd, qdd, tau, W):  # pragma: no cover - compiled
    """Write into ``tau`` (n,) the joint torques for one state (no input checks), with W an
    (n, RNEA_WIDTH) work array (overwritten).

    Args:
        packed: (n + 1, ROW) extended packed model (armdyn.model.packed.pack_extended): its
            last row holds gravity; the armature column is zero when armature is off.
        q, qd, qdd: (n,) joint positions, velocities, accelerations.
        tau: (n,) output [N·m or N].

    Body-frame quantities are kept in scalars (ω, v, spatial acceleration α, a of the current
    link); W[i] stores joint i's R (0:9), p (9:12) and the link force f = [f; μ] (12:18).
    """
    n = packed.shape[0] - 1
    w0 = w1 = w2 = 0.0
    v0 = v1 = v2 = 0.0
    l0 = l1 = l2 = 0.0          # spatial acceleration, angular
    c0 = -packed[n, GRAVITY]          # spatial acceleration, linear (base: −g)
    c1 = -packed[n, GRAVITY + 1]
    c2 = -packed[n, GRAVITY + 2]
    for i in range(n):
        joint_rp(packed, i, q[i], W)
        # parent velocity and spatial acceleration moved to this frame
        nw0, nw1, nw2, nv0, nv1, nv2 = motion_to_child(W, i, w0, w1, w2, v0, v1, v2)
        nl0, nl1, nl2, nc0, nc1, nc2 = motion_to_child(W, i, l0, l1, l2, c0, c1, c2)
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        qdi = qd[i]
        qddi = qdd[i]
        if packed[i, JTYPE] == 0.0:
            nw0 += a0 * qdi
            nw1 += a1 * qdi
            nw2 += a2 * qdi
            x0, x1, x2 = cross3(nw0, nw1, nw2, a0, a1, a2)
            nl0 += a0 * qddi + x0 * qdi
            nl1 += a1 * qddi + x1 * qdi
            nl2 += a2 * qddi + x2 * qdi
            x0, x1, x2 = cross3(nv0, nv1, nv2, a0, a1, a2)
            nc0 += x0 * qdi
            nc1 += x1 * qdi
            nc2 += x2 * qdi
        else:
            nv0 += a0 * qdi
            nv1 += a1 * qdi
            nv2 += a2 * qdi
            x0, x1, x2 = cross3(nw0, nw1, nw2, a0, a1, a2)
            nc0 += a0 * qddi + x0 * qdi
            nc1 += a1 * qddi + x1 * qdi
            nc2 += a2 * qddi + x2 * qdi
        w0, w1, w2, v0, v1, v2 = nw0, nw1, nw2, nv0, nv1, nv2
        l0, l1, l2, c0, c1, c2 = nl0, nl1, nl2, nc0, nc1, nc2
        m = packed[i, MASS]
        h0, h1, h2 = packed[i, H], packed[i, H + 1], packed[i, H + 2]
        I00, I01, I02 = packed[i, IBAR], packed[i, IBAR + 1], packed[i, IBAR + 2]
        I10, I11, I12 = packed[i, IBAR + 3], packed[i, IBAR + 4], packed[i, IBAR + 5]
        I20, I21, I22 = packed[i, IBAR + 6], packed[i, IBAR + 7], packed[i, IBAR + 8]
        # f = I a + v ×* (I v)
        x0, x1, x2 = cross3(l0, l1, l2, h0, h1, h2)
        fl0 = m * c0 + x0
        fl1 = m * c1 + x1
        fl2 = m * c2 + x2
        x0, x1, x2 = cross3(h0, h1, h2, c0, c1, c2)
        fa0 = x0 + I00 * l0 + I01 * l1 + I02 * l2
        fa1 = x1 + I10 * l0 + I11 * l1 + I12 * l2
        fa2 = x2 + I20 * l0 + I21 * l1 + I22 * l2
        x0, x1, x2 = cross3(w0, w1, w2, h0, h1, h2)
        pl0 = m * v0 + x0
        pl1 = m * v1 + x1
        pl2 = m * v2 + x2
        x0, x1, x2 = cross3(h0, h1, h2, v0, v1, v2)
        pa0 = x0 + I00 * w0 + I01 * w1 + I02 * w2
        pa1 = x1 + I10 * w0 + I11 * w1 + I12 * w2
        pa2 = x2 + I20 * w0 + I21 * w1 + I22 * w2
        x0, x1, x2 = cross3(w0, w1, w2, pl0, pl1, pl2)
        W[i, 12] = fl0 + x0
        W[i, 13] = fl1 + x1
        W[i, 14] = fl2 + x2
        x0, x1, x2 = cross3(w0, w1, w2, pa0, pa1, pa2)
        y0, y1, y2 = cross3(v0, v1, v2, pl0, pl1, pl2)
        W[i, 15] = fa0 + x0 + y0
        W[i, 16] = fa1 + x1 + y1
        W[i, 17] = fa2 + x2 + y2
    for i in range(n - 1, -1, -1):
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        if packed[i, JTYPE] == 0.0:
            tau[i] = a0 * W[i, 15] + a1 * W[i, 16] + a2 * W[i, 17] + packed[i, ARMATURE] * qdd[i]
        else:
            tau[i] = a0 * W[i, 12] + a1 * W[i, 13] + a2 * W[i, 14] + packed[i, ARMATURE] * qdd[i]
        if i > 0:
            force_to_parent(W, i)


@njit(cache=True)
def rnea_core(packed, q, qd, qdd, tau):  # pragma: no cover - compiled
    """:func:`rnea_work` for any number of joints, the work array from
    :func:`armdyn._stack.work_rows` (on the stack while it fits: no allocation)."""
    rnea_work(packed, q, qd, qdd, tau, work_rows(packed.shape[0] - 1, RNEA_WIDTH))


@njit(cache=True, inline="always")
def gravity_work(packed, q, tau, W):  # pragma: no cover - compiled
    """Write into ``tau`` (n,) the gravity torques g(q): :func:`rnea_work` at q̇ = q̈ = 0, with
    the terms that vanish there left out (no input checks; W an (n, RNEA_WIDTH) work array).
    Only the base acceleration −g travels out; link i's force is f = m c, μ = h × c with c
    its linear acceleration."""
    n = packed.shape[0] - 1
    c0 = -packed[n, GRAVITY]
    c1 = -packed[n, GRAVITY + 1]
    c2 = -packed[n, GRAVITY + 2]
    for i in range(n):
        joint_rp(packed, i, q[i], W)
        _, _, _, c0, c1, c2 = motion_to_child(W, i, 0.0, 0.0, 0.0, c0, c1, c2)  # c' = Rᵀ c
        m = packed[i, MASS]
        W[i, 12] = m * c0
        W[i, 13] = m * c1
        W[i, 14] = m * c2
        W[i, 15], W[i, 16], W[i, 17] = cross3(packed[i, H], packed[i, H + 1], packed[i, H + 2],
                                              c0, c1, c2)
    for i in range(n - 1, -1, -1):
        a0, a1, a2 = packed[i, AXIS], packed[i, AXIS + 1], packed[i, AXIS + 2]
        if packed[i, JTYPE] == 0.0:
            tau[i] = a0 * W[i, 15] + a1 * W[i, 16] + a2 * W[i, 17]
        else:
            tau[i] = a0 * W[i, 12] + a1 * W[i, 13] + a2 * W[i, 14]
        if i > 0:
            force_to_parent(W, i)


_SIG1 = "void(float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1])"
_SIG2 = "float64[:, ::1](float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1])"


@njit(cache=True)
def gravity_core(packed, q, tau):  # pragma: no cover - compiled
    """:func:`gravity_work` for any number of joints, the work array from
    :func:`armdyn._stack.work_rows` (on the stack while it fits: no allocation)."""
    gravity_work(packed, q, tau, work_rows(packed.shape[0] - 1, RNEA_WIDTH))


@kernel(_SIG1, nrt=False)
def rnea(packed, q, qd, qdd, tau):  # pragma: no cover - compiled
    """Write into tau (n,) the torques for one state, the work array on the stack; raises
    ValueError on a wrong length, a non-finite value or more than STACK_JOINTS joints."""
    n = packed.shape[0] - 1
    if not (n <= STACK_JOINTS and finite_vector(q, n) and finite_vector(qd, n)
            and finite_vector(qdd, n) and tau.shape[0] == n):
        raise ValueError("rnea: bad input")
    rnea_work(packed, q, qd, qdd, tau, stack_rows(n, RNEA_WIDTH))
    if not finite_vector(tau, n):
        raise ValueError("inverse_dynamics: result not finite")


@kernel("void(float64[:, ::1], float64[::1], float64[::1])", nrt=False)
def gravity(packed, q, tau):  # pragma: no cover - compiled
    """Write into tau (n,) the gravity torques g(q), the work array on the stack; raises
    ValueError on a wrong length, a non-finite value or more than STACK_JOINTS joints."""
    n = packed.shape[0] - 1
    if not (n <= STACK_JOINTS and finite_vector(q, n) and tau.shape[0] == n):
        raise ValueError("gravity: bad input")
    gravity_work(packed, q, tau, stack_rows(n, RNEA_WIDTH))
    if not finite_vector(tau, n):
        raise ValueError("gravity_torques: result not finite")


@kernel(_SIG2, parallel=True)
def rnea_batch(packed, q, qd, qdd):  # pragma: no cover - compiled
    """(N, n) torques for a batch of states (N, n)."""
    n = packed.shape[0] - 1
    N = q.shape[0]
    if not finite_states3(n, q, qd, qdd):
        raise ValueError("rnea: bad input")
    tau = np.empty((N, n))
    for b in prange(N):
        rnea_core(packed, q[b], qd[b], qdd[b], tau[b])
    return tau
