"""Cheap input checks shared by the public API.

Each returns a contiguous float64 array or raises ValueError naming the argument.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float64 vector of length ``size``.

    Raises:
        ValueError: wrong shape, non-numeric or non-finite entries; the message names ``name``.
    """
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected {size} numbers, got {value!r}") from exc
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values: {arr}")
    return arr


def vector_or_batch(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float64 array of shape (size,) or (N, size)."""
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected {size} numbers per state, got {value!r}") from exc
    if arr.ndim not in (1, 2) or arr.shape[-1] != size:
        raise ValueError(f"{name}: expected shape ({size},) or (N, {size}), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def matrix(value: ArrayLike, shape: tuple[int, int], name: str) -> FloatArray:
    """Return ``value`` as a finite float64 matrix of the given shape."""
    try:
        arr = np.ascontiguousarray(value, dtype=np.float64)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a {shape} matrix, got {value!r}") from exc
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def scalar(value: object, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """Return ``value`` as a finite float, optionally required > 0 or >= 0."""
    if isinstance(value, bool):
        raise ValueError(f"{name}: expected a number, got {value!r}")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a number, got {value!r}") from exc
    if not math.isfinite(x):
        raise ValueError(f"{name}: must be finite, got {x}")
    if positive and x <= 0.0:
        raise ValueError(f"{name}: must be > 0, got {x}")
    if nonnegative and x < 0.0:
        raise ValueError(f"{name}: must be >= 0, got {x}")
    return x
