"""The one copy of the small rotation and least-squares maths that compiled and Python code
share: Euler-angle extraction (one singularity tolerance), Shepperd's quaternion, angle
wrapping and the damped least-squares rule.

Every function here is a numba function: the fused control tick
(:mod:`armdyn.control.fused`) inlines them, and the Python side
(:mod:`armdyn.kinematics.rotations`, :mod:`armdyn.control`, :mod:`armdyn.experiments.metrics`,
the exporters) calls them or, for whole arrays, :func:`wrap_angles`, which applies the same
formula with numpy (bit-identical to :func:`wrap_angle`).

Conventions: rotations are (3, 3) arrays, quaternions (w, x, y, z) with w ≥ 0, Euler sequences
by code (0 ZYZ, 1 XYZ, 2 ZYX; intrinsic), angles in rad.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit
from numpy.typing import ArrayLike, NDArray

import armdyn._jit  # noqa: F401  (the kernel cache locator, before the decorators run)
from armdyn._jit import kernel

EULER_SINGULAR_TOL = 1e-10
"""Below this, sin θ (ZYZ) or cos θ (XYZ, ZYX) counts as zero: the first and third axes line
up and ψ is set to 0, φ carries the whole rotation about the aligned axis."""

EULER_CODES = {"ZYZ": 0, "XYZ": 1, "ZYX": 2}
TWO_PI = 2.0 * math.pi


@njit(cache=True, inline="always")
def wrap_angle(x):  # pragma: no cover - compiled
    """x [rad] wrapped to (−π, π]: x − 2π ⌊(x + π) / 2π⌋, −π taken as π. An angle already in
    range comes back unchanged, bit for bit."""
    y = x - TWO_PI * math.floor((x + math.pi) / TWO_PI)
    if y == -math.pi:
        y = math.pi
    return y


def wrap_angles(a: ArrayLike) -> NDArray[np.float64]:
    """Angles [rad] wrapped to (−π, π], elementwise: :func:`wrap_angle`'s formula in numpy
    (the same IEEE operations, so the results are bit-identical)."""
    x = np.asarray(a, dtype=np.float64)
    y = x - TWO_PI * np.floor((x + math.pi) / TWO_PI)
    return np.where(y == -math.pi, math.pi, y)


@njit(cache=True)
def euler_from_rotation(R, seq, phi):  # pragma: no cover - compiled
    """Write into phi (3,) the Euler angles of the rotation block R[:3, :3] for sequence code
    ``seq``: θ ∈ [0, π] for ZYZ, θ ∈ [−π/2, π/2] for XYZ and ZYX, φ and ψ in (−π, π]; at a
    singularity (:data:`EULER_SINGULAR_TOL`) ψ = 0."""
    if seq == 0:
        st = math.sqrt(R[0, 2] * R[0, 2] + R[1, 2] * R[1, 2])
        phi[1] = math.atan2(st, R[2, 2])
        if st > EULER_SINGULAR_TOL:
            phi[0] = math.atan2(R[1, 2], R[0, 2])
            phi[2] = math.atan2(R[2, 1], -R[2, 0])
        else:   # R = Rz(φ ± ψ) Ry(0 or π): column 1 is (−sin φ, cos φ, 0) with ψ = 0
            phi[0] = math.atan2(-R[0, 1], R[1, 1])
            phi[2] = 0.0
    elif seq == 1:
        ct = math.sqrt(R[0, 0] * R[0, 0] + R[0, 1] * R[0, 1])
        phi[1] = math.atan2(R[0, 2], ct)
        if ct > EULER_SINGULAR_TOL:
            phi[0] = math.atan2(-R[1, 2], R[2, 2])
            phi[2] = math.atan2(-R[0, 1], R[0, 0])
        else:   # R = Rx(φ) Ry(±π/2) with ψ = 0
            phi[0] = math.atan2(R[2, 1], R[1, 1])
            phi[2] = 0.0
    else:
        ct = math.sqrt(R[0, 0] * R[0, 0] + R[1, 0] * R[1, 0])
        phi[1] = math.atan2(-R[2, 0], ct)
        if ct > EULER_SINGULAR_TOL:
            phi[0] = math.atan2(R[1, 0], R[0, 0])
            phi[2] = math.atan2(R[2, 1], R[2, 2])
        else:   # R = Rz(φ) Ry(±π/2) with ψ = 0
            phi[0] = math.atan2(-R[0, 1], R[1, 1])
            phi[2] = 0.0


@kernel("void(float64[:, :, ::1], int64, float64[:, ::1])", nrt=False)
def euler_from_rotations(R, seq, phi):  # pragma: no cover - compiled
    """Write into phi (N, 3) :func:`euler_from_rotation` of each R[k] (N, 3, 3): the same scalar
    arithmetic row by row, so the angles do not depend on where the arrays lie in memory
    (numpy's vectorised arctan2 gives some rows other last bits by alignment, numpy 1.26 on
    AVX-512)."""
    for k in range(R.shape[0]):
        euler_from_rotation(R[k], seq, phi[k])


@njit(cache=True)
def quaternion_from_rotation(M, out):  # pragma: no cover - compiled
    """Write into out (4,) the quaternion (w, x, y, z), w ≥ 0, of the rotation M (3, 3) by
    Shepperd's method (the largest of 1 + tr M and 1 + 2 M_ii − tr M is square-rooted, the
    first in that order on ties), not renormalised: unit to rounding for a rotation."""
    tr = M[0, 0] + M[1, 1] + M[2, 2]
    if tr >= M[0, 0] and tr >= M[1, 1] and tr >= M[2, 2]:
        w = 0.5 * math.sqrt(max(1.0 + tr, 0.0))
        f = 0.25 / w
        x = (M[2, 1] - M[1, 2]) * f
        y = (M[0, 2] - M[2, 0]) * f
        z = (M[1, 0] - M[0, 1]) * f
    elif M[0, 0] >= M[1, 1] and M[0, 0] >= M[2, 2]:
        x = 0.5 * math.sqrt(max(1.0 + 2.0 * M[0, 0] - tr, 0.0))
        f = 0.25 / x
        w = (M[2, 1] - M[1, 2]) * f
        y = (M[0, 1] + M[1, 0]) * f
        z = (M[0, 2] + M[2, 0]) * f
    elif M[1, 1] >= M[2, 2]:
        y = 0.5 * math.sqrt(max(1.0 + 2.0 * M[1, 1] - tr, 0.0))
        f = 0.25 / y
        w = (M[0, 2] - M[2, 0]) * f
        x = (M[0, 1] + M[1, 0]) * f
        z = (M[1, 2] + M[2, 1]) * f
    else:
        z = 0.5 * math.sqrt(max(1.0 + 2.0 * M[2, 2] - tr, 0.0))
        f = 0.25 / z
        w = (M[1, 0] - M[0, 1]) * f
        x = (M[0, 2] + M[2, 0]) * f
        y = (M[1, 2] + M[2, 1]) * f
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    out[0] = w
    out[1] = x
    out[2] = y
    out[3] = z


@njit(cache=True, inline="always")
def dls_damping(sigma_min, epsilon, lambda_max):  # pragma: no cover - compiled
    """λ² of damped least squares: λ_max² (1 − (σ_min/ε)²) for σ_min < ε, else 0."""
    if sigma_min >= epsilon:
        return 0.0
    r = sigma_min / epsilon
    return lambda_max * lambda_max * (1.0 - r * r)
