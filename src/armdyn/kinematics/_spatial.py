"""Small compiled helpers shared by the kinematics and dynamics kernels.

Conventions: a joint's transform is (R, p) with R the rotation parent <- child and p the
child origin in parent coordinates. Motion vectors are (linear, angular) pairs of 3-vectors
taken at a frame's origin and expressed in that frame (Featherstone's spatial vectors split in
two). All functions write into preallocated arrays so the kernels allocate once per call.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def joint_transform(row, q, R, p):  # pragma: no cover - compiled
    """Write into R (3,3) and p (3,) the transform J_{i-1} <- J_i at joint value q."""
    ax, ay, az = row[12], row[13], row[14]
    if row[15] == 0.0:
        # Rodrigues: Rot(axis, q) = I + s K + (1 - c) K²
        c = math.cos(q)
        s = math.sin(q)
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
        for r in range(3):
            a0 = row[3 * r]
            a1 = row[3 * r + 1]
            a2 = row[3 * r + 2]
            R[r, 0] = a0 * m00 + a1 * m10 + a2 * m20
            R[r, 1] = a0 * m01 + a1 * m11 + a2 * m21
            R[r, 2] = a0 * m02 + a1 * m12 + a2 * m22
            p[r] = row[9 + r]
    else:
        for r in range(3):
            a0 = row[3 * r]
            a1 = row[3 * r + 1]
            a2 = row[3 * r + 2]
            R[r, 0] = a0
            R[r, 1] = a1
            R[r, 2] = a2
            p[r] = row[9 + r] + (a0 * ax + a1 * ay + a2 * az) * q


@njit(cache=True, inline="always")
def cross(a, b, out):  # pragma: no cover - compiled
    """out = a × b (out must not alias a or b)."""
    out[0] = a[1] * b[2] - a[2] * b[1]
    out[1] = a[2] * b[0] - a[0] * b[2]
    out[2] = a[0] * b[1] - a[1] * b[0]


@njit(cache=True, inline="always")
def mul_t(R, v, out):  # pragma: no cover - compiled
    """out = Rᵀ v."""
    for k in range(3):
        out[k] = R[0, k] * v[0] + R[1, k] * v[1] + R[2, k] * v[2]


@njit(cache=True, inline="always")
def mul(R, v, out):  # pragma: no cover - compiled
    """out = R v."""
    for k in range(3):
        out[k] = R[k, 0] * v[0] + R[k, 1] * v[1] + R[k, 2] * v[2]


@njit(cache=True, inline="always")
def inertia_times(row_or_m, h, Ibar, a_lin, a_ang, f_lin, f_ang):  # pragma: no cover
    """Spatial inertia (m, h, Ī about the origin) times a motion vector (a_lin, a_ang):
    f_lin = m a_lin + a_ang × h;  f_ang = h × a_lin + Ī a_ang."""
    m = row_or_m
    f_lin[0] = m * a_lin[0] + a_ang[1] * h[2] - a_ang[2] * h[1]
    f_lin[1] = m * a_lin[1] + a_ang[2] * h[0] - a_ang[0] * h[2]
    f_lin[2] = m * a_lin[2] + a_ang[0] * h[1] - a_ang[1] * h[0]
    f_ang[0] = h[1] * a_lin[2] - h[2] * a_lin[1] + Ibar[0] * a_ang[0] + Ibar[1] * a_ang[1] + Ibar[2] * a_ang[2]
    f_ang[1] = h[2] * a_lin[0] - h[0] * a_lin[2] + Ibar[3] * a_ang[0] + Ibar[4] * a_ang[1] + Ibar[5] * a_ang[2]
    f_ang[2] = h[0] * a_lin[1] - h[1] * a_lin[0] + Ibar[6] * a_ang[0] + Ibar[7] * a_ang[1] + Ibar[8] * a_ang[2]


@njit(cache=True)
def chain_poses(packed, q, Rw, pw):  # pragma: no cover - compiled
    """Poses of every joint frame in the base frame: Rw (n,3,3), pw (n,3)."""
    n = Rw.shape[0]
    R = np.empty((3, 3))
    p = np.empty(3)
    for i in range(n):
        joint_transform(packed[i], q[i], R, p)
        if i == 0:
            Rw[0] = R
            pw[0] = p
        else:
            for r in range(3):
                for c in range(3):
                    Rw[i, r, c] = Rw[i - 1, r, 0] * R[0, c] + Rw[i - 1, r, 1] * R[1, c] + Rw[i - 1, r, 2] * R[2, c]
                pw[i, r] = pw[i - 1, r] + Rw[i - 1, r, 0] * p[0] + Rw[i - 1, r, 1] * p[1] + Rw[i - 1, r, 2] * p[2]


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
def end_offset_of(packed, E):  # pragma: no cover - compiled
    """Write into E (4, 4) the end offset J_{n-1} <- end frame from the extended packed row."""
    n = packed.shape[0] - 1
    for r in range(3):
        for c in range(3):
            E[r, c] = packed[n, 3 + 3 * r + c]
        E[r, 3] = packed[n, 12 + r]
        E[3, r] = 0.0
    E[3, 3] = 1.0


@njit(cache=True, inline="always")
def cross3(a0, a1, a2, b0, b1, b2):  # pragma: no cover - compiled
    """a × b as a tuple."""
    return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0


@njit(cache=True, inline="always")
def joint_rp(packed, i, q, W):  # pragma: no cover - compiled
    """Write R (row-major, W[i, 0:9]) and p (W[i, 9:12]) of joint i at q: J_{i-1} <- J_i."""
    ax = packed[i, 12]
    ay = packed[i, 13]
    az = packed[i, 14]
    if packed[i, 15] == 0.0:
        c = math.cos(q)
        s = math.sin(q)
        if ax == 0.0 and ay == 0.0:
            # rotation about ±z (every DH joint): columns c·x + s·y, −s·x + c·y, z
            s = s * az
            for r in range(3):
                x = packed[i, 3 * r]
                y = packed[i, 3 * r + 1]
                W[i, 3 * r] = c * x + s * y
                W[i, 3 * r + 1] = c * y - s * x
                W[i, 3 * r + 2] = packed[i, 3 * r + 2]
                W[i, 9 + r] = packed[i, 9 + r]
        else:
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
            for r in range(3):
                a0 = packed[i, 3 * r]
                a1 = packed[i, 3 * r + 1]
                a2 = packed[i, 3 * r + 2]
                W[i, 3 * r] = a0 * m00 + a1 * m10 + a2 * m20
                W[i, 3 * r + 1] = a0 * m01 + a1 * m11 + a2 * m21
                W[i, 3 * r + 2] = a0 * m02 + a1 * m12 + a2 * m22
                W[i, 9 + r] = packed[i, 9 + r]
    else:
        for r in range(3):
            a0 = packed[i, 3 * r]
            a1 = packed[i, 3 * r + 1]
            a2 = packed[i, 3 * r + 2]
            W[i, 3 * r] = a0
            W[i, 3 * r + 1] = a1
            W[i, 3 * r + 2] = a2
            W[i, 9 + r] = packed[i, 9 + r] + (a0 * ax + a1 * ay + a2 * az) * q
