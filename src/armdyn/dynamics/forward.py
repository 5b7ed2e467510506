"""Forward dynamics q̈ = B(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) by a Cholesky factorisation of the
CRBA mass matrix (Featherstone 2008 §6.5; O(n³), the fastest choice for arms of a few joints)."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from armdyn.dynamics.crba import crba_kernel
from armdyn.dynamics.rnea import rnea_kernel


@njit(cache=True)
def cholesky_solve_inplace(B, x):  # pragma: no cover - compiled
    """Overwrite B (n, n, symmetric positive definite) by its Cholesky factor L (lower) and
    x (n,) by B⁻¹ x. Returns False if B is not positive definite."""
    n = B.shape[0]
    for j in range(n):
        s = B[j, j]
        for k in range(j):
            s -= B[j, k] * B[j, k]
        if s <= 0.0:
            return False
        d = math.sqrt(s)
        B[j, j] = d
        for i in range(j + 1, n):
            s = B[i, j]
            for k in range(j):
                s -= B[i, k] * B[j, k]
            B[i, j] = s / d
    for i in range(n):
        s = x[i]
        for k in range(i):
            s -= B[i, k] * x[k]
        x[i] = s / B[i, i]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for k in range(i + 1, n):
            s -= B[k, i] * x[k]
        x[i] = s / B[i, i]
    return True


@njit(cache=True)
def forward_dynamics_kernel(packed, q, qd, tau, gravity, use_armature, qdd):  # pragma: no cover
    """Write into qdd (n,) the joint accelerations. Returns False if B(q) is singular
    (a chain whose massless links leave a joint with no inertia)."""
    n = packed.shape[0]
    zero = np.zeros(n)
    bias = np.empty(n)
    rnea_kernel(packed, q, qd, zero, gravity, use_armature, bias)
    for i in range(n):
        qdd[i] = tau[i] - bias[i]
    B = np.empty((n, n))
    crba_kernel(packed, q, use_armature, B)
    return cholesky_solve_inplace(B, qdd)


@njit(cache=True, parallel=False)
def forward_dynamics_batch_kernel(packed, q, qd, tau, gravity, use_armature, qdd):  # pragma: no cover
    """Batched :func:`forward_dynamics_kernel`; returns the number of singular states."""
    bad = 0
    for b in prange(q.shape[0]):
        if not forward_dynamics_kernel(packed, q[b], qd[b], tau[b], gravity, use_armature, qdd[b]):
            bad += 1
    return bad
