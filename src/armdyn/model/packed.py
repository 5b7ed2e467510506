"""The model packed into one float64 array per joint, the form the compiled kernels read.

Row i (length ``ROW``) of ``pack(model)`` holds, for joint i, in joint frame J_i, at the
column offsets named below (module-level integers: numba folds them into the machine code):

    ROT      [0:9]   R_pre   rotation J_{i-1} <- J_i at q = 0, row-major
    POS      [9:12]  p_pre   origin of J_i in J_{i-1} at q = 0 [m]
    AXIS     [12:15] axis    unit joint axis in J_i
    JTYPE    [15]    type    0 revolute, 1 prismatic
    MASS     [16]    m       link mass [kg]
    H        [17:20] h       first moment of mass m·c about the J_i origin [kg·m]
    IBAR     [20:29] Ibar    rotational inertia about the J_i origin, row-major [kg·m²]
    ARMATURE [29]    armature [kg·m²] (zero in the model packed without armature)

MASS, H and IBAR are adjacent: columns MASS:MASS + INERTIA_WIDTH are (m, h, Ī) in that order.

``pack_extended`` appends one row with what the kernels need beyond the joints:

    GRAVITY  [0:3]   gravity in the base frame [m/s²] (zeros when gravity is switched off)
    END_ROT  [3:12]  R_end   rotation J_{n-1} <- end frame, row-major
    END_POS  [12:15] p_end   origin of the end frame in J_{n-1} [m]

:func:`pack_extended` is the only writer; the kernels read the columns by these names;
:attr:`armdyn.Robot.packed` gives callers above ``Robot`` a read-only view (take a writable
copy, ``robot.packed.copy()``, once per run to pass it to a kernel). A single array
keeps the kernels' argument lists short (cheap calls from Python) and holds no Python objects,
so every algorithm compiles with numba as it is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armdyn.model.model import Model

# joint rows
ROT = 0
POS = 9
AXIS = 12
JTYPE = 15
MASS = 16
H = 17
IBAR = 20
ARMATURE = 29
ROW = 30
INERTIA_WIDTH = 13
# the extended row
GRAVITY = 0
END_ROT = 3
END_POS = 12

def spatial_inertia_about_origin(mass: float, com: NDArray[np.float64],
                                 inertia_com: NDArray[np.float64]) -> NDArray[np.float64]:
    """Rotational inertia about the frame origin: I_c + m(|c|² 1 − c cᵀ) (parallel axis)."""
    c = np.asarray(com, dtype=float)
    return inertia_com + mass * (c @ c * np.eye(3) - np.outer(c, c))


def pack(model: Model, *, armature: bool = True) -> NDArray[np.float64]:
    """(n, ROW) packed joint rows of ``model`` (see the module docstring)."""
    n = model.dof
    out = np.zeros((n, ROW))
    for i in range(n):
        out[i, ROT:ROT + 9] = model.placement[i, :3, :3].ravel()
        out[i, POS:POS + 3] = model.placement[i, :3, 3]
        out[i, AXIS:AXIS + 3] = model.axis[i]
        out[i, JTYPE] = float(model.joint_types[i])
        out[i, MASS] = model.mass[i]
        out[i, H:H + 3] = model.mass[i] * model.com[i]
        out[i, IBAR:IBAR + 9] = spatial_inertia_about_origin(model.mass[i], model.com[i],
                                                            model.inertia[i]).ravel()
        out[i, ARMATURE] = model.armature[i] if armature else 0.0
    return out


def end_offset(model: Model) -> NDArray[np.float64]:
    """(4, 4) J_{n-1} <- end frame (the last link offset, then the tool)."""
    return np.ascontiguousarray(model.link_offset[-1] @ model.tool)


def pack_extended(model: Model, *, gravity: bool = True, armature: bool = True) -> NDArray[np.float64]:
    """(n + 1, ROW): :func:`pack` plus the row of gravity and end offset.

    Writable, because the kernels' signatures take C-contiguous writable float64 arrays (the
    fastest dispatch); :attr:`armdyn.Robot.packed` hands out a read-only view."""
    n = model.dof
    out = np.zeros((n + 1, ROW))
    out[:n] = pack(model, armature=armature)
    if gravity:
        out[n, GRAVITY:GRAVITY + 3] = model.gravity
    E = end_offset(model)
    out[n, END_ROT:END_ROT + 9] = E[:3, :3].ravel()
    out[n, END_POS:END_POS + 3] = E[:3, 3]
    return out
