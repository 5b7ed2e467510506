"""Small compiled helpers shared by the kinematics and dynamics kernels.

Conventions: a joint's transform is (R, p) with R the rotation parent <- child and p the
child origin in parent coordinates. Motion vectors are (linear, angular) pairs of 3-vectors
taken at a frame's origin and expressed in that frame (Featherstone's spatial vectors split in
two). The array helpers write into preallocated arrays; :func:`joint_local` and :func:`compose`
return tuples of scalars, so the kinematics kernels keep the running pose in registers.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

import armdyn._jit  # noqa: F401  (registers the cache locator before the decorators run)
from armdyn.model.packed import AXIS, JTYPE, POS, ROT












@njit(cache=True, inline="always")
def store_pose(Rw, pw, i, A00, A01, A02, A10, A11, A12, A20, A21, A22,
               t0, t1, t2):  # pragma: no cover - compiled
    """Write the pose (A row-major, t) into Rw[i] (3, 3) and pw[i] (3,)."""
    Rw[i, 0, 0] = A00
    Rw[i, 0, 1] = A01
    Rw[i, 0, 2] = A02
    Rw[i, 1, 0] = A10
    Rw[i, 1, 1] = A11
    Rw[i, 1, 2] = A12
    Rw[i, 2, 0] = A20
    Rw[i, 2, 1] = A21
    Rw[i, 2, 2] = A22
    pw[i, 0] = t0
    pw[i, 1] = t1
    pw[i, 2] = t2


@njit(cache=True)
def chain_poses(packed, q, Rw, pw):  # pragma: no cover - compiled
    """Poses of every joint frame in the base frame: Rw (n,3,3), pw (n,3).

    The running base-frame pose is kept in scalars; each joint's local transform comes from
    :func:`joint_local` (no temporary arrays).
    """
    n = Rw.shape[0]
    A00 = A11 = A22 = 1.0
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    t0 = t1 = t2 = 0.0
    for i in range(n):
        A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2 = compose(
            A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2, packed, i, q[i])
        store_pose(Rw, pw, i, A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2)


@njit(cache=True, inline="always")
def finite_vector(x, n):  # pragma: no cover - compiled
    """True if x has length n and every entry is finite (x − x is 0 only for finite x)."""
    if x.shape[0] != n:
        return False
    for k in range(n):
        v = x[k]
        if not (v - v == 0.0):
            return False
    return True


@njit(cache=True, inline="always")
def finite_all(x):  # pragma: no cover - compiled
    """True if every entry of the C-contiguous array x is finite."""
    f = x.reshape(x.size)
    for k in range(f.size):
        v = f[k]
        if not (v - v == 0.0):
            return False
    return True


@njit(cache=True, inline="always")
def finite_matrix(x):  # pragma: no cover - compiled
    """True if every entry of the 2-D array x is finite (no early exit: the loop has no
    branch, so it runs faster on the small matrices it checks)."""
    bad = False
    for i in range(x.shape[0]):
        for j in range(x.shape[1]):
            v = x[i, j]
            bad |= not (v - v == 0.0)
    return not bad


@njit(cache=True, inline="always")
def finite_batch(x, n):  # pragma: no cover - compiled
    """True if x has shape (N, n) and every entry is finite."""
    if x.shape[1] != n:
        return False
    for b in range(x.shape[0]):
        for k in range(n):
            v = x[b, k]
            if not (v - v == 0.0):
                return False
    return True




@njit(cache=True, inline="always")
def finite_states2(n, a, b):  # pragma: no cover - compiled
    """True if a and b have shape (N, n) with the same N and every entry is finite."""
    return b.shape[0] == a.shape[0] and finite_batch(a, n) and finite_batch(b, n)


@njit(cache=True, inline="always")
def finite_states3(n, a, b, c):  # pragma: no cover - compiled
    """True if a, b and c have shape (N, n) with the same N and every entry is finite."""
    return c.shape[0] == a.shape[0] and finite_states2(n, a, b) and finite_batch(c, n)


@njit(cache=True, inline="always")
def cross3(a0, a1, a2, b0, b1, b2):  # pragma: no cover - compiled
    """a × b as a tuple."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def joint_rp(packed, i, q, W):  # pragma: no cover - compiled
    """Write R (row-major, W[i, 0:9]) and p (W[i, 9:12]) of joint i at q: J_{i-1} <- J_i
    (:func:`joint_local` stored in a work array, for the kernels that need it again on their
    way back)."""
    (W[i, 0], W[i, 1], W[i, 2], W[i, 3], W[i, 4], W[i, 5], W[i, 6], W[i, 7], W[i, 8],
     W[i, 9], W[i, 10], W[i, 11]) = joint_local(packed, i, q)


