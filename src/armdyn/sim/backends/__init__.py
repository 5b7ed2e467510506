"""Physics backends of the simulator, behind one small interface so the control loop is written
once: ``builtin`` (armdyn's own rigid-body plant, compiled) and ``mujoco`` (the same robot
exported to MJCF, MuJoCo's own integrator; imported only when asked for).

A backend holds the true state and advances it by whole physics steps with the torques the loop
hands it (one row per step, held constant over the step):

    backend.reset(q0, qd0)
    k, status, joint = backend.advance(taus, plant_index, out_q, out_qd, out_qdd)
    backend.q, backend.qd, backend.bad

``advance`` writes the state at the start of every step into ``out_q`` / ``out_qd`` (and, if
``fills_qdd``, the acceleration there into ``out_qdd``; else the loop computes it) and returns
the number of steps completed; if a step failed, ``status`` is one of the codes of
:mod:`armdyn.sim.integrators` (NOT_FINITE, VELOCITY, SINGULAR, or BACKEND_ERROR for a physics
engine that gave up), ``joint`` the offending joint (or −1) and ``bad`` (2, n) the failed state.
"""

from __future__ import annotations

from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from armdyn.errors import ScenarioError

FloatArray = NDArray[np.float64]

__all__ = ["Backend", "make_backend", "BACKEND_ERROR"]

BACKEND_ERROR = 4


class Backend(Protocol):
    name: str
    q: FloatArray
    qd: FloatArray
    bad: FloatArray
    message: str
    fills_qdd: bool

    def reset(self, q0: FloatArray, qd0: FloatArray) -> None: ...

    def advance(self, taus: FloatArray, plant_index: NDArray[np.int64], out_q: FloatArray,
                out_qd: FloatArray, out_qdd: FloatArray) -> tuple[int, int, int]: ...


def make_backend(name: str, plant, settings, bounds) -> Backend:  # type: ignore[no-untyped-def]
    """The backend called ``name`` ("builtin" or "mujoco") for a built plant."""
    if name == "builtin":
        from armdyn.sim.backends.builtin import BuiltinBackend
        return BuiltinBackend(plant, settings, bounds)
    if name == "mujoco":
        from armdyn.sim.backends.mujoco import MujocoBackend
        return MujocoBackend(plant, settings, bounds)
    raise ScenarioError(f"backend: must be one of builtin, mujoco; got {name!r}")
