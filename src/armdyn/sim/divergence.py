"""When a run counts as diverged ("Unstable" in the thesis's tables), and how it is reported.

A run diverges at the first instant where

- the end-frame position error ‖p_ref − p‖ exceeds ``max_position_error_m``;
- a joint speed |q̇_i| exceeds ``max_joint_velocity_factor`` · velocity_limit_i (where that limit
  is finite) or ``max_joint_velocity_abs``;
- a commanded torque |τ_i| exceeds ``max_torque_factor`` · effort_limit_i (where finite) or
  ``max_torque_abs``;
- a state or a command is not finite, or the mass matrix is singular, or the controller fails
  with an arithmetic or linear-algebra error.

The loop stops there; the log keeps the samples up to the last finite one.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armdyn.model.model import Model
from armdyn.sim.settings import SimSettings

FloatArray = NDArray[np.float64]

__all__ = ["Bounds", "bounds_for", "torque_violation", "first_position_violation"]


@dataclass(frozen=True, eq=False)
class Bounds:
    """Per-joint divergence bounds: velocity (n,) [rad/s], torque (n,) [N·m], position error [m]."""

    velocity: FloatArray
    torque: FloatArray
    position_error: float


def bounds_for(model: Model, settings: SimSettings) -> Bounds:
    """The bounds of ``settings`` for ``model``'s limits."""
    vel = np.full(model.dof, settings.max_joint_velocity_abs)
    finite = np.isfinite(model.velocity_limit)
    vel[finite] = np.minimum(vel[finite],
                             settings.max_joint_velocity_factor * model.velocity_limit[finite])
    tq = np.full(model.dof, settings.max_torque_abs)
    finite = np.isfinite(model.effort_limit)
    tq[finite] = np.minimum(tq[finite], settings.max_torque_factor * model.effort_limit[finite])
    return Bounds(velocity=vel, torque=tq, position_error=float(settings.max_position_error_m))


def torque_violation(tau: FloatArray, bounds: Bounds, t: float) -> str:
    """"" if the command is finite and within bounds, else the reason."""
    if not np.all(np.isfinite(tau)):
        bad = int(np.flatnonzero(~np.isfinite(tau))[0])
        return f"non-finite torque command (joint {bad + 1}) at t={t:.3f} s"
    over = np.abs(tau) > bounds.torque
    if over.any():
        i = int(np.flatnonzero(over)[0])
        return (f"commanded torque |tau{i + 1}| = {abs(tau[i]):.4g} N·m > "
                f"{bounds.torque[i]:.4g} N·m at t={t:.3f} s")
    return ""


def velocity_reason(qd: float, joint: int, bound: float, t: float) -> str:
    return (f"joint velocity |qd{joint + 1}| = {abs(qd):.4g} rad/s > {bound:.4g} rad/s "
            f"at t={t:.3f} s")


def position_reason(err: float, bound: float, t: float) -> str:
    return f"position error {err:.3g} m > {bound:.3g} m at t={t:.3f} s"


def first_position_violation(error: FloatArray, bound: float) -> int:
    """Index of the first sample whose position error exceeds ``bound`` (or is not finite),
    −1 if none."""
    bad = ~(error <= bound)
    if not bad.any():
        return -1
    return int(np.argmax(bad))
