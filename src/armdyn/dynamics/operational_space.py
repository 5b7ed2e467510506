"""Operational-space (task-space) dynamics of the end frame (Khatib 1987; Siciliano et al. 2009
§9.2): with the geometric Jacobian J (6 x n, base frame) and B(q) q̈ + C q̇ + g = τ,

    Λ(q)  = (J B⁻¹ Jᵀ)⁻¹                       task-space inertia (6 x 6) [kg; kg·m; kg·m²]
    μ(q, q̇) = Λ (J B⁻¹ C q̇ − J̇ q̇)               velocity-product (Coriolis/centrifugal) wrench
    p(q)  = Λ J B⁻¹ g                           gravity wrench
    J̄     = B⁻¹ Jᵀ Λ                            dynamically consistent generalised inverse (n x 6)
    N     = I − Jᵀ J̄ᵀ                           null-space projector of joint torques (n x n)

so that Λ ẍ + μ + p = F for τ = Jᵀ F (ẍ = J q̈ + J̇ q̇ the end frame's classical linear and
angular acceleration), and a torque N τ₀ does not accelerate the end frame. ``rows`` picks
task directions (e.g. position only for a 3-joint arm): every quantity then uses J[rows].
B includes the armature (as the plant).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn.robot import Robot

FloatArray = NDArray[np.float64]

__all__ = ["OperationalSpace", "operational_space", "task_inertia"]


@dataclass(frozen=True)
class OperationalSpace:
    """The operational-space terms at one state (see the module docstring).

    Attributes:
        T: (4, 4) end-frame pose, base frame.
        J: (k, n) Jacobian of the task rows (base frame).
        jdqd: (k,) J̇ q̇ of those rows.
        Lambda: (k, k) task-space inertia.
        mu: (k,) velocity-product wrench.
        p: (k,) gravity wrench.
        Jbar: (n, k) dynamically consistent inverse.
        N: (n, n) null-space projector for joint torques.
        B_inv: (n, n) inverse joint-space inertia.
        g: (n,) gravity torques.
    """

    T: FloatArray
    J: FloatArray
    jdqd: FloatArray
    Lambda: FloatArray
    mu: FloatArray
    p: FloatArray
    Jbar: FloatArray
    N: FloatArray
    B_inv: FloatArray
    g: FloatArray


def _rows(rows: Sequence[int] | None) -> slice | NDArray[np.int64]:
    return slice(None) if rows is None else np.asarray(rows, dtype=np.int64)


def task_inertia(robot: Robot, q: ArrayLike, rows: Sequence[int] | None = None) -> FloatArray:
    """(k, k) Λ(q) = (J B⁻¹ Jᵀ)⁻¹ of the end frame (``rows`` of the 6 task directions)."""
    J = robot.jacobian(q)[_rows(rows)]
    B = robot.mass_matrix(q)
    return np.linalg.inv(J @ np.linalg.solve(B, J.T))


def operational_space(robot: Robot, q: ArrayLike, qd: ArrayLike,
                      rows: Sequence[int] | None = None) -> OperationalSpace:
    """Every operational-space term at (q, q̇) (see :class:`OperationalSpace`).

    Raises:
        numpy.linalg.LinAlgError: J B⁻¹ Jᵀ singular (J loses rank on those rows).
    """
    T, J6, a6 = robot.task_terms(q, qd)
    r = _rows(rows)
    J = J6[r]
    jdqd = a6[r]
    B = robot.mass_matrix(q)
    B_inv = np.linalg.inv(B)
    B_inv = 0.5 * (B_inv + B_inv.T)
    g = robot.gravity_torques(q)
    cqd = robot.nonlinear_effects(q, qd) - g
    Lam = np.linalg.inv(J @ B_inv @ J.T)
    Lam = 0.5 * (Lam + Lam.T)
    JB = J @ B_inv
    mu = Lam @ (JB @ cqd - jdqd)
    p = Lam @ (JB @ g)
    Jbar = B_inv @ J.T @ Lam
    N = np.eye(robot.dof) - J.T @ Jbar.T
    return OperationalSpace(T=T, J=J, jdqd=jdqd, Lambda=Lam, mu=mu, p=p, Jbar=Jbar, N=N,
                            B_inv=B_inv, g=g)
