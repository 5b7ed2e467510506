"""Task-space pieces shared by the task-space controllers: the orientation error options and
the task mask."""

from __future__ import annotations

from typing import Final, Literal, Sequence

import numpy as np
from numpy.typing import NDArray

from armdyn.control._common import check_option
from armdyn.control.inverse import resolve_inverse
from armdyn.errors import ControlError
from armdyn.kinematics.rotations import SUPPORTED_EULER_SEQUENCES

OrientationErrorKind = Literal["euler", "quaternion", "axis_angle"]
ORIENTATION_ERRORS: Final[tuple[str, ...]] = ("euler", "quaternion", "axis_angle")
TASK_DIRECTIONS: Final[tuple[str, ...]] = ("x", "y", "z", "rx", "ry", "rz")


def check_orientation_options(kind: object, seq: object) -> tuple[str, str]:
    """Checked (orientation_error, euler_sequence).

    The sequence must be upper case (intrinsic, rotating axes), as in
    :mod:`armdyn.kinematics.rotations`: lower case means extrinsic axes in scipy, so ``"zyz"``
    is refused rather than silently read as ``"ZYZ"``.
    """
    k = check_option("orientation_error", kind, ORIENTATION_ERRORS)
    if isinstance(seq, str) and seq != seq.upper() and seq.upper() in SUPPORTED_EULER_SEQUENCES:
        raise ControlError(f"euler_sequence: {seq!r} is lower case (extrinsic axes in scipy's "
                           f"convention); armdyn's Euler angles are intrinsic: use "
                           f"{seq.upper()!r}")
    s = check_option("euler_sequence", seq, SUPPORTED_EULER_SEQUENCES)
    return k, s


def check_task_mask(mask: Sequence[bool] | NDArray[np.bool_] | None, dof: int, *,
                    method: str | None = None) -> NDArray[np.intp] | None:
    """Indices of the controlled task directions (0..5 = x, y, z, rx, ry, rz), or None for all.

    Args:
        mask: 6 booleans (True = controlled), or None (all six). The mask has the task's size
            (6) for any number of joints.
        dof: number of joints n.
        method: the Jacobian inverse (:mod:`armdyn.control.inverse`), if the law inverts J:
            ``"inverse"`` needs exactly n directions, ``"auto"`` at most n.

    Raises:
        ControlError: not 6 booleans, no direction selected, or a count the method cannot
            invert (the message says what to set instead).
    """
    if mask is None:
        idx = None
        count = 6
    else:
        arr = np.asarray(mask)
        if arr.shape != (6,) or not all(isinstance(v, (bool, np.bool_)) for v in arr.tolist()):
            raise ControlError(f"task_mask: expected 6 booleans for the directions "
                               f"{', '.join(TASK_DIRECTIONS)} (the task's size, whatever the "
                               f"number of joints), got {mask!r}")
        idx = np.flatnonzero(arr.astype(bool))
        count = int(idx.size)
        if count == 0:
            raise ControlError("task_mask: at least one task direction must be controlled")
        if count == 6:
            idx = None
    if method in ("inverse", "auto"):
        resolve_inverse(method, count, dof)
    return idx
