"""Forward kinematics: poses of the joint frames, link frames and end frame (thesis §2.1)."""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from armdyn.kinematics._spatial import chain_poses


@njit(cache=True)
def end_pose_kernel(packed, end, q, T):  # pragma: no cover - compiled
    """Write into T (4,4) the pose of the end frame in the base frame.

    Args:
        packed: (n, 32) packed model; end: (4, 4) J_{n-1} <- end frame; q: (n,).
    """
    n = packed.shape[0]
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


@njit(cache=True, parallel=False)
def end_pose_batch_kernel(packed, end, q, T):  # pragma: no cover - compiled
    """Batched :func:`end_pose_kernel`: q (N, n) -> T (N, 4, 4)."""
    for b in prange(q.shape[0]):
        end_pose_kernel(packed, end, q[b], T[b])


def joint_frame_poses(packed: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(n, 4, 4) poses of the joint frames J_i in the base frame."""
    n = packed.shape[0]
    Rw = np.empty((n, 3, 3))
    pw = np.empty((n, 3))
    chain_poses(packed, q, Rw, pw)
    T = np.zeros((n, 4, 4))
    T[:, :3, :3] = Rw
    T[:, :3, 3] = pw
    T[:, 3, 3] = 1.0
    return T
