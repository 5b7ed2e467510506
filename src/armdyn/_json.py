"""The one way armdyn writes JSON (printed objects, ``summary.json``, ``sweep.json``, ...):
strict JSON (RFC 8259), which has no NaN or infinity. A non-finite number becomes ``null``
(a figure that does not exist, as a diverged run's), NumPy scalars and arrays become plain
numbers and lists, and ``json.dumps(..., allow_nan=False)`` guarantees nothing else slips
through."""

from __future__ import annotations

import json
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

__all__ = ["strict", "dumps"]


def strict(value: Any) -> Any:
    """``value`` with every non-finite float (NaN, ±inf; Python or NumPy) replaced by None,
    NumPy scalars and arrays by Python numbers and lists; mappings, lists and tuples are
    copied, anything else is returned as it is."""
    if isinstance(value, bool) or value is None or isinstance(value, (str, int)):
        return value
    if isinstance(value, float):
        return value if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return strict(value.tolist())
    if isinstance(value, np.generic):
        return strict(value.item())
    if isinstance(value, Mapping):
        return {k: strict(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [strict(v) for v in value]
    return value


def dumps(value: Any, **kwargs: Any) -> str:
    """``json.dumps`` of :func:`strict` ``(value)`` with ``allow_nan=False`` (``kwargs`` as
    json.dumps takes them: ``indent``, ``default``, ...)."""
    return json.dumps(strict(value), allow_nan=False, **kwargs)
