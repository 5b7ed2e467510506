"""Analytic Jacobian: the Jacobian of the end frame's pose vector x = [p; φ] (Euler angles).

With ω = T(φ) φ̇ (:func:`~armdyn.kinematics.rotations.euler_rate_matrix`) and
T_A(φ) = blockdiag(I₃, T(φ)) (Siciliano et al. 2009, eq. 3.65–3.66):

    J_A(q) = T_A(φ)⁻¹ J(q),        ẋ = J_A(q) q̇,
    J̇_A q̇ = T_A(φ)⁻¹ (J̇ q̇ − [0; Ṫ(φ, φ̇) φ̇]),   ẍ = J_A q̈ + J̇_A q̇,

J the geometric Jacobian of :meth:`~armdyn.robot.Robot.jacobian` (base frame). φ is the
standard branch of :func:`~armdyn.kinematics.rotations.rotation_to_euler`. Where T(φ) is
singular (sin θ = 0 for ZYZ, cos θ = 0 for XYZ / ZYX) the Euler angles have no rate for some
angular velocities: the functions here raise ValueError there instead of returning huge numbers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn import _checks
from armdyn.kinematics.rotations import (check_euler_sequence, euler_rate_matrix,
                                         euler_rate_matrix_dot, pose_vector, rotation_to_euler)

if TYPE_CHECKING:
    from armdyn.robot import Robot

FloatArray = NDArray[np.float64]

#: |det T(φ)| below which the representation is treated as singular.
SINGULAR_TOL = 1e-6

__all__ = ["SINGULAR_TOL", "analytic_jacobian", "analytic_jacobian_dot_qdot", "end_pose_vector",
           "euler_rates"]


def end_pose_vector(robot: "Robot", q: ArrayLike, seq: str = "ZYZ") -> FloatArray:
    """(6,) pose vector [p [m]; φ [rad]] of the end frame in the base frame at ``q`` (n,)."""
    return pose_vector(robot.forward_kinematics(q), check_euler_sequence(seq))


def _rate_matrix(robot: "Robot", q: ArrayLike, seq: str,
                 tol: float) -> tuple[FloatArray, FloatArray]:
    s = check_euler_sequence(seq)
    phi = rotation_to_euler(robot.forward_kinematics(q)[:3, :3], s)
    T = euler_rate_matrix(phi, s)
    det = float(np.linalg.det(T))
    if abs(det) < tol:
        raise ValueError(f"seq: the {s} Euler angles {phi} are at a representation singularity "
                         f"(|det T(φ)| = {abs(det):.2e} < {tol:g}); use the geometric Jacobian "
                         "or another sequence")
    return phi, T


def euler_rates(robot: "Robot", q: ArrayLike, omega: ArrayLike, seq: str = "ZYZ",
                tol: float = SINGULAR_TOL) -> FloatArray:
    """(3,) φ̇ = T(φ)⁻¹ ω [rad/s] for the base-frame angular velocity ``omega`` (3,) [rad/s]
    of the end frame at ``q``."""
    _, T = _rate_matrix(robot, q, seq, tol)
    return np.linalg.solve(T, _checks.vector(omega, 3, "omega"))


def analytic_jacobian(robot: "Robot", q: ArrayLike, seq: str = "ZYZ",
                      tol: float = SINGULAR_TOL) -> FloatArray:
    """(6, n) analytic Jacobian J_A = T_A(φ)⁻¹ J of the pose vector [p; φ] (Euler ``seq``,
    one of "ZYZ", "XYZ", "ZYX"): rows 0–2 [m/rad or m/m], rows 3–5 [rad/rad or rad/m].

    Raises:
        ValueError: bad ``q`` or ``seq``, or φ at a representation singularity (message says so).
    """
    _, T = _rate_matrix(robot, q, seq, tol)
    J = robot.jacobian(q)
    JA = J.copy()
    JA[3:] = np.linalg.solve(T, J[3:])
    return JA


def analytic_jacobian_dot_qdot(robot: "Robot", q: ArrayLike, qd: ArrayLike, seq: str = "ZYZ",
                               tol: float = SINGULAR_TOL) -> FloatArray:
    """(6,) J̇_A(q, q̇) q̇: the second derivative [p̈; φ̈] of the pose vector when q̈ = 0
    [m/s², rad/s²] (see the module docstring)."""
    phi, T = _rate_matrix(robot, q, seq, tol)
    J = robot.jacobian(q)
    qd_a = np.asarray(qd, dtype=float)
    out = robot.jacobian_dot_qdot(q, qd_a).copy()
    phid = np.linalg.solve(T, J[3:] @ qd_a)
    Td = euler_rate_matrix_dot(phi, phid, check_euler_sequence(seq))
    out[3:] = np.linalg.solve(T, out[3:] - Td @ phid)
    return out
