"""Differential (velocity) inverse kinematics: joint velocities q̇ from a task twist.

Methods (Siciliano et al. 2009, §3.5 and §3.7):

- ``"inverse"``: q̇ = J⁻¹ v, square J only (ValueError otherwise, or when J is singular).
- ``"pinv"``: q̇ = J⁺ v, the Moore–Penrose pseudo-inverse (least squares, minimum-norm q̇).
- ``"dls"``: damped least squares q̇ = Jᵀ (J Jᵀ + λ² I)⁻¹ v, the damping switched on only
  near a singularity (Nakamura & Hanafusa 1986; Chiaverini, Siciliano & Egeland 1994, the
  thesis's ref. [10]):

      λ² = λ_max² (1 − (σ_min / ε)²)   if σ_min < ε,   else 0,

  σ_min the smallest of the min(m, n) singular values of J (computed through the SVD, so a
  J with more rows than columns is solved in the least-squares sense). Defaults
  ε = :data:`DLS_EPSILON` = 0.01 and λ_max = :data:`DLS_LAMBDA_MAX` = 0.02 (units of σ, m/rad
  for the position rows of a revolute arm), chosen for arms of about 0.5–1 m reach such as
  ITECH, whose σ_min over its joint ranges has median 0.015 and lower quartile 0.0045: damping
  acts on the quarter of the workspace nearest to singular poses. Scale both with the arm.
  Far from singularities "dls" equals "pinv"; near one ‖q̇‖ stays bounded (at most
  ‖v‖ / (2 λ) per direction once λ > 0).
- ``"transpose"``: q̇ = Jᵀ K v (Siciliano §3.7.2), K a positive gain. It does not reproduce v;
  with v the task error e it is a descent direction of ½ eᵀ K e, which is how it is used in
  closed-loop inverse kinematics (q̇ = Jᵀ K e).

The twist v is [linear [m/s]; angular [rad/s]] in the base frame, matching
:meth:`~armdyn.robot.Robot.jacobian`; with ``position_only`` only the three linear rows are used.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Final, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn import _checks
from armdyn.kinematics.so3 import dls_damping as _dls_compiled

_dls_damping = _dls_compiled.py_func   # the shared rule, run by Python (no dispatch)

if TYPE_CHECKING:
    from armdyn.robot import Robot

FloatArray = NDArray[np.float64]
Method = Literal["inverse", "pinv", "dls", "transpose"]
METHODS: Final[tuple[str, ...]] = ("inverse", "pinv", "dls", "transpose")

DLS_EPSILON: Final[float] = 0.01
DLS_LAMBDA_MAX: Final[float] = 0.02
#: "inverse" refuses J with σ_min / σ_max below this.
INVERSE_RCOND: Final[float] = 1e-12

__all__ = ["DLS_EPSILON", "DLS_LAMBDA_MAX", "METHODS", "Method", "dls_damping",
           "joint_velocities", "solve_velocity"]


def dls_damping(sigma_min: float, epsilon: float = DLS_EPSILON,
                lambda_max: float = DLS_LAMBDA_MAX) -> float:
    """λ² of the damping rule: λ_max² (1 − (σ_min/ε)²) for σ_min < ε, else 0
    (:func:`armdyn.kinematics.so3.dls_damping`)."""
    return float(_dls_damping(float(sigma_min), float(epsilon), float(lambda_max)))


def _gain_matrix(gain: float | ArrayLike, m: int) -> FloatArray:
    K = np.asarray(gain, dtype=float)
    if K.ndim == 0:
        K = float(_checks.scalar(gain, "gain", positive=True)) * np.eye(m)
    elif K.shape == (m,):
        K = np.diag(_checks.vector(K, m, "gain"))
    else:
        K = _checks.matrix(K, (m, m), "gain")
    if np.linalg.eigvalsh(0.5 * (K + K.T))[0] <= 0.0:
        raise ValueError("gain: must be positive definite")
    return K


def solve_velocity(J: ArrayLike, twist: ArrayLike, method: Method = "dls", *,
                   epsilon: float = DLS_EPSILON, lambda_max: float = DLS_LAMBDA_MAX,
                   gain: float | ArrayLike = 1.0) -> FloatArray:
    """(n,) joint velocities for a task velocity ``twist`` (m,) through a Jacobian ``J`` (m, n).

    Args:
        method: "inverse", "pinv", "dls" or "transpose" (see the module docstring).
        epsilon, lambda_max: the "dls" damping rule's ε and λ_max (> 0).
        gain: "transpose" only: K as a scalar, an (m,) diagonal or an (m, m) matrix (> 0).

    Raises:
        ValueError: unknown method, bad shapes or values (named), "inverse" on a non-square
            or singular J.
    """
    try:
        Ja = np.ascontiguousarray(J, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"J: expected a matrix of numbers, got {J!r}") from exc
    if Ja.ndim != 2 or not np.isfinite(Ja).all():
        raise ValueError(f"J: expected a finite (m, n) matrix, got shape {Ja.shape}")
    m, n = Ja.shape
    v = _checks.vector(twist, m, "twist")
    if method == "transpose":
        return Ja.T @ (_gain_matrix(gain, m) @ v)
    if method == "pinv":
        return np.linalg.pinv(Ja) @ v
    if method == "inverse":
        if m != n:
            raise ValueError(f"method 'inverse' needs a square Jacobian, J is {m}x{n}; "
                             "use 'pinv' or 'dls'")
        s = np.linalg.svd(Ja, compute_uv=False)
        if s[-1] <= INVERSE_RCOND * max(s[0], 1e-300):
            raise ValueError(f"method 'inverse': J is singular (σ_min = {s[-1]:.3e}); "
                             "use 'dls' near singularities")
        return np.linalg.solve(Ja, v)
    if method == "dls":
        eps = _checks.scalar(epsilon, "epsilon", positive=True)
        lam_max = _checks.scalar(lambda_max, "lambda_max", positive=True)
        U, s, Vt = np.linalg.svd(Ja, full_matrices=False)
        sigma_min = float(s[-1])  # smallest of the min(m, n) singular values
        lam2 = dls_damping(sigma_min, eps, lam_max)
        # Jᵀ (J Jᵀ + λ² I)⁻¹ v = Σ σ_i / (σ_i² + λ²) v_i u_iᵀ v  (0 where σ_i = λ = 0)
        den = s**2 + lam2
        w = np.divide(s, den, out=np.zeros_like(s), where=den > 0.0)
        return Vt.T @ (w * (U.T @ v))
    raise ValueError(f"method: must be one of {list(METHODS)}, got {method!r}")


def joint_velocities(robot: "Robot", q: ArrayLike, twist: ArrayLike, method: Method = "dls", *,
                     position_only: bool = False, epsilon: float = DLS_EPSILON,
                     lambda_max: float = DLS_LAMBDA_MAX,
                     gain: float | ArrayLike = 1.0) -> FloatArray:
    """(n,) joint velocities [rad/s or m/s] that give the end frame the base-frame ``twist``
    (6,) = [v [m/s]; ω [rad/s]] at ``q`` (n,), or (3,) = v with ``position_only``.

    See :func:`solve_velocity` for the methods and options.
    """
    J = robot.jacobian(q)
    if position_only:
        J = J[:3]
    return solve_velocity(J, twist, method, epsilon=epsilon, lambda_max=lambda_max, gain=gain)
