"""Gains: parse what a user writes (a scalar, a vector, a diagonal matrix) into one checked form.

Every gain of :mod:`armdyn.control` is a diagonal matrix K = diag(k) with k ≥ 0 (a positive
semi-definite diagonal gain). A user may write it as

- a scalar ``k``: the same gain on every direction, K = k·I;
- a vector of ``size`` numbers: the diagonal;
- a (size, size) matrix that is diagonal (off-diagonal entries must be zero).

Controllers keep the diagonal as a (size,) vector and multiply elementwise (K e = k * e), which
is what a diagonal matrix does, without a matrix product per tick.
"""

from __future__ import annotations

from typing import Sequence, Union

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn.errors import ControlError

FloatArray = NDArray[np.float64]

#: What a gain may be written as: a number, ``size`` numbers, or a diagonal (size, size) matrix.
GainLike = Union[float, int, Sequence[float], Sequence[Sequence[float]], NDArray[np.float64]]


def gain_diagonal(value: GainLike | ArrayLike, size: int, name: str, *,
                  positive: bool = False) -> FloatArray:
    """The diagonal (size,) of the gain ``value`` (a scalar, (size,) or diagonal (size, size)).

    Args:
        value: the gain as written by the user.
        size: number of directions it acts on (3 for a position or orientation gain, n for a
            joint gain).
        name: the gain's name, used in error messages (e.g. ``"kp_position"``).
        positive: require every entry > 0 (default: ≥ 0).

    Raises:
        ControlError: not numeric, NaN or infinite, a shape other than (), (size,) or
            (size, size), a non-diagonal matrix, or a negative (or, with ``positive``,
            zero) entry. The message names the gain and says what was expected.
    """
    if isinstance(value, (bool, np.bool_)):
        raise ControlError(f"{name}: expected a number, {size} numbers or a diagonal "
                           f"{size}x{size} matrix, got {value!r}")
    try:
        arr = np.array(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ControlError(f"{name}: expected a number, {size} numbers or a diagonal "
                           f"{size}x{size} matrix, got {value!r}") from exc
    if arr.ndim == 0:
        diag = np.full(size, float(arr))
    elif arr.shape == (size,):
        diag = arr.copy()
    elif arr.shape == (size, size):
        off = arr - np.diag(np.diag(arr))
        if np.any(off != 0.0):
            raise ControlError(f"{name}: a {size}x{size} gain matrix must be diagonal "
                               f"(got non-zero off-diagonal entries): {arr.tolist()}")
        diag = np.diag(arr).copy()
    else:
        raise ControlError(f"{name}: expected a number, shape ({size},) or a diagonal "
                           f"({size}, {size}) matrix, got shape {arr.shape}")
    if not np.isfinite(diag).all():
        raise ControlError(f"{name}: gains must be finite, got {diag.tolist()}")
    if positive and np.any(diag <= 0.0):
        raise ControlError(f"{name}: gains must be > 0, got {diag.tolist()}")
    if np.any(diag < 0.0):
        raise ControlError(f"{name}: gains must be >= 0 (a negative gain destabilises the "
                           f"loop), got {diag.tolist()}")
    diag.setflags(write=False)
    return diag


def gain_matrix(value: GainLike | ArrayLike, size: int, name: str, *,
                positive: bool = False) -> FloatArray:
    """The gain ``value`` as a checked diagonal (size, size) matrix (see :func:`gain_diagonal`)."""
    return np.diag(gain_diagonal(value, size, name, positive=positive))


def critical_damping(kp: FloatArray) -> FloatArray:
    """KD = 2 √KP elementwise: the damping that makes ë + KD ė + KP e = 0 critically damped."""
    return 2.0 * np.sqrt(np.asarray(kp, dtype=np.float64))
