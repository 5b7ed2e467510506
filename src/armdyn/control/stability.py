"""Stability of the sampled-data PD loop in closed form (docs/stability.md).

With the exact model, task-space inverse dynamics turns each task direction into a double
integrator ë = u, driven by the PD law u_k = -KP e_k - KD ė_k on the state measured at the
controller's tick k. The simulator (:mod:`armdyn.sim.loop`) applies that command after the
latency rounded to whole physics steps, L = round(delay / h) with h = 1 / physics rate, holds it
until the next command arrives (zero-order hold), and integrates the plant step by step with the
torque of each step constant. With m = physics / control physics steps per period T = m h and
L = p m + r (0 <= r < m), period k applies u_{k-p-1} for its first r steps and u_{k-p} for the
other m - r.

Over s steps of a constant input u, the plant moves by Δė = s h u and Δe = s h ė + c(s) u with
c(s) = h² (s²/2 + κ s): κ = 0 for RK4 (exact for a double integrator under a held input) and
κ = 1/2 for semi-implicit Euler (ė first, then e with the new ė). The one-period map
x_{k+1} = A x_k of the state x_k = [e_k, ė_k, u_{k-1}, ..., u_{k-p-1}] (the delay line) is then
linear, and the loop is asymptotically stable iff its spectral radius is below 1.

Everything here is vectorised over cells of (KP, KD, control rate, delay): arrays broadcast
against each other. Units: KP in 1/s², KD in 1/s, rates in Hz, delays in s.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["INTEGRATOR_KAPPA", "MARGINAL", "is_stable", "delay_steps", "steps_per_period", "period_map",
           "characteristic_polynomial", "spectral_radius"]

FloatArray = NDArray[np.float64]
IntArray = NDArray[np.int64]

#: c(s) = h² (s²/2 + κ s) per integrator (see the module docstring)
INTEGRATOR_KAPPA = {"rk4": 0.0, "semi_implicit": 0.5}
#: a spectral radius within this of 1 is marginal, not stable (e.g. KD T = 2 without delay,
#: an eigenvalue at -1 that rounding puts a hair inside the unit circle)
MARGINAL = 1e-9


def is_stable(rho: ArrayLike) -> NDArray[np.bool_]:
    """Asymptotically stable: spectral radius below 1 - :data:`MARGINAL`."""
    return np.asarray(rho) < 1.0 - MARGINAL


def steps_per_period(control_hz: ArrayLike, physics_hz: float) -> IntArray:
    """Physics steps per controller period, as the simulator counts them; ValueError naming
    ``control_hz`` where the physics rate is not a whole multiple of it."""
    rate = np.asarray(control_hz, dtype=np.float64)
    if not np.all(np.isfinite(rate)) or np.any(rate <= 0):
        raise ValueError("control_hz: must be finite and > 0")
    if not (np.isfinite(physics_hz) and physics_hz > 0):
        raise ValueError(f"physics_hz: must be finite and > 0, got {physics_hz!r}")
    ratio = physics_hz / rate
    m = np.rint(ratio)
    bad = (ratio < 1.0 - 1e-9) | (np.abs(ratio - m) > 1e-9 * np.maximum(1.0, ratio))
    if np.any(bad):
        r = float(np.ravel(rate)[np.flatnonzero(np.ravel(bad))[0]])
        raise ValueError(f"control_hz: physics_hz / control_hz must be a whole number of physics "
                         f"steps per period; got {physics_hz:g} / {r:g}")
    return m.astype(np.int64)


def delay_steps(delay_s: ArrayLike, physics_hz: float) -> IntArray:
    """The latency in whole physics steps, rounded as :mod:`armdyn.sim.loop` rounds it."""
    d = np.asarray(delay_s, dtype=np.float64)
    if not np.all(np.isfinite(d)) or np.any(d < 0):
        raise ValueError("delay_s: must be finite and >= 0")
    return np.rint(d / (1.0 / physics_hz)).astype(np.int64)


def _segments(m: IntArray, L: IntArray, h: float, kappa: float):  # noqa: ANN202
    """Per cell: p (whole periods of delay), and τ1, τ2, c1, c2 of the two held inputs of a
    period (u_{k-p-1} for r = L mod m steps, then u_{k-p} for m - r steps)."""
    p = L // m
    s1 = (L - p * m).astype(np.float64)
    s2 = m.astype(np.float64) - s1

    def c(s: FloatArray) -> FloatArray:
        return h * h * (0.5 * s * s + kappa * s)

    tau1, tau2 = s1 * h, s2 * h
    c1 = c(s1) + tau1 * tau2          # the first input keeps acting on e through ė
    c2 = c(s2)
    return p, tau1, tau2, c1, c2


def _cells(kp: ArrayLike, kd: ArrayLike, control_hz: ArrayLike, delay_s: ArrayLike,
           physics_hz: float, integrator: str):  # noqa: ANN202
    if integrator not in INTEGRATOR_KAPPA:
        raise ValueError(f"integrator: must be one of {', '.join(INTEGRATOR_KAPPA)}; "
                         f"got {integrator!r}")
    KP, KD, R, D = np.broadcast_arrays(*(np.asarray(a, dtype=np.float64)
                                         for a in (kp, kd, control_hz, delay_s)))
    for name, a in (("kp", KP), ("kd", KD)):
        if not np.all(np.isfinite(a)) or np.any(a < 0):
            raise ValueError(f"{name}: must be finite and >= 0")
    m = steps_per_period(R, physics_hz)
    L = delay_steps(D, physics_hz)
    h = 1.0 / physics_hz
    return KP, KD, m, L, h, INTEGRATOR_KAPPA[integrator]


def period_map(kp: float, kd: float, control_hz: float, delay_s: float, *,
               physics_hz: float = 1000.0, integrator: str = "rk4") -> FloatArray:
    """The one-period map A of one cell: x_{k+1} = A x_k with x = [e, ė, u_{k-1}, ...,
    u_{k-p-1}] ((p + 3) x (p + 3), p the whole periods of delay)."""
    KP, KD, m, L, h, kappa = _cells(kp, kd, control_hz, delay_s, physics_hz, integrator)
    if KP.ndim:
        raise ValueError("period_map: one cell at a time (scalars); spectral_radius takes arrays")
    p, tau1, tau2, c1, c2 = _segments(m, L, h, kappa)
    return _maps(np.array([float(KP)]), np.array([float(KD)]), np.array([m * h]),
                 tau1.reshape(1), tau2.reshape(1), c1.reshape(1), c2.reshape(1), int(p))[0]


def _maps(KP: FloatArray, KD: FloatArray, T: FloatArray, tau1: FloatArray, tau2: FloatArray,
          c1: FloatArray, c2: FloatArray, p: int) -> FloatArray:
    """(N, p + 3, p + 3) one-period maps of N cells sharing p."""
    N, n = KP.size, p + 3
    A = np.zeros((N, n, n))
    g = np.zeros((N, n))                 # u_k = g · x_k
    g[:, 0], g[:, 1] = -KP, -KD
    a_row = np.zeros((N, n))             # u_{k-p-1} = a_row · x_k: the delay line's end
    a_row[:, n - 1] = 1.0
    b_row = g if p == 0 else np.zeros((N, n))    # u_{k-p}
    if p > 0:
        b_row[:, 1 + p] = 1.0
    A[:, 0, 0] = 1.0
    A[:, 0, 1] = T
    A[:, 1, 1] = 1.0
    A[:, 0] += c1[:, None] * a_row + c2[:, None] * b_row
    A[:, 1] += tau1[:, None] * a_row + tau2[:, None] * b_row
    A[:, 2] = g
    for j in range(3, n):
        A[:, j, j - 1] = 1.0
    return A


def characteristic_polynomial(kp: float, kd: float, control_hz: float, delay_s: float, *,
                              physics_hz: float = 1000.0, integrator: str = "rk4") -> FloatArray:
    """Coefficients (highest power first, degree p + 3) of det(z I - A) of one cell:
    z^{p+1} (z - 1)² + KP [T (τ1 + τ2 z) + (z - 1)(c1 + c2 z)] + KD (z - 1)(τ1 + τ2 z)."""
    KP, KD, m, L, h, kappa = _cells(kp, kd, control_hz, delay_s, physics_hz, integrator)
    if KP.ndim:
        raise ValueError("characteristic_polynomial: one cell at a time (scalars)")
    p, tau1, tau2, c1, c2 = (float(x) for x in _segments(m, L, h, kappa))
    kp_, kd_, T = float(KP), float(KD), float(m) * h
    coef = np.zeros(int(p) + 4)
    coef[:3] = (1.0, -2.0, 1.0)
    coef[-3] += kp_ * c2 + kd_ * tau2
    coef[-2] += kp_ * (T * tau2 + c1 - c2) + kd_ * (tau1 - tau2)
    coef[-1] += kp_ * (T * tau1 - c1) - kd_ * tau1
    return coef


def spectral_radius(kp: ArrayLike, kd: ArrayLike, control_hz: ArrayLike, delay_s: ArrayLike,
                    *, physics_hz: float = 1000.0, integrator: str = "rk4") -> FloatArray:
    """Spectral radius of the one-period map of every cell (the arguments broadcast); the loop
    is stable where it is < 1. ValueError naming a bad argument."""
    KP, KD, m, L, h, kappa = _cells(kp, kd, control_hz, delay_s, physics_hz, integrator)
    p, tau1, tau2, c1, c2 = _segments(m, L, h, kappa)
    T = m * h
    flat = [np.ravel(a) for a in (KP, KD, T, tau1, tau2, c1, c2, p)]
    res = np.empty(KP.size)
    for pp in np.unique(flat[7]):
        sel = flat[7] == pp
        A = _maps(*(a[sel] for a in flat[:7]), int(pp))
        res[sel] = np.abs(np.linalg.eigvals(A)).max(axis=1)
    return res.reshape(KP.shape)
