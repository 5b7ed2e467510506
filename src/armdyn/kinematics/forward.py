"""Forward kinematics: poses of the joint frames, link frames and end frame (thesis §2.1)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel
from armdyn.model.packed import END_POS, END_ROT

from armdyn.kinematics._spatial import (chain_poses, compose, finite_batch, finite_matrix,
                                        finite_vector)


@njit(cache=True, inline="always")
def end_pose_scalars(packed, q):  # pragma: no cover - compiled
    """The end-frame pose in the base frame as a 12-tuple (R row-major, then p), computed
    with the running pose in scalars (no arrays)."""
    n = packed.shape[0] - 1
    A00 = A11 = A22 = 1.0
    A01 = A02 = A10 = A12 = A20 = A21 = 0.0
    t0 = t1 = t2 = 0.0
    for i in range(n):
        A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2 = compose(
            A00, A01, A02, A10, A11, A12, A20, A21, A22, t0, t1, t2, packed, i, q[i])
    # the end offset, stored in the extended row like a fixed joint's R_pre, p_pre
    E = packed[n]
    e00, e01, e02, e10, e11, e12, e20, e21, e22 = E[END_ROT], E[END_ROT + 1], E[END_ROT + 2], E[END_ROT + 3], E[END_ROT + 4], E[END_ROT + 5], E[END_ROT + 6], E[END_ROT + 7], E[END_ROT + 8]
    e0, e1, e2 = E[END_POS], E[END_POS + 1], E[END_POS + 2]
    return (A00 * e00 + A01 * e10 + A02 * e20, A00 * e01 + A01 * e11 + A02 * e21,
            A00 * e02 + A01 * e12 + A02 * e22,
            A10 * e00 + A11 * e10 + A12 * e20, A10 * e01 + A11 * e11 + A12 * e21,
            A10 * e02 + A11 * e12 + A12 * e22,
            A20 * e00 + A21 * e10 + A22 * e20, A20 * e01 + A21 * e11 + A22 * e21,
            A20 * e02 + A21 * e12 + A22 * e22,
            t0 + A00 * e0 + A01 * e1 + A02 * e2,
            t1 + A10 * e0 + A11 * e1 + A12 * e2,
            t2 + A20 * e0 + A21 * e1 + A22 * e2)


@njit(cache=True)
def end_pose_core(packed, q, T):  # pragma: no cover - compiled
    """Write into T (4,4) the pose of the end frame in the base frame.

    Args:
        packed: (n + 1, ROW) extended packed model; q: (n,).
    """
    (T[0, 0], T[0, 1], T[0, 2], T[1, 0], T[1, 1], T[1, 2], T[2, 0], T[2, 1], T[2, 2],
     T[0, 3], T[1, 3], T[2, 3]) = end_pose_scalars(packed, q)
    T[3, 0] = 0.0
    T[3, 1] = 0.0
    T[3, 2] = 0.0
    T[3, 3] = 1.0


@kernel("void(float64[:, ::1], float64[::1], float64[:, ::1])", nrt=False)
def end_pose(packed, q, T):  # pragma: no cover - compiled
    """Write into T (4, 4) the end-frame pose; raises ValueError on a wrong length or a
    non-finite value."""
    if not (finite_vector(q, packed.shape[0] - 1) and T.shape[0] == 4 and T.shape[1] == 4):
        raise ValueError("forward_kinematics: bad input")
    end_pose_core(packed, q, T)
    if not finite_matrix(T):
        raise ValueError("forward_kinematics: result not finite")


@kernel("float64[:, :, ::1](float64[:, ::1], float64[:, ::1])", parallel=True)
def end_pose_batch(packed, q):  # pragma: no cover - compiled
    """(N, 4, 4) end-frame poses for q (N, n)."""
    if not finite_batch(q, packed.shape[0] - 1):
        raise ValueError("forward_kinematics: bad input")
    T = np.empty((q.shape[0], 4, 4))
    for b in prange(q.shape[0]):
        end_pose_core(packed, q[b], T[b])
    return T


def joint_frame_poses(packed: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(n, 4, 4) poses of the joint frames J_i in the base frame (extended packed model)."""
    n = packed.shape[0] - 1
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    chain_poses(packed, q, Rw, pw)
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = Rw
    T[:, :3, 3] = pw
    T[:, 3, 3] = 1.0
    return T
