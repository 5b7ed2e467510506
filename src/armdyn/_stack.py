"""Work arrays on the stack frame of a compiled kernel: no heap, no reference counting.

A kernel called from Python pays for every array numba's runtime (NRT) manages: each array
argument is wrapped in a reference-counted record on entry and released on exit, and each
``np.empty`` work array is a heap allocation. On a 6-joint arm that is about a fifth of a
mass-matrix call. The one-state kernels behind :class:`armdyn.Robot` are therefore compiled
without NRT (``kernel(..., nrt=False)``) and take their work array from :func:`stack_rows`:
a C-contiguous float64 array in the calling function's stack frame, set aside once in its
entry block (so a call inside a loop does not grow the stack), freed when it returns.

The frame holds :data:`STACK_JOINTS` + 1 rows; a kernel checks ``rows <= STACK_JOINTS + 1``
before it asks. The cores that other compiled code calls (``crba_core``, ``rnea_core``, …)
take the stack up to that size and the heap beyond (:func:`work_rows`); a robot with more
joints runs one state through the batched kernels (:meth:`armdyn.Robot._dispatch`).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import make_array, populate_array

STACK_JOINTS = 64
"""The most joints a one-state kernel serves from its stack frame (larger robots take the
batched kernels)."""

_MATRIX = types.Array(types.float64, 2, "C")


@intrinsic
def stack_rows(typingctx: Any, rows: Any, cols: Any) -> Any:
    """``stack_rows(rows, COLS)``: an uninitialised (rows, COLS) float64 work array in the
    caller's stack frame, room for ``STACK_JOINTS + 1`` rows; COLS must be a compile-time
    constant (a literal or a module-level int) and the caller checks ``rows``. The array
    has no NRT record, so it is valid only until the calling kernel returns: never return
    or store it."""
    if not (isinstance(rows, types.Integer) and isinstance(cols, types.IntegerLiteral)):
        return None
    width = int(cols.literal_value)

    def codegen(context: Any, builder: Any, signature: Any, args: Any) -> Any:
        intp = context.get_value_type(types.intp)
        data = cgutils.alloca_once(builder, context.get_value_type(types.float64),
                                   size=(STACK_JOINTS + 1) * width)
        nrows = context.cast(builder, args[0], signature.args[0], types.intp)
        ary = make_array(_MATRIX)(context, builder)
        populate_array(ary, data=data, shape=[nrows, intp(width)],
                       strides=[intp(8 * width), intp(8)], itemsize=intp(8), meminfo=None)
        return ary._getvalue()

    return _MATRIX(rows, cols), codegen


@njit(cache=True, inline="always")
def work_rows(rows, cols):  # pragma: no cover - compiled
    """``work_rows(rows, COLS)``: an uninitialised (rows, COLS) float64 work array, from
    :func:`stack_rows` when it fits (rows <= STACK_JOINTS + 1), from the heap otherwise; for
    the cores that other compiled code calls, which serve any number of joints (NRT code
    only: the heap branch allocates)."""
    return stack_rows(rows, cols) if rows <= STACK_JOINTS + 1 else np.empty((rows, cols))
