"""The model packed into one float64 array per joint, the form the compiled kernels read.

Row i (length ``ROW``) of ``pack(model)`` holds, for joint i, in joint frame J_i:

    [0:9]   R_pre   rotation J_{i-1} <- J_i at q = 0, row-major
    [9:12]  p_pre   origin of J_i in J_{i-1} at q = 0 [m]
    [12:15] axis    unit joint axis in J_i
    [15]    type    0 revolute, 1 prismatic
    [16]    m       link mass [kg]
    [17:20] h       first moment of mass m·c about the J_i origin [kg·m]
    [20:29] Ibar    rotational inertia about the J_i origin, row-major [kg·m²]
    [29]    armature [kg·m²]
    [30]    viscous friction [N·m·s/rad]
    [31]    Coulomb friction [N·m]

``pack_extended`` appends one row with what the kernels need beyond the joints:

    [0:3]   gravity in the base frame [m/s²] (zeros when gravity is switched off)
    [3:12]  R_end   rotation J_{n-1} <- end frame, row-major
    [12:15] p_end   origin of the end frame in J_{n-1} [m]
    [15]    1.0 when the armature is used, else 0.0

A single array keeps the kernels' argument lists short (cheap calls from Python) and holds no
Python objects, so every algorithm compiles with numba as it is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armdyn.model.model import Model

ROW = 32


def spatial_inertia_about_origin(mass: float, com: NDArray[np.float64],
                                 inertia_com: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotational inertia about the frame origin: I_c + m(|c|² 1 − c cᵀ) (parallel axis)."""
    c = np.asarray(com, dtype=float)
    return inertia_com + mass * (c @ c * np.eye(3) - np.outer(c, c))


def pack(model: Model) -> NDArray[np.float64]:
    """(n, ROW) packed array of ``model`` (see the module docstring)."""
    n = model.dof
    out = np.zeros((n, ROW))
    for i in range(n):
        out[i, 0:9] = model.placement[i, :3, :3].ravel()
        out[i, 9:12] = model.placement[i, :3, 3]
        out[i, 12:15] = model.axis[i]
        out[i, 15] = float(model.joint_types[i])
        out[i, 16] = model.mass[i]
        out[i, 17:20] = model.mass[i] * model.com[i]
        out[i, 20:29] = spatial_inertia_about_origin(model.mass[i], model.com[i],
                                                     model.inertia[i]).ravel()
        out[i, 29] = model.armature[i]
        out[i, 30] = model.viscous[i]
        out[i, 31] = model.coulomb[i]
    out.setflags(write=False)
    return out


def end_offset(model: Model) -> NDArray[np.float64]:
    """(4, 4) J_{n-1} <- end frame (the last link offset, then the tool)."""
    return np.ascontiguousarray(model.link_offset[-1] @ model.tool)


def pack_extended(model: Model, *, gravity: bool = True, armature: bool = True) -> NDArray[np.float64]:
    """(n + 1, ROW): :func:`pack` plus the row of gravity, end offset and armature switch."""
    n = model.dof
    out = np.zeros((n + 1, ROW))
    out[:n] = pack(model)
    if not armature:
        out[:n, 29] = 0.0
    if gravity:
        out[n, 0:3] = model.gravity
    E = end_offset(model)
    out[n, 3:12] = E[:3, :3].ravel()
    out[n, 12:15] = E[:3, 3]
    out[n, 15] = 1.0 if armature else 0.0
    return out
