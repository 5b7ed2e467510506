"""Wall-clock timing of the nodes: what a node does to keep its deadlines on a non-real-time
machine (a real-time scheduling priority where the system permits it, no garbage-collector
pauses in the timed loop), and how the simulator accounts for the answers to its states
(round trip, late, lost).

- :func:`raise_priority` — ``SCHED_FIFO`` at the given priority for the calling thread and the
  threads it starts afterwards (rospy's receiving threads: call it before ``init_node``); where
  not permitted the node keeps its normal scheduling and says so (never an error);
- :func:`drop_priority` — every thread back to normal scheduling, before shutting down;
- :func:`quiet_gc` — the objects made so far moved out of the collector's reach
  (``gc.freeze``), and, inside the ``with`` block, no automatic collection at all (a full
  collection over the imported libraries' objects costs milliseconds);
- :func:`match_answers` — each tick's state paired with the command that answers it: the
  round trip, and whether the answer came late (after the step that should have applied it
  had started) or never.
"""

from __future__ import annotations

import contextlib
import gc
import os
import sys
from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from armdyn._jit import gc_paused

__all__ = ["raise_priority", "drop_priority", "quiet_gc", "Answers", "match_answers"]

FloatArray = NDArray[np.float64]


def raise_priority(priority: int, node: str) -> str:
    """Run the calling thread (and the threads it starts later) under ``SCHED_FIFO`` at
    ``priority`` (0: leave the scheduling as it is). Writes a note to stderr and returns
    what the node got: ``"SCHED_FIFO <priority>"`` or ``"normal"`` (with the reason)."""
    if priority <= 0:
        return "normal"
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(int(priority)))
        got = f"SCHED_FIFO {priority}"
    except (OSError, AttributeError, ValueError) as exc:
        got = (f"normal (SCHED_FIFO {priority} not permitted: "
               f"{getattr(exc, 'strerror', None) or exc})")
    sys.stderr.write(f"[{node}] scheduling: {got}\n")
    sys.stderr.flush()
    return got


def drop_priority() -> None:
    """Every thread of the process back to normal scheduling (after the timed loop: rospy's
    shutdown, with its threads polling one another, must not run under SCHED_FIFO, where a
    spinning thread is never preempted by one of equal priority)."""
    try:
        tids = [int(t) for t in os.listdir("/proc/self/task")]
    except OSError:
        tids = [0]
    for tid in tids:
        try:
            if os.sched_getscheduler(tid) != os.SCHED_OTHER:
                os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))
        except (OSError, AttributeError):
            pass                     # a thread gone meanwhile, or no such call here


@contextlib.contextmanager
def quiet_gc() -> Iterator[None]:
    """``gc.freeze()`` now (after one collection); no automatic collection inside the block
    (:func:`armdyn._jit.gc_paused`: re-enabled on exit, as it was)."""
    gc.collect()
    gc.freeze()
    with gc_paused():
        yield


@dataclass(frozen=True)
class Answers:
    """The answers to a run's K ticks (wall times: ``time.perf_counter``, one clock for every
    process of the machine).

    Attributes:
        arrival: (K,) when tick k's answer arrived complete [s]; NaN: it never did.
        round_trip: (K,) ``arrival - published`` [s] (NaN where lost).
        late: (K,) bool: the answer arrived after ``due``.
        lost: (K,) bool: no answer at all.
    """

    arrival: FloatArray
    round_trip: FloatArray
    late: NDArray[np.bool_]
    lost: NDArray[np.bool_]


def match_answers(published: FloatArray, due: FloatArray,
                  arrivals: Sequence[float]) -> Answers:
    """Pair tick k's state, published at ``published[k]`` and to be answered by ``due[k]``
    (both (K,) [s]), with the complete command that answers it, out of the commands'
    ``arrivals`` [s].

    The controller answers each state once, and commands come back in the order the states
    went out (one TCP connection per topic), so tick k's answer is the first command, not yet
    paired with an earlier tick, that arrived after tick k's state left: a late answer is
    counted late (not lost, and not taken for the next tick's answer), and a tick without
    one is lost.
    """
    pub = np.asarray(published, dtype=np.float64)
    arr = np.sort(np.asarray(arrivals, dtype=np.float64))
    first = np.searchsorted(arr, pub)                 # the first command after each state
    arrival = np.full(pub.size, np.nan)
    p = 0
    for k in range(pub.size):
        p = max(p, int(first[k]))
        if p >= arr.size:
            break
        arrival[k] = arr[p]
        p += 1
    lost = np.isnan(arrival)
    late = ~lost & (np.nan_to_num(arrival, nan=-np.inf) > np.asarray(due, dtype=np.float64))
    return Answers(arrival=arrival, round_trip=arrival - pub, late=late, lost=lost)
