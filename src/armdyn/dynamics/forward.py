"""Forward dynamics q̈ = B(q)⁻¹ (τ − C(q, q̇) q̇ − g(q)) by a Cholesky factorisation of the
CRBA mass matrix (Featherstone 2008 §6.5; O(n³)).

The engine of ``Robot.forward_dynamics`` and of the simulator is the articulated-body
algorithm (:mod:`armdyn.dynamics.aba`, O(n): about as fast at 6 joints, 1.2x at 12, 3x at 48);
this path stays as its independent cross-check and for the simulator's locked-joint solve."""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from armdyn._jit import kernel

from armdyn.dynamics.crba import crba_core
from armdyn.dynamics.rnea import rnea_core
from armdyn.kinematics._spatial import finite_states3, finite_vector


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
def forward_dynamics_core(packed, q, qd, tau, qdd):  # pragma: no cover - compiled
    """Write into qdd (n,) the joint accelerations (extended packed model, no input checks).
    Returns False if B(q) is singular (a joint that moves no mass or inertia)."""
    n = packed.shape[0] - 1
    zero = np.zeros(n)
    rnea_core(packed, q, qd, zero, qdd)
    for i in range(n):
        qdd[i] = tau[i] - qdd[i]
    B = np.empty((n, n))
    crba_core(packed, q, B)
    return cholesky_solve_inplace(B, qdd)


_SIG1 = "boolean(float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1])"
_SIG2 = ("Tuple((float64[:, ::1], boolean))"
         "(float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1])")


@kernel(_SIG1)
def forward_dynamics(packed, q, qd, tau, qdd):  # pragma: no cover - compiled
    """Write into qdd (n,) the accelerations for one state; returns False if B(q) is
    singular. Raises ValueError on a wrong length or a non-finite input."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n) and finite_vector(tau, n)
            and qdd.shape[0] == n):
        raise ValueError("forward_dynamics: bad input")
    return forward_dynamics_core(packed, q, qd, tau, qdd)


@kernel(_SIG2, parallel=True)
def forward_dynamics_batch(packed, q, qd, tau):  # pragma: no cover - compiled
    """((N, n) q̈, ok) for a batch; ok is False if any B(q) is singular."""
    n = packed.shape[0] - 1
    N = q.shape[0]
    if not finite_states3(n, q, qd, tau):
        raise ValueError("forward_dynamics: bad input")
    qdd = np.empty((N, n))
    good = np.empty(N, dtype=np.bool_)
    for b in prange(N):
        good[b] = forward_dynamics_core(packed, q[b], qd[b], tau[b], qdd[b])
    return qdd, good.all()
