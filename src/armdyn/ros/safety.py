"""The safe state a node falls back to when it stops hearing its peer (docs/ros.md).

Both nodes use one law, on the model each of them has: gravity compensation with joint damping,

    tau = clip(g(q) - d · diag(M(q)) · q̇, -tau_max, tau_max)        (n,) [N·m]

with ``d`` [1/s] a damping rate (scaled by each joint's own inertia, so one number suits every
joint). The controller holds it on its model with the last measured q and q̇ = 0 (it has no
newer state); the simulator brakes with it on the plant's true state. The result is finite
whenever q and q̇ are; otherwise it is zero: a node never publishes or applies NaN.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armdyn.robot import Robot

FloatArray = NDArray[np.float64]

__all__ = ["CONTROLLER_LOST", "DEFAULT_DAMPING", "hold_torques", "Events"]

#: damping rate of the safe state [1/s]
DEFAULT_DAMPING = 20.0
#: how the reason of a run that the simulator ended for want of a controller begins
CONTROLLER_LOST = "controller lost"


def hold_torques(robot: Robot, q: FloatArray, qd: FloatArray,
                 damping: float = DEFAULT_DAMPING) -> FloatArray:
    """(n,) gravity compensation with damping at (q (n,) [rad], q̇ (n,) [rad/s]), clipped at
    the robot's effort limits [N·m]; zeros if the state is not finite."""
    q = np.asarray(q, dtype=np.float64)
    qd = np.asarray(qd, dtype=np.float64)
    n = robot.dof
    if q.shape != (n,) or qd.shape != (n,) or not (np.isfinite(q).all() and np.isfinite(qd).all()):
        return np.zeros(n)
    tau = robot.gravity_torques(q)
    if damping > 0 and np.any(qd != 0):
        tau = tau - damping * np.diag(robot.mass_matrix(q)) * qd
    lim = np.asarray(robot.model.effort_limit, dtype=np.float64)
    tau = np.clip(tau, -lim, lim)
    return tau if np.isfinite(tau).all() else np.zeros(n)


_OVERFLOW = "\0overflow"     # the kind of the events left out for want of room


class Events:
    """What a node says about its peer: (simulated time [s], wall time [s], text) entries,
    each also written as one line on stderr — in bounded numbers and bytes.

    Events of one kind (``key``, default: the text itself) are recorded the first
    :data:`FIRST_OF_KIND` times; after that they are only counted, in one summary entry of the
    kind (``"repeats"``: how many more came, ``t_last``: the simulated time of the last one),
    written once on stderr when the counting starts. At most :data:`MAX_ENTRIES` entries in
    all (then one entry counts every event left out) and :data:`MAX_TEXT` characters a text.
    """

    #: events of one kind recorded (and printed) before they are only counted
    FIRST_OF_KIND = 3
    #: entries kept in all, summaries included
    MAX_ENTRIES = 200
    #: characters kept of one event's text
    MAX_TEXT = 300

    def __init__(self, node: str) -> None:
        import threading

        self.node = node
        self.items: list[dict[str, object]] = []
        #: events added, per kind (recorded or not)
        self.counts: dict[str, int] = {}
        self._summaries: dict[str, dict[str, object]] = {}
        self._lock = threading.Lock()

    def add(self, t: float, wall: float, text: str, key: str | None = None) -> bool:
        """Record event ``text`` of kind ``key`` at simulated time ``t`` [s] and wall time
        ``wall`` [s]; False where it was only counted."""
        import sys

        key = text if key is None else key
        text = text if len(text) <= self.MAX_TEXT else text[:self.MAX_TEXT - 3] + "..."
        entry: dict[str, object] = {"t": round(float(t), 6), "wall": round(float(wall), 6),
                                    "node": self.node, "event": text}
        with self._lock:
            n = self.counts[key] = self.counts.get(key, 0) + 1
            room = len(self.items) < self.MAX_ENTRIES - 1      # the last: the overflow's
            if n <= self.FIRST_OF_KIND and room:
                self.items.append(entry)
                summary = None
            else:
                kind = key if n > self.FIRST_OF_KIND and (room or key in self._summaries) \
                    else _OVERFLOW
                summary = self._summaries.get(kind)
                if summary is None:
                    entry["event"] = (f"{text} (and so on: the rest of this kind are counted, "
                                      f"not listed)" if kind == key else
                                      f"more than {self.MAX_ENTRIES} events: the rest are "
                                      f"counted, not listed")
                    entry["repeats"] = 0
                    self._summaries[kind] = summary = entry
                    self.items.append(entry)
                else:
                    entry = {}
                summary["repeats"] = int(summary["repeats"]) + 1  # type: ignore[call-overload]
                summary["t_last"] = round(float(t), 6)
        if entry:
            sys.stderr.write(f"[{self.node}] t={t:.3f} s: {entry['event']}\n")
            sys.stderr.flush()
        return summary is None
