"""Cheap input checks shared by the public API.

Each returns a C-contiguous, writable float64 array (a copy where the input is read-only,
complex-free, of another dtype or layout) or raises ValueError naming the argument. Complex
input is refused (not truncated to its real part); read-only arrays (``np.load(...,
mmap_mode="r")``, ``robot.model.lower``) are accepted.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def as_float_array(value: ArrayLike, name: str, expected: str) -> FloatArray:
    """``value`` as a C-contiguous writable float64 array (no shape check).

    Raises:
        ValueError: complex, non-numeric or ragged input; the message names ``name`` and
            says what was ``expected``.
    """
    try:
        raw = np.asarray(value)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name}: expected {expected}, got {_short(value)}") from exc
    if raw.dtype.kind == "c" or (raw.dtype.kind == "O" and any(
            isinstance(x, (complex, np.complexfloating)) for x in raw.ravel()[:10_000])):
        raise ValueError(f"{name}: expected real numbers, got a complex array")
    if raw.dtype.kind not in "biuf" and raw.dtype.kind != "O":
        raise ValueError(f"{name}: expected {expected}, got an array of {raw.dtype}")
    try:
        arr = np.ascontiguousarray(raw, dtype=np.float64)
    except (TypeError, ValueError, OverflowError) as exc:
        raise ValueError(f"{name}: expected {expected}, got {_short(value)}") from exc
    if not arr.flags.writeable:
        arr = arr.copy()
    return arr


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 80 else text[:77] + "..."


def vector(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float64 vector of length ``size``.

    Raises:
        ValueError: wrong shape, non-numeric or non-finite entries; the message names ``name``.
    """
    arr = as_float_array(value, name, f"{size} numbers")
    if arr.shape != (size,):
        raise ValueError(f"{name}: expected shape ({size},), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values: {_short(arr)}")
    return arr


def vector_or_batch(value: ArrayLike, size: int, name: str) -> FloatArray:
    """Return ``value`` as a finite float64 array of shape (size,) or (N, size)."""
    arr = as_float_array(value, name, f"{size} numbers per state")
    if arr.ndim not in (1, 2) or arr.shape[-1] != size:
        raise ValueError(f"{name}: expected shape ({size},) or (N, {size}), got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def matrix(value: ArrayLike, shape: tuple[int, int], name: str) -> FloatArray:
    """Return ``value`` as a finite float64 matrix of the given shape."""
    arr = as_float_array(value, name, f"a {shape} matrix")
    if arr.shape != shape:
        raise ValueError(f"{name}: expected shape {shape}, got {arr.shape}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{name}: contains NaN or infinite values")
    return arr


def scalar(value: object, name: str, *, positive: bool = False, nonnegative: bool = False) -> float:
    """Return ``value`` as a finite float, optionally required > 0 or >= 0."""
    if isinstance(value, (bool, complex, np.complexfloating)):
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
