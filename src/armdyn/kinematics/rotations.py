"""Rotations: elementary rotations, Euler angles, axis-angle, unit quaternions, orientation errors.

Pure numpy. Conventions (see also docs/conventions.md):

- A rotation matrix ``R`` (3, 3) maps coordinates in the rotated frame to the reference (base)
  frame: its columns are the rotated frame's axes expressed in the base frame. Functions taking
  ``R`` check its shape and finiteness, not its orthonormality (that is the caller's job).
- Angles are in [rad]; angular velocities ω in [rad/s] are expressed in the base (fixed) frame.
- Euler angles are *intrinsic* (rotating axes): for a sequence ``"abc"`` and angles
  φ = (φ, θ, ψ), ``R = R_a(φ) R_b(θ) R_c(ψ)``. So ``"ZYZ"`` is Siciliano's ZYZ set,
  ``"XYZ"`` is ``Rx(φ) Ry(θ) Rz(ψ)`` and ``"ZYX"`` is yaw-pitch-roll ``Rz(φ) Ry(θ) Rx(ψ)``
  (scipy calls these ``Rotation.from_euler("ZYZ" / "XYZ" / "ZYX", ...)`` with uppercase letters).
- Quaternions are unit and ordered (w, x, y, z) = (η, ε): ``q = (cos(θ/2), sin(θ/2) k)``.
  ``quaternion_multiply(a, b)`` is the Hamilton product, so that R(a ⊗ b) = R(a) R(b).

References: B. Siciliano, L. Sciavicco, L. Villani, G. Oriolo, *Robotics: Modelling, Planning and
Control*, Springer 2009, §2.4–2.7 (representations), §3.6 (T(φ)), §3.7.3 (orientation error).
Note: the thesis's eq. 2.30 prints T for XYZ angles with a typo (its (3, 3) entry should be
cφ·cθ, not cφ·sθ); here T is derived from the composition of the elementary rotations.
"""

from __future__ import annotations

import math
from typing import Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn import _checks
from armdyn.kinematics import so3 as _so3

FloatArray = NDArray[np.float64]

EulerSequence = Literal["ZYZ", "XYZ", "ZYX"]
SUPPORTED_EULER_SEQUENCES: Final[tuple[str, ...]] = ("ZYZ", "XYZ", "ZYX")

# Below this value of the "gimbal" quantity (|sin θ| for ZYZ, |cos θ| for XYZ/ZYX) Euler angles
# are treated as singular by rotation_to_euler.
_EULER_SINGULAR_EPS: Final[float] = _so3.EULER_SINGULAR_TOL
_SMALL_ANGLE: Final[float] = 1e-6

__all__ = [
    "SUPPORTED_EULER_SEQUENCES",
    "EulerSequence",
    "check_euler_sequence",
    "rot_x",
    "rot_y",
    "rot_z",
    "skew",
    "vee",
    "rotation_about_axis",
    "euler_to_rotation",
    "rotation_to_euler",
    "rotation_to_euler_many",
    "euler_to_rotation_many",
    "euler_rate_matrix",
    "euler_rate_matrix_dot",
    "euler_rate_matrix_many",
    "euler_rate_matrix_dot_many",
    "rotation_to_axis_angle",
    "axis_angle_to_rotation",
    "rotation_log",
    "rotation_exp",
    "rotation_exp_many",
    "rotation_to_quaternion",
    "quaternion_to_rotation",
    "quaternion_multiply",
    "quaternion_conjugate",
    "slerp",
    "orientation_error_axis_angle",
    "orientation_error_quaternion",
    "geodesic_angle",
    "homogeneous",
    "pose_vector",
    "pose_from_vector",
]


# ---------------------------------------------------------------------------------------------
# Elementary rotations, skew
# ---------------------------------------------------------------------------------------------


