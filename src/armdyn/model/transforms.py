"""Elementary homogeneous transforms used by the description front ends (4x4, SI units)."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

FloatArray = NDArray[np.float64]


def rot_x4(a: float) -> FloatArray:
    """4x4 rotation by ``a`` [rad] about x."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def rot_z4(a: float) -> FloatArray:
    """4x4 rotation by ``a`` [rad] about z."""
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans4(x: float, y: float, z: float) -> FloatArray:
    """4x4 translation by (x, y, z) [m]."""
    T = np.eye(4)
    T[:3, 3] = (x, y, z)
    return T


def rpy_to_matrix(roll: float, pitch: float, yaw: float) -> FloatArray:
    """3x3 rotation of URDF's rpy: R = Rz(yaw) Ry(pitch) Rx(roll) (fixed axes x, y, z)."""
    cr, sr = math.cos(roll), math.sin(roll)
    cp, sp = math.cos(pitch), math.sin(pitch)
    cy, sy = math.cos(yaw), math.sin(yaw)
    return np.array([
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ])


def matrix_to_rpy(R: FloatArray) -> tuple[float, float, float]:
    """Inverse of :func:`rpy_to_matrix` (pitch in [-π/2, π/2])."""
    pitch = math.atan2(-R[2, 0], math.hypot(R[0, 0], R[1, 0]))
    if abs(math.cos(pitch)) < 1e-12:
        roll = 0.0
        yaw = math.atan2(-R[0, 1], R[1, 1])
    else:
        roll = math.atan2(R[2, 1], R[2, 2])
        yaw = math.atan2(R[1, 0], R[0, 0])
    return roll, pitch, yaw


def xyz_rpy(xyz: object, rpy: object) -> FloatArray:
    """4x4 transform from a translation (3,) [m] and URDF rpy angles (3,) [rad]."""
    T = np.eye(4)
    r = [float(v) for v in rpy]  # type: ignore[attr-defined]
    T[:3, :3] = rpy_to_matrix(r[0], r[1], r[2])
    T[:3, 3] = [float(v) for v in xyz]  # type: ignore[attr-defined]
    return T


def inverse(T: FloatArray) -> FloatArray:
    """Inverse of a rigid 4x4 transform."""
    out = np.eye(4)
    R = T[:3, :3]
    out[:3, :3] = R.T
    out[:3, 3] = -R.T @ T[:3, 3]
    return out


def rotation_onto(a: FloatArray, b: FloatArray) -> FloatArray:
    """The smallest rotation (3, 3) taking the direction of ``a`` onto that of ``b`` (both
    non-zero 3-vectors); a half turn about an axis normal to ``a`` where they are opposite."""
    u = np.asarray(a, dtype=float) / np.linalg.norm(a)
    w = np.asarray(b, dtype=float) / np.linalg.norm(b)
    v, c = np.cross(u, w), float(u @ w)
    if np.linalg.norm(v) < 1e-12:
        if c > 0:
            return np.eye(3)
        # any axis normal to u: the cross product with the coordinate axis least along u
        n = np.cross(u, np.eye(3)[int(np.argmin(np.abs(u)))])
        n /= np.linalg.norm(n)
        return 2.0 * np.outer(n, n) - np.eye(3)
    K = np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])
    return np.eye(3) + K + K @ K / (1.0 + c)
