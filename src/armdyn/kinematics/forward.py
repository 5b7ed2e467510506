"""Forward kinematics: poses of the joint frames, link frames and end frame (thesis §2.1)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel

from armdyn.kinematics._spatial import chain_poses, end_offset_of, finite_batch, finite_vector


@njit(cache=True)
def end_pose_core(packed, q, T):  # pragma: no cover - compiled
    """Write into T (4,4) the pose of the end frame in the base frame.

    Args:
        packed: (n + 1, 32) extended packed model; q: (n,).
    """
    n = packed.shape[0] - 1
    end = np.empty((4, 4))
    end_offset_of(packed, end)
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    chain_poses(packed, q, Rw, pw)
    R = Rw[n - 1]
    p = pw[n - 1]
    for r in range(3):
        for c in range(3):
            T[r, c] = R[r, 0] * end[0, c] + R[r, 1] * end[1, c] + R[r, 2] * end[2, c]
        T[r, 3] = p[r] + R[r, 0] * end[0, 3] + R[r, 1] * end[1, 3] + R[r, 2] * end[2, 3]
        T[3, r] = 0.0
    T[3, 3] = 1.0


@kernel("void(float64[:, ::1], float64[::1], float64[:, ::1])")
def end_pose(packed, q, T):  # pragma: no cover - compiled
    """Write into T (4, 4) the end-frame pose; raises ValueError on a wrong length or a
    non-finite value."""
    if not finite_vector(q, packed.shape[0] - 1):
        raise ValueError("forward_kinematics: bad input")
    end_pose_core(packed, q, T)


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