def rot_x(angle: float) -> FloatArray:
    """(3, 3) rotation by ``angle`` [rad] about the x axis."""
    a = _checks.scalar(angle, "angle")
    c, s = math.cos(a), math.sin(a)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def rot_y(angle: float) -> FloatArray:
    """(3, 3) rotation by ``angle`` [rad] about the y axis."""
    a = _checks.scalar(angle, "angle")
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rot_z(angle: float) -> FloatArray:
    """(3, 3) rotation by ``angle`` [rad] about the z axis."""
    a = _checks.scalar(angle, "angle")
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def skew(v: ArrayLike) -> FloatArray:
    """(3, 3) skew-symmetric matrix S(v) with S(v) w = v × w, for ``v`` (3,)."""
    x, y, z = _checks.vector(v, 3, "v")
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def vee(S: ArrayLike) -> FloatArray:
    """(3,) vector of the skew-symmetric part of ``S`` (3, 3): the inverse of :func:`skew`.

    Returns ((S32 − S23), (S13 − S31), (S21 − S12)) / 2, so vee(skew(v)) = v.
    """
    M = _checks.matrix(S, (3, 3), "S")
    return 0.5 * np.array([M[2, 1] - M[1, 2], M[0, 2] - M[2, 0], M[1, 0] - M[0, 1]])


def _cross(a: FloatArray, b: FloatArray) -> FloatArray:
    """a × b for (3,) arrays (np.cross is ~10x slower on single vectors)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _rodrigues(axis: FloatArray, angle: float) -> FloatArray:
    """Rodrigues' formula for a unit ``axis`` (no checks)."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    v = 1.0 - c
    return np.array(
        [
            [x * x * v + c, x * y * v - z * s, x * z * v + y * s],
            [x * y * v + z * s, y * y * v + c, y * z * v - x * s],
            [x * z * v - y * s, y * z * v + x * s, z * z * v + c],
        ]
    )


def _unit(v: ArrayLike, name: str) -> FloatArray:
    u = _checks.vector(v, 3, name)
    n = float(np.linalg.norm(u))
    if n < 1e-12:
        raise ValueError(f"{name}: must be a non-zero vector, got {u}")
    return u / n


def rotation_about_axis(axis: ArrayLike, angle: float) -> FloatArray:
    """(3, 3) rotation by ``angle`` [rad] about ``axis`` (3,) (Rodrigues, thesis eq. 2.16).

    The axis is normalised first; a zero axis raises ValueError.
    """
    return _rodrigues(_unit(axis, "axis"), _checks.scalar(angle, "angle"))


# ---------------------------------------------------------------------------------------------
# Euler angles
# ---------------------------------------------------------------------------------------------


def check_euler_sequence(seq: str) -> str:
    """``seq`` if it is one of :data:`SUPPORTED_EULER_SEQUENCES` (upper case, intrinsic).

    Lower-case names are refused on purpose: in scipy, ``"zyz"`` means *extrinsic* axes.

    Raises:
        ValueError: an unknown sequence; the message lists the valid ones.
    """
    if not isinstance(seq, str) or seq not in SUPPORTED_EULER_SEQUENCES:
        valid = ", ".join(repr(s) for s in SUPPORTED_EULER_SEQUENCES)
        raise ValueError(
            f"seq: unknown Euler sequence {seq!r}; valid sequences are {valid} (intrinsic, upper case)"
        )
    return seq


_ELEMENTARY = {"X": rot_x, "Y": rot_y, "Z": rot_z}


