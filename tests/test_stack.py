"""``armdyn._stack.stack_rows``: a work array in a compiled function's stack frame."""

from __future__ import annotations

import numpy as np
from numba import njit

from armdyn._stack import STACK_JOINTS, stack_rows

WIDE = 72


@njit(cache=False, _nrt=False)
def _row_sums(rows, out):  # pragma: no cover - compiled
    W = stack_rows(rows, WIDE)
    for i in range(rows):
        for j in range(WIDE):
            W[i, j] = i * WIDE + j
    for i in range(rows):
        s = 0.0
        for j in range(WIDE):
            s += W[i, j]
        out[i] = s


@njit(cache=False, _nrt=False)
def _many(count, rows):  # pragma: no cover - compiled
    """stack_rows called ``count`` times in a loop: it must reuse one frame slot (it would
    need count × 37 kB of stack otherwise). Every entry is written and one row, picked by the
    iteration, is read, so the optimiser cannot keep the array in registers."""
    total = 0.0
    for k in range(count):
        W = stack_rows(rows, WIDE)
        for i in range(rows):
            W[i, k % WIDE] = k
        total += W[(7 * k) % rows, k % WIDE]
    return total


def test_stack_rows_is_a_writable_c_matrix_of_the_asked_shape() -> None:
    rows = STACK_JOINTS + 1
    out = np.empty(rows)
    _row_sums(rows, out)
    expected = (np.arange(rows * WIDE, dtype=float).reshape(rows, WIDE)).sum(axis=1)
    np.testing.assert_array_equal(out, expected)


def test_stack_rows_in_a_loop_takes_one_slot_of_the_frame() -> None:
    count = 200_000     # 200,000 × 65 × 72 × 8 B = 7.5 GB if each call took a new slot
    assert _many(count, STACK_JOINTS + 1) == count * (count - 1) / 2
