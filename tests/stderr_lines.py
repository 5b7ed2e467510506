"""The stderr lines of an armdyn process, without the one documented compile notice: on a cold
kernel cache (a fresh clone, a new numba, an edited kernel) the first compilation in a process
prints :data:`armdyn._jit.NOTICE` once on stderr before anything else the run says."""

from __future__ import annotations

from armdyn._jit import NOTICE


def stderr_lines(err: str) -> list[str]:
    """``err``'s lines less the first one equal to the compile notice (a second notice, or any
    other line, is kept: the notice is printed once per process)."""
    lines = err.splitlines()
    if NOTICE in lines:
        lines.remove(NOTICE)
    return lines
