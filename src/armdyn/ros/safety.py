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

__all__ = ["DEFAULT_DAMPING", "hold_torques", "Events"]

#: damping rate of the safe state [1/s]
DEFAULT_DAMPING = 20.0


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


class Events:
    """What a node says about its peer: (simulated time [s], wall time [s], text) entries,
    each also written as one line on stderr."""

    def __init__(self, node: str) -> None:
        self.node = node
        self.items: list[dict[str, object]] = []

    def add(self, t: float, wall: float, text: str) -> None:
        import sys

        self.items.append({"t": round(float(t), 6), "wall": round(float(wall), 6),
                           "node": self.node, "event": text})
        sys.stderr.write(f"[{self.node}] t={t:.3f} s: {text}\n")
        sys.stderr.flush()
