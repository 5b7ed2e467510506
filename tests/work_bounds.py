"""Bounds on the work a call does, for tests that check a refusal comes "at once" or in bounded
memory: Python-level calls counted by a profile hook and the peak of traced allocations. Unlike
seconds, both are the same on a quiet and on a loaded machine, so a test bounded by them cannot
fail because the machine is busy; a hang or a blow-up in Python code still exceeds them."""

from __future__ import annotations

import sys
import tracemalloc
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any


class WorkExceeded(AssertionError):
    """The call made more Python-level calls than its bound allows."""


@dataclass
class Work:
    calls: int = 0
    peak_bytes: int = 0


@contextmanager
def bounded_work(*, max_calls: int, max_megabytes: float) -> Iterator[Work]:
    """Count the calls (Python functions and C functions called from Python) made inside the
    block, abort it with WorkExceeded once they pass ``max_calls``, and assert that the peak of
    memory traced by tracemalloc stayed under ``max_megabytes``."""
    work = Work()
    previous = sys.getprofile()

    def count(frame: Any, event: str, arg: Any) -> None:
        if event in ("call", "c_call"):
            work.calls += 1
            if work.calls > max_calls:
                sys.setprofile(None)
                raise WorkExceeded(f"more than {max_calls} calls")

    started = not tracemalloc.is_tracing()
    if started:
        tracemalloc.start()
    tracemalloc.reset_peak()
    sys.setprofile(count)
    try:
        yield work
    finally:
        sys.setprofile(previous)
        work.peak_bytes = tracemalloc.get_traced_memory()[1]
        if started:
            tracemalloc.stop()
    assert work.peak_bytes < max_megabytes * 1e6, f"peak {work.peak_bytes / 1e6:.0f} MB"


def call_bounded(call: Callable[[], Any], *, max_calls: int, max_megabytes: float) -> Any:
    """``call()`` inside :func:`bounded_work`; returns its result."""
    with bounded_work(max_calls=max_calls, max_megabytes=max_megabytes):
        return call()


__all__ = ["WorkExceeded", "Work", "bounded_work", "call_bounded"]
