"""Torque saturation at the actuators' effort limits."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn.errors import ControlError

FloatArray = NDArray[np.float64]


def effort_limits(value: ArrayLike | None, default: ArrayLike, dof: int) -> FloatArray:
    """Checked (dof,) effort limits [N·m or N]: ``value`` if given, else ``default`` (the model's).

    A scalar applies to every joint; ``inf`` means "no limit".

    Raises:
        ControlError: wrong shape, NaN, or a limit that is not > 0.
    """
    src = default if value is None else value
    try:
        arr = np.array(src, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ControlError(f"effort_limit: expected {dof} numbers, got {src!r}") from exc
    if arr.ndim == 0:
        arr = np.full(dof, float(arr))
    if arr.shape != (dof,):
        raise ControlError(f"effort_limit: expected shape ({dof},) for a {dof}-joint model, "
                           f"got {arr.shape}")
    if np.isnan(arr).any() or np.any(arr <= 0.0):
        raise ControlError(f"effort_limit: limits must be > 0 (inf for none), got {arr.tolist()}")
    arr.setflags(write=False)
    return arr


def saturate(tau: FloatArray, limit: FloatArray) -> tuple[FloatArray, NDArray[np.bool_]]:
    """Clip ``tau`` (n,) to [−limit, limit] elementwise.

    Returns:
        (tau_sent, saturated): the clipped torques (a new array) and a (n,) mask, True where
        |τ_i| exceeded its limit. NaN torques stay NaN (they are not hidden by the clip) and
        are not marked saturated.
    """
    out = np.minimum(np.maximum(tau, -limit), limit)  # (np.clip is slower on small arrays)
    return out, np.abs(tau) > limit