@njit(cache=True, inline="always")
def joint_local(packed, i, q):  # pragma: no cover - compiled
    """Joint i's transform J_{i-1} <- J_i at q as a 12-tuple: R row-major (9), then p (3)."""
    ax = packed[i, AXIS]
    ay = packed[i, AXIS + 1]
    az = packed[i, AXIS + 2]
    b00, b01, b02 = packed[i, ROT], packed[i, ROT + 1], packed[i, ROT + 2]
    b10, b11, b12 = packed[i, ROT + 3], packed[i, ROT + 4], packed[i, ROT + 5]
    b20, b21, b22 = packed[i, ROT + 6], packed[i, ROT + 7], packed[i, ROT + 8]
    p0, p1, p2 = packed[i, POS], packed[i, POS + 1], packed[i, POS + 2]
    if packed[i, JTYPE] == 0.0:
        c = math.cos(q)
        s = math.sin(q)
        if ax == 0.0 and ay == 0.0:
            # rotation about ±z: columns c·x + s·y, −s·x + c·y, z
            s = s * az
            return (c * b00 + s * b01, c * b01 - s * b00, b02,
                    c * b10 + s * b11, c * b11 - s * b10, b12,
                    c * b20 + s * b21, c * b21 - s * b20, b22, p0, p1, p2)
        v = 1.0 - c
        m00 = c + ax * ax * v
        m01 = ax * ay * v - az * s
        m02 = ax * az * v + ay * s
        m10 = ay * ax * v + az * s
        m11 = c + ay * ay * v
        m12 = ay * az * v - ax * s
        m20 = az * ax * v - ay * s
        m21 = az * ay * v + ax * s
        m22 = c + az * az * v
        return (b00 * m00 + b01 * m10 + b02 * m20, b00 * m01 + b01 * m11 + b02 * m21,
                b00 * m02 + b01 * m12 + b02 * m22,
                b10 * m00 + b11 * m10 + b12 * m20, b10 * m01 + b11 * m11 + b12 * m21,
                b10 * m02 + b11 * m12 + b12 * m22,
                b20 * m00 + b21 * m10 + b22 * m20, b20 * m01 + b21 * m11 + b22 * m21,
                b20 * m02 + b21 * m12 + b22 * m22, p0, p1, p2)
    return (b00, b01, b02, b10, b11, b12, b20, b21, b22,
            p0 + (b00 * ax + b01 * ay + b02 * az) * q,
            p1 + (b10 * ax + b11 * ay + b12 * az) * q,
            p2 + (b20 * ax + b21 * ay + b22 * az) * q)


@njit(cache=True, inline="always")
def compose(A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2,
            packed, i, q):  # pragma: no cover - compiled
    """The base-frame pose (A, t) of J_{i-1} times joint i's transform at q: the pose of J_i,
    as a 12-tuple (R row-major, then p)."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22, p0, p1, p2 = joint_local(packed, i, q)
    return (A00 * R00 + A01 * R10 + A02 * R20, A00 * R01 + A01 * R11 + A02 * R21,
            A00 * R02 + A01 * R12 + A02 * R22,
            A10 * R00 + A11 * R10 + A12 * R20, A10 * R01 + A11 * R11 + A12 * R21,
            A10 * R02 + A11 * R12 + A12 * R22,
            A20 * R00 + A21 * R10 + A22 * R20, A20 * R01 + A21 * R11 + A22 * R21,
            A20 * R02 + A21 * R12 + A22 * R22,
            t0 + A00 * p0 + A01 * p1 + A02 * p2,
            t1 + A10 * p0 + A11 * p1 + A12 * p2,
            t2 + A20 * p0 + A21 * p1 + A22 * p2)


@njit(cache=True, inline="always")
def motion_to_child(W, i, ang0, ang1, ang2, lin0, lin1, lin2):  # pragma: no cover - compiled
    """A motion vector (angular; linear at the parent frame's origin), parent axes, moved to
    joint frame i's origin and axes, W[i] holding joint i's R (0:9) and p (9:12):
    ang' = Rᵀ ang, lin' = Rᵀ (lin + ang × p). Returns (ang', lin') as a 6-tuple."""
    R00, R01, R02, R10, R11, R12, R20, R21, R22 = (W[i, 0], W[i, 1], W[i, 2], W[i, 3],
                                                  W[i, 4], W[i, 5], W[i, 6], W[i, 7], W[i, 8])
    x0, x1, x2 = cross3(ang0, ang1, ang2, W[i, 9], W[i, 10], W[i, 11])
    x0 += lin0
    x1 += lin1
    x2 += lin2
    return (R00 * ang0 + R10 * ang1 + R20 * ang2,
            R01 * ang0 + R11 * ang1 + R21 * ang2,
            R02 * ang0 + R12 * ang1 + R22 * ang2,
            R00 * x0 + R10 * x1 + R20 * x2,
            R01 * x0 + R11 * x1 + R21 * x2,
            R02 * x0 + R12 * x1 + R22 * x2)
