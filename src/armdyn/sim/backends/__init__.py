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

Backends live in a registry (:data:`BACKENDS`): a backend joins it when what it needs can be
imported (``builtin`` always; ``mujoco`` when the ``mujoco`` package is installed, found without
importing it so that the CLI starts fast); the CLI's ``--backend`` choices and the scenarios'
``backend:`` come from it. A known backend whose package is missing is listed in
:data:`MISSING` with the extra that installs it.
"""

from __future__ import annotations

import importlib
import importlib.util
from collections.abc import Callable
from dataclasses import dataclass
from typing import Protocol

import numpy as np
from numpy.typing import NDArray

from armdyn.errors import ScenarioError

FloatArray = NDArray[np.float64]

__all__ = ["BACKENDS", "BACKEND_ERROR", "Backend", "BackendEntry", "MISSING", "backend_names",
           "check_backend", "make_backend", "missing_dependency_hint", "register_backend"]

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


@dataclass(frozen=True)
class BackendEntry:
    """A registered backend: ``module:cls`` is imported when a run asks for it.

    Attributes:
        name: the backend's name (``backend:`` in scenarios, ``--backend``).
        target: ``"package.module:Class"``; the class is called ``cls(plant, settings, bounds)``.
        extra: the pip extra that installs what it needs (None: a core dependency).
        summary: one line for ``--help``.
    """

    name: str
    target: str
    extra: str | None = None
    summary: str = ""

    def load(self) -> Callable[..., Backend]:
        module, _, attr = self.target.partition(":")
        return getattr(importlib.import_module(module), attr)  # type: ignore[no-any-return]


#: backend name -> entry, for the backends whose packages are importable
BACKENDS: dict[str, BackendEntry] = {}
#: known backend name -> why it is not available (names the extra to install)
MISSING: dict[str, str] = {}


def register_backend(name: str, target: str, *, requires: tuple[str, ...] = (),
                     extra: str | None = None, summary: str = "") -> bool:
    """Add a backend to :data:`BACKENDS` if every package in ``requires`` can be imported
    (looked up with :func:`importlib.util.find_spec`, not imported); else record it in
    :data:`MISSING`. Returns whether it joined."""
    absent = [r for r in requires if importlib.util.find_spec(r) is None]
    if absent:
        how = f"pip install 'armdyn[{extra}]'" if extra else f"pip install {' '.join(absent)}"
        MISSING[name] = f"{', '.join(absent)} is not installed; install it with: {how}"
        BACKENDS.pop(name, None)
        return False
    BACKENDS[name] = BackendEntry(name, target, extra, summary)
    MISSING.pop(name, None)
    return True


def backend_names() -> list[str]:
    """Names of the available backends, in registration order."""
    return list(BACKENDS)


def check_backend(name: object, where: str = "backend") -> str:
    """``name`` if it is an available backend, else ScenarioError naming ``where`` (for a known
    backend whose package is missing, the message says how to install it)."""
    if isinstance(name, str) and name in BACKENDS:
        return name
    if isinstance(name, str) and name in MISSING:
        raise ScenarioError(f"{where}: backend {name} is not available: {MISSING[name]}")
    valid = ", ".join(list(BACKENDS) + list(MISSING))
    shown = repr(name) if len(repr(name)) <= 80 else repr(name)[:80] + "..."
    raise ScenarioError(f"{where}: must be one of {valid}; got {shown}")


def missing_dependency_hint(name: str, exc: BaseException) -> str:
    """The message for a backend whose import failed at run time: the extra of an optional
    backend, or (for a core dependency such as scipy, which numba's linear algebra needs) a
    reinstall of armdyn with its dependencies."""
    entry = BACKENDS.get(name)
    reason = " ".join(str(exc).split()) or type(exc).__name__
    if entry is not None and entry.extra:
        return (f"backend {name}: not available ({reason}); install it with: "
                f"pip install 'armdyn[{entry.extra}]'")
    if name == "mujoco":
        return f"backend mujoco: not available ({reason}); install it with: pip install 'armdyn[mujoco]'"
    return (f"backend {name}: a core dependency is missing ({reason}); reinstall armdyn with "
            f"its dependencies: pip install armdyn (numpy, numba, scipy, pyyaml, defusedxml, "
            f"matplotlib)")


def make_backend(name: str, plant, settings, bounds) -> Backend:  # type: ignore[no-untyped-def]
    """The backend called ``name`` (a key of :data:`BACKENDS`) for a built plant."""
    check_backend(name)
    return BACKENDS[name].load()(plant, settings, bounds)


register_backend("builtin", "armdyn.sim.backends.builtin:BuiltinBackend",
                 summary="armdyn's own compiled rigid-body plant")
register_backend("mujoco", "armdyn.sim.backends.mujoco:MujocoBackend", requires=("mujoco",),
                 extra="mujoco", summary="the same robot exported to MJCF, MuJoCo's integrator")