def euler_to_rotation(phi: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(3, 3) rotation for intrinsic Euler angles ``phi`` = (φ, θ, ψ) [rad] (3,).

    ``R = R_a(φ) R_b(θ) R_c(ψ)`` where a, b, c are the letters of ``seq`` (one of
    :data:`SUPPORTED_EULER_SEQUENCES`).
    """
    s = check_euler_sequence(seq)
    a = _checks.vector(phi, 3, "phi")
    return _ELEMENTARY[s[0]](a[0]) @ _ELEMENTARY[s[1]](a[1]) @ _ELEMENTARY[s[2]](a[2])


def rotation_to_euler(R: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(3,) intrinsic Euler angles (φ, θ, ψ) [rad] of the rotation ``R`` (3, 3).

    Returns the branch with θ in the standard range: θ ∈ [0, π] for ``"ZYZ"`` and
    θ ∈ [−π/2, π/2] for ``"XYZ"`` and ``"ZYX"``; φ and ψ are in (−π, π].

    Singularities: where the first and third axes line up (sin θ = 0 for ZYZ, cos θ = 0 for
    XYZ/ZYX, detected with a tolerance of 1e-10), only a combination of φ and ψ is defined.
    Then ψ is set to 0 and φ carries the whole rotation about the aligned axis; the returned
    angles still reproduce ``R``.
    """
    s = check_euler_sequence(seq)
    M = _checks.matrix(R, (3, 3), "R")
    out = np.empty(3)
    _so3.euler_from_rotation.py_func(M, _so3.EULER_CODES[s], out)   # the shared code, in Python
    return out


def euler_rate_matrix(phi: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(3, 3) T(φ) with ω = T(φ) φ̇, ω the angular velocity [rad/s] in the base frame.

    Columns: T = [e_a, R_a(φ) e_b, R_a(φ) R_b(θ) e_c] (Siciliano et al. 2009, §3.6):

    - ZYZ: [[0, −sφ, cφ sθ], [0, cφ, sφ sθ], [1, 0, cθ]]  (Siciliano eq. 3.64)
    - XYZ: [[1, 0, sθ], [0, cφ, −sφ cθ], [0, sφ, cφ cθ]]  (thesis eq. 2.30, typo corrected)
    - ZYX: [[0, −sφ, cφ cθ], [0, cφ, sφ cθ], [1, 0, −sθ]]

    T is singular where :func:`rotation_to_euler` is (det T = ±sin θ or ±cos θ).
    """
    s = check_euler_sequence(seq)
    f, t, _ = _checks.vector(phi, 3, "phi")
    cf, sf, ct, st = math.cos(f), math.sin(f), math.cos(t), math.sin(t)
    if s == "ZYZ":
        return np.array([[0.0, -sf, cf * st], [0.0, cf, sf * st], [1.0, 0.0, ct]])
    if s == "XYZ":
        return np.array([[1.0, 0.0, st], [0.0, cf, -sf * ct], [0.0, sf, cf * ct]])
    return np.array([[0.0, -sf, cf * ct], [0.0, cf, sf * ct], [1.0, 0.0, -st]])


def euler_rate_matrix_dot(phi: ArrayLike, phid: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(3, 3) Ṫ(φ, φ̇), the time derivative of :func:`euler_rate_matrix`.

    With the columns c1, c2, c3 of T: ċ1 = 0, ċ2 = φ̇ c1 × c2, ċ3 = (φ̇ c1 + θ̇ c2) × c3, so
    that ω̇ = T(φ) φ̈ + Ṫ(φ, φ̇) φ̇. ``phid`` (3,) in [rad/s]; the result in [1/s].
    """
    T = euler_rate_matrix(phi, seq)
    fd, td, _ = _checks.vector(phid, 3, "phid")
    c1, c2, c3 = T[:, 0], T[:, 1], T[:, 2]
    Td = np.zeros((3, 3))
    Td[:, 1] = fd * _cross(c1, c2)
    Td[:, 2] = _cross(fd * c1 + td * c2, c3)
    return Td


def _batch(value: ArrayLike, tail: tuple[int, ...], name: str) -> FloatArray:
    """``value`` as a finite float64 array of shape (N, *tail), else ValueError naming ``name``."""
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected an array of shape (N, {', '.join(map(str, tail))})") from exc
    if arr.ndim != 1 + len(tail) or arr.shape[1:] != tail:
        shape = ", ".join(map(str, tail))
        raise ValueError(f"{name}: expected shape (N, {shape}), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def _elementary_many(axis: str, angle: FloatArray) -> FloatArray:
    """(N, 3, 3) elementary rotations about ``axis`` ("X", "Y" or "Z") by ``angle`` (N,) [rad]."""
    c, s = np.cos(angle), np.sin(angle)
    out = np.zeros((angle.shape[0], 3, 3))
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    k = 3 - i - j
    out[:, k, k] = 1.0
    out[:, i, i] = c
    out[:, j, j] = c
    out[:, i, j] = -s
    out[:, j, i] = s
    return out


def euler_to_rotation_many(phi: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(N, 3, 3) rotations for N sets of intrinsic Euler angles ``phi`` (N, 3) [rad].

    Row k equals :func:`euler_to_rotation` of ``phi[k]``.
    """
    s = check_euler_sequence(seq)
    a = _batch(phi, (3,), "phi")
    return _elementary_many(s[0], a[:, 0]) @ _elementary_many(s[1], a[:, 1]) @ _elementary_many(s[2], a[:, 2])


def rotation_to_euler_many(R: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(N, 3) intrinsic Euler angles (φ, θ, ψ) [rad] of N rotations ``R`` (N, 3, 3).

    Row k is :func:`rotation_to_euler` of ``R[k]``, bit for bit: the same standard branch and
    singularity convention (ψ = 0 where the gimbal quantity is ≤ 1e-10), the same scalar code
    compiled (:func:`armdyn.kinematics.so3.euler_from_rotations`), so the result does not
    depend on where ``R`` lies in memory as numpy's vectorised arctan2 can.
    """
    s = check_euler_sequence(seq)
    M = _batch(R, (3, 3), "R")
    out = np.empty((M.shape[0], 3))
    _so3.euler_from_rotations(M, _so3.EULER_CODES[s], out)
    return out


def euler_rate_matrix_many(phi: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(N, 3, 3) T(φ_k) for Euler angles ``phi`` (N, 3) [rad]; row k equals
    :func:`euler_rate_matrix` of ``phi[k]``."""
    s = check_euler_sequence(seq)
    a = _batch(phi, (3,), "phi")
    f, t = a[:, 0], a[:, 1]
    cf, sf, ct, st = np.cos(f), np.sin(f), np.cos(t), np.sin(t)
    T = np.zeros((a.shape[0], 3, 3))
    if s == "ZYZ":
        T[:, 0, 1], T[:, 0, 2] = -sf, cf * st
        T[:, 1, 1], T[:, 1, 2] = cf, sf * st
        T[:, 2, 0], T[:, 2, 2] = 1.0, ct
    elif s == "XYZ":
        T[:, 0, 0], T[:, 0, 2] = 1.0, st
        T[:, 1, 1], T[:, 1, 2] = cf, -sf * ct
        T[:, 2, 1], T[:, 2, 2] = sf, cf * ct
    else:  # ZYX
        T[:, 0, 1], T[:, 0, 2] = -sf, cf * ct
        T[:, 1, 1], T[:, 1, 2] = cf, sf * ct
        T[:, 2, 0], T[:, 2, 2] = 1.0, -st
    return T


def _cross_many(a: FloatArray, b: FloatArray) -> FloatArray:
    """(N, 3) row-wise a × b, with the same arithmetic as :func:`_cross`."""
    return np.stack(
        [a[:, 1] * b[:, 2] - a[:, 2] * b[:, 1], a[:, 2] * b[:, 0] - a[:, 0] * b[:, 2],
         a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0]], axis=1)


def euler_rate_matrix_dot_many(phi: ArrayLike, phid: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(N, 3, 3) Ṫ(φ_k, φ̇_k) [1/s] for ``phi`` (N, 3) [rad] and ``phid`` (N, 3) [rad/s]; row k
    equals :func:`euler_rate_matrix_dot` of ``phi[k]``, ``phid[k]``."""
    T = euler_rate_matrix_many(phi, seq)
    rates = _batch(phid, (3,), "phid")
    if rates.shape[0] != T.shape[0]:
        raise ValueError(
            f"phi, phid: expected the same number of rows, got {T.shape[0]} and {rates.shape[0]}"
        )
    fd, td = rates[:, 0:1], rates[:, 1:2]
    c1, c2, c3 = T[:, :, 0], T[:, :, 1], T[:, :, 2]
    Td = np.zeros_like(T)
    Td[:, :, 1] = fd * _cross_many(c1, c2)
    Td[:, :, 2] = _cross_many(fd * c1 + td * c2, c3)
    return Td


# ---------------------------------------------------------------------------------------------
# Unit quaternions (w, x, y, z)
# ---------------------------------------------------------------------------------------------


def _quaternion_of(M: FloatArray) -> FloatArray:
    """Shepperd's method (:func:`armdyn.kinematics.so3.quaternion_from_rotation`) on a checked
    (3, 3) matrix, renormalised; a unit quaternion with w ≥ 0."""
    q = np.empty(4)
    _so3.quaternion_from_rotation.py_func(M, q)
    return q / np.linalg.norm(q)


def rotation_to_quaternion(R: ArrayLike) -> FloatArray:
    """(4,) unit quaternion (w, x, y, z) of the rotation ``R`` (3, 3), with w ≥ 0.

    Shepperd's method: the largest of 1 + tr R and 1 + 2 R_ii − tr R is square-rooted, so the
    result is accurate for every angle (including near 0 and π). At exactly π (w = 0) the sign
    of the vector part is whatever the method returns; both signs are the same rotation.
    """
    return _quaternion_of(_checks.matrix(R, (3, 3), "R"))


def _unit_quaternion(q: ArrayLike, name: str) -> FloatArray:
    v = _checks.vector(q, 4, name)
    n = float(np.linalg.norm(v))
    if n < 1e-12:
        raise ValueError(f"{name}: a zero quaternion is not a rotation")
    return v / n


def quaternion_to_rotation(q: ArrayLike) -> FloatArray:
    """(3, 3) rotation of the quaternion ``q`` (4,) = (w, x, y, z); ``q`` is normalised first."""
    w, x, y, z = _unit_quaternion(q, "q")
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_multiply(q1: ArrayLike, q2: ArrayLike) -> FloatArray:
    """(4,) Hamilton product q1 ⊗ q2 of (w, x, y, z) quaternions; R(q1 ⊗ q2) = R(q1) R(q2)."""
    w1, x1, y1, z1 = _checks.vector(q1, 4, "q1")
    w2, x2, y2, z2 = _checks.vector(q2, 4, "q2")
    return np.array(
        [
            w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
            w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
            w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
        ]
    )


def quaternion_conjugate(q: ArrayLike) -> FloatArray:
    """(4,) conjugate (w, −x, −y, −z): the inverse rotation for a unit quaternion."""
    v = _checks.vector(q, 4, "q")
    return np.array([v[0], -v[1], -v[2], -v[3]])


def slerp(q0: ArrayLike, q1: ArrayLike, s: float) -> FloatArray:
    """(4,) spherical linear interpolation between unit quaternions ``q0`` and ``q1`` (4,).

    ``s`` ∈ [0, 1] (values outside extrapolate along the same great circle); s = 0 gives q0,
    s = 1 gives q1 or −q1 (the same rotation). The shorter of the two arcs is taken (q1 is
    negated if q0·q1 < 0), and the rotation angle grows at a constant rate in s. Both inputs
    are normalised first.
    """
    a = _unit_quaternion(q0, "q0")
    b = _unit_quaternion(q1, "q1")
    u = _checks.scalar(s, "s")
    if float(a @ b) < 0.0:
        b = -b
    # half the rotation angle between them, accurate also for nearby quaternions
    half = 2.0 * math.atan2(float(np.linalg.norm(b - a)), float(np.linalg.norm(b + a)))
    if half < 1e-12:  # (nearly) the same rotation: linear interpolation is exact to rounding
        q = a + u * (b - a)
    else:
        sh = math.sin(half)
        q = (math.sin((1.0 - u) * half) / sh) * a + (math.sin(u * half) / sh) * b
    return q / np.linalg.norm(q)


# ---------------------------------------------------------------------------------------------
# Axis-angle, exponential and logarithm
# ---------------------------------------------------------------------------------------------


def rotation_to_axis_angle(R: ArrayLike) -> tuple[FloatArray, float]:
    """Axis (3,) (unit) and angle [rad] in [0, π] of the rotation ``R`` (3, 3).

    Computed through the unit quaternion (Shepperd's method), so it is accurate near 0 and
    near π. For the identity (angle below ~1e-12) the axis is undefined and (1, 0, 0) is
    returned. At exactly π, axis and −axis describe the same rotation.
    """
    q = rotation_to_quaternion(R)
    n = float(np.linalg.norm(q[1:]))
    angle = 2.0 * math.atan2(n, q[0])
    if n < 1e-12:
        return np.array([1.0, 0.0, 0.0]), 0.0
    return q[1:] / n, angle


def axis_angle_to_rotation(axis: ArrayLike, angle: float) -> FloatArray:
    """(3, 3) rotation by ``angle`` [rad] about ``axis`` (3,); same as :func:`rotation_about_axis`."""
    return rotation_about_axis(axis, angle)


def rotation_log(R: ArrayLike) -> FloatArray:
    """(3,) rotation vector θ k of ``R`` (3, 3), with ‖θ k‖ = θ ∈ ``[0, π]`` [rad].

    Inverse of :func:`rotation_exp` on that range; accurate near 0 and π.
    """
    q = rotation_to_quaternion(R)
    n = float(np.linalg.norm(q[1:]))
    if n < _SMALL_ANGLE:  # θ = 2 atan2(n, w) ≈ 2 n / w: factor (θ / n) by its series
        w = q[0]
        factor = 2.0 / w * (1.0 - (n * n) / (3.0 * w * w))
    else:
        factor = 2.0 * math.atan2(n, q[0]) / n
    return factor * q[1:]


def rotation_exp(w: ArrayLike) -> FloatArray:
    """(3, 3) rotation exp(S(w)) of the rotation vector ``w`` (3,) [rad] (Rodrigues)."""
    v = _checks.vector(w, 3, "w")
    theta = float(np.linalg.norm(v))
    S = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    if theta < _SMALL_ANGLE:
        a = 1.0 - theta * theta / 6.0
        b = 0.5 - theta * theta / 24.0
    else:
        a = math.sin(theta) / theta
        b = (1.0 - math.cos(theta)) / (theta * theta)
    return np.eye(3) + a * S + b * (S @ S)


def rotation_exp_many(w: ArrayLike) -> FloatArray:
    """(N, 3, 3) rotations exp(S(w_k)) of N rotation vectors ``w`` (N, 3) [rad] (Rodrigues).

    Row k equals :func:`rotation_exp` of ``w[k]`` (same small-angle series below 1e-6 rad).
    """
    v = _batch(w, (3,), "w")
    theta = np.sqrt(np.einsum("ij,ij->i", v, v))
    S = np.zeros((v.shape[0], 3, 3))
    S[:, 0, 1], S[:, 0, 2] = -v[:, 2], v[:, 1]
    S[:, 1, 0], S[:, 1, 2] = v[:, 2], -v[:, 0]
    S[:, 2, 0], S[:, 2, 1] = -v[:, 1], v[:, 0]
    small = theta < _SMALL_ANGLE
    th2 = theta * theta
    safe = np.where(small, 1.0, theta)
    a = np.where(small, 1.0 - th2 / 6.0, np.sin(safe) / safe)
    b = np.where(small, 0.5 - th2 / 24.0, (1.0 - np.cos(safe)) / (safe * safe))
    return np.eye(3) + a[:, None, None] * S + b[:, None, None] * (S @ S)


# ---------------------------------------------------------------------------------------------
# Orientation errors
# ---------------------------------------------------------------------------------------------


def orientation_error_axis_angle(R_desired: ArrayLike, R: ArrayLike) -> FloatArray:
    """(3,) orientation error log(R_d Rᵀ) [rad], expressed in the base frame.

    This is the rotation vector θ k of the rotation that takes the current orientation ``R``
    (3, 3) to the desired one ``R_desired`` (3, 3) (R_d = exp(S(θ k)) R), with θ ∈ [0, π].
    Zero iff R = R_d; for small errors it equals the small rotation to apply, in the base frame.
    """
    Rd = _checks.matrix(R_desired, (3, 3), "R_desired")
    Rc = _checks.matrix(R, (3, 3), "R")
    return rotation_log(Rd @ Rc.T)


def orientation_error_quaternion(R_desired: ArrayLike, R: ArrayLike) -> FloatArray:
    """(3,) quaternion orientation error Δε = η ε_d − η_d ε − ε_d × ε (Siciliano eq. 3.91).

    (η_d, ε_d) and (η, ε) are the unit quaternions of ``R_desired`` and ``R`` (3, 3). Δε is the
    vector part of the error quaternion Q_d ⊗ Q⁻¹, i.e. of the rotation R_d Rᵀ, expressed in the
    base frame: Δε = sin(θ/2) k, where (k, θ) is the axis-angle of R_d Rᵀ. The quaternion signs
    are chosen so that the error's scalar part η_d η + ε_dᵀ ε is ≥ 0, i.e. θ ∈ [0, π] and Δε
    points along the shorter rotation; ‖Δε‖ ≤ 1 and Δε = 0 iff R = R_d.
    """
    qd = rotation_to_quaternion(R_desired)
    q = rotation_to_quaternion(R)
    eta_d, eps_d = qd[0], qd[1:]
    eta, eps = q[0], q[1:]
    err = eta * eps_d - eta_d * eps - _cross(eps_d, eps)
    if eta_d * eta + float(eps_d @ eps) < 0.0:
        err = -err
    return err


def geodesic_angle(R_a: ArrayLike, R_b: ArrayLike) -> float:
    """Angle [rad] in [0, π] of the relative rotation R_aᵀ R_b (the geodesic distance on SO(3)).

    Uses atan2(sin θ, cos θ) from the skew and symmetric parts, so it is accurate near 0 and π.
    """
    A = _checks.matrix(R_a, (3, 3), "R_a")
    B = _checks.matrix(R_b, (3, 3), "R_b")
    M = A.T @ B
    s = 0.5 * math.sqrt((M[2, 1] - M[1, 2]) ** 2 + (M[0, 2] - M[2, 0]) ** 2 + (M[1, 0] - M[0, 1]) ** 2)
    c = 0.5 * (M[0, 0] + M[1, 1] + M[2, 2] - 1.0)
    return math.atan2(s, c)


# ---------------------------------------------------------------------------------------------
# Poses
# ---------------------------------------------------------------------------------------------


def homogeneous(R: ArrayLike, p: ArrayLike) -> FloatArray:
    """(4, 4) homogeneous transform [[R, p], [0, 1]] from ``R`` (3, 3) and ``p`` (3,) [m]."""
    T = np.eye(4)
    T[:3, :3] = _checks.matrix(R, (3, 3), "R")
    T[:3, 3] = _checks.vector(p, 3, "p")
    return T


def pose_vector(T: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(6,) pose vector [p; φ] of the transform ``T`` (4, 4): position [m] and Euler angles [rad].

    φ is :func:`rotation_to_euler` of the rotation part (standard branch; thesis eq. 2.26).
    """
    M = _checks.matrix(T, (4, 4), "T")
    return np.concatenate([M[:3, 3], rotation_to_euler(M[:3, :3], seq)])


def pose_from_vector(x: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(4, 4) transform from the pose vector ``x`` (6,) = [p [m]; φ [rad]] (Euler ``seq``)."""
    v = _checks.vector(x, 6, "x")
    T = np.eye(4)
    T[:3, :3] = euler_to_rotation(v[3:], seq)
    T[:3, 3] = v[:3]
    return T
