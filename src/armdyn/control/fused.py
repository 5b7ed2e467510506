"""The task-space inverse dynamics law (thesis eq. 4.11–4.23) as one compiled kernel.

One call does a whole control tick: end pose, Jacobian and J̇q̇ (one kinematic pass), the
position and orientation errors, the resolved acceleration a, y = J⁻¹(a − J̇q̇) (exact,
pseudo- or damped inverse), τ = B(q) y + N(q, q̇) = RNEA(q, q̇, y) and saturation at the
effort limits. :class:`armdyn.control.TaskSpaceInverseDynamics` uses it where it applies
and composes the same law from the Robot's methods otherwise (the tests hold the two equal).

Array layouts (all float64 unless noted):
    ref (24,):  p_d (3) | R_d (9, row-major) | v_d (3) | ω_d (3) | a_d (3) | ω̇_d (3), base frame
    gains (12,) or (12 + 3n,): K_P position (3) | K_D position (3) | K_P orientation (3) |
                K_D orientation (3) [| K_N (n) | D_N (n) | q_posture (n): the null-space posture
                term of a redundant arm, y = z + J⁺(b − J z) = J⁺b + (I − J⁺J) z with
                z = K_N (q_posture − q) − D_N q̇ (pseudo- or damped inverse only)]
    opts (int64, 3,): orientation error (0 axis-angle, 1 quaternion, 2 Euler) |
                      Euler sequence (0 ZYZ, 1 XYZ, 2 ZYX) | inverse (0 exact, 1 pinv, 2 DLS)
    params (4,): DLS ε (σ_min threshold) | DLS λ_max | saturate (1/0) | pinv rcond (relative
                 to σ_max)
    effort (n,): effort limits [N·m]
    out (3n + 19,): τ applied | τ commanded | y | e_p (3) | e_o (3) | ė_p (3) | ė_o (3) | σ_min |
                    a (6): the resolved acceleration [a_p; a_o] before J̇q̇ is taken off
Returns the number of joints saturated, or −1 if τ commanded is not finite (``out`` is filled
either way; the caller then has no usable result, e.g. at an exactly singular J or T(φ)).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from armdyn._jit import kernel

from armdyn.dynamics.rnea import rnea_core
from armdyn.kinematics._spatial import finite_vector
from armdyn.kinematics.so3 import (EULER_CODES, dls_damping, euler_from_rotation,
                                   quaternion_from_rotation, wrap_angle)
from armdyn.kinematics.task_terms import task_terms_core

ORIENTATION_MODES = {"axis_angle": 0, "quaternion": 1, "euler": 2}
INVERSE_CODES = {"inverse": 0, "pinv": 1, "dls": 2}
_AXES = np.array([[2, 1, 2], [0, 1, 2], [2, 1, 0]], dtype=np.int64)


@njit(cache=True)
def _elementary_entry(axis, c, s, r, k):  # pragma: no cover - compiled
    """Entry (r, k) of the elementary rotation about ``axis`` (0 x, 1 y, 2 z) with cosine c
    and sine s (no array)."""
    if axis == 0:
        if r == 0:
            return 1.0 if k == 0 else 0.0
        if k == 0:
            return 0.0
        if r == 1:
            return c if k == 1 else -s
        return s if k == 1 else c
    if axis == 1:
        if r == 1:
            return 1.0 if k == 1 else 0.0
        if k == 1:
            return 0.0
        if r == 0:
            return c if k == 0 else s
        return -s if k == 0 else c
    if r == 2:
        return 1.0 if k == 2 else 0.0
    if k == 2:
        return 0.0
    if r == 0:
        return c if k == 0 else -s
    return s if k == 0 else c


@njit(cache=True)
def euler_rate_terms(phi, phid, seq, T, Td):  # pragma: no cover - compiled
    """T(φ) (ω = T φ̇, base frame) and Ṫ(φ, φ̇) for sequence code seq (intrinsic a-b-c):
    columns e_a, R_a e_b, R_a R_b e_c; their rates are ω_a × (·) with ω_a = e_a φ̇ and
    ω_ab = e_a φ̇ + R_a e_b θ̇. Allocates nothing (it runs four times per tick)."""
    a = _AXES[seq, 0]
    b = _AXES[seq, 1]
    c = _AXES[seq, 2]
    ca = math.cos(phi[0])
    sa = math.sin(phi[0])
    cb = math.cos(phi[1])
    sb = math.sin(phi[1])
    for r in range(3):
        T[r, 0] = 1.0 if r == a else 0.0
        T[r, 1] = _elementary_entry(a, ca, sa, r, b)
        s = 0.0
        for k in range(3):
            s += _elementary_entry(a, ca, sa, r, k) * _elementary_entry(b, cb, sb, k, c)
        T[r, 2] = s
        Td[r, 0] = 0.0
    wa0 = T[0, 0] * phid[0]
    wa1 = T[1, 0] * phid[0]
    wa2 = T[2, 0] * phid[0]
    wab0 = wa0 + T[0, 1] * phid[1]
    wab1 = wa1 + T[1, 1] * phid[1]
    wab2 = wa2 + T[2, 1] * phid[1]
    Td[0, 1] = wa1 * T[2, 1] - wa2 * T[1, 1]
    Td[1, 1] = wa2 * T[0, 1] - wa0 * T[2, 1]
    Td[2, 1] = wa0 * T[1, 1] - wa1 * T[0, 1]
    Td[0, 2] = wab1 * T[2, 2] - wab2 * T[1, 2]
    Td[1, 2] = wab2 * T[0, 2] - wab0 * T[2, 2]
    Td[2, 2] = wab0 * T[1, 2] - wab1 * T[0, 2]


@njit(cache=True)
def _error_rotation_vector(Rd, Re, out, quaternion):  # pragma: no cover - compiled
    """Orientation error of Rd Reᵀ (base frame): its rotation vector (axis·angle, angle in
    [0, π]) or, with ``quaternion``, the vector part of its unit quaternion taken with w ≥ 0."""
    E = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            E[r, c] = Rd[r, 0] * Re[c, 0] + Rd[r, 1] * Re[c, 1] + Rd[r, 2] * Re[c, 2]
    qv = np.empty(4)
    quaternion_from_rotation(E, qv)
    w, x, y, z = qv[0], qv[1], qv[2], qv[3]
    if quaternion:
        out[0] = x
        out[1] = y
        out[2] = z
        return
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-12:
        k = 2.0
    else:
        k = 2.0 * math.atan2(s, w) / s
    out[0] = k * x
    out[1] = k * y
    out[2] = k * z


@njit(cache=True, error_model="numpy")
def lu_solve(A, b):  # pragma: no cover - compiled
    """x with A x = b by Gaussian elimination with partial pivoting (A, b unchanged; small
    square systems). A singular A gives non-finite entries, which the caller sees."""
    n = A.shape[0]
    M = A.copy()
    x = b.copy()
    for k in range(n):
        p = k
        best = abs(M[k, k])
        for i in range(k + 1, n):
            if abs(M[i, k]) > best:
                best = abs(M[i, k])
                p = i
        if p != k:
            for j in range(n):
                M[k, j], M[p, j] = M[p, j], M[k, j]
            x[k], x[p] = x[p], x[k]
        piv = M[k, k]
        for i in range(k + 1, n):
            f = M[i, k] / piv
            if f != 0.0:
                for j in range(k + 1, n):
                    M[i, j] -= f * M[k, j]
                x[i] -= f * x[k]
    for i in range(n - 1, -1, -1):
        s = x[i]
        for j in range(i + 1, n):
            s -= M[i, j] * x[j]
        x[i] = s / M[i, i]
    return x


@njit(cache=True, inline="always")
def _matvec(A, x):  # pragma: no cover - compiled
    """A x for a small matrix (a plain loop: cheaper than a BLAS call at these sizes)."""
    m, n = A.shape
    y = np.empty(m)
    for r in range(m):
        acc = 0.0
        for c in range(n):
            acc += A[r, c] * x[c]
        y[r] = acc
    return y


@njit(cache=True)
def symmetric_eigen(A, lam, U):  # pragma: no cover - compiled
    """Eigenvalues lam (m,), ascending, and orthonormal eigenvectors U (m, m) (columns) of the
    symmetric matrix A (m, m) by cyclic Jacobi rotations (A is not changed). Plain loops:
    cheap to compile and, for the m ≤ 6 of a task Jacobian, as fast as LAPACK."""
    m = A.shape[0]
    D = A.copy()
    for r in range(m):
        for c in range(m):
            U[r, c] = 1.0 if r == c else 0.0
    for _sweep in range(64):
        off = 0.0
        scale = 0.0
        for r in range(m):
            scale += D[r, r] * D[r, r]
            for c in range(r + 1, m):
                off += D[r, c] * D[r, c]
        if off <= 1e-34 * scale or off == 0.0:
            break
        for p in range(m - 1):
            for q in range(p + 1, m):
                apq = D[p, q]
                if apq == 0.0:
                    continue
                theta = (D[q, q] - D[p, p]) / (2.0 * apq)
                t = (1.0 if theta >= 0.0 else -1.0) / (abs(theta) + math.sqrt(theta * theta + 1.0))
                c = 1.0 / math.sqrt(t * t + 1.0)
                sn = t * c
                for k in range(m):
                    dkp = D[k, p]
                    dkq = D[k, q]
                    D[k, p] = c * dkp - sn * dkq
                    D[k, q] = sn * dkp + c * dkq
                for k in range(m):
                    dpk = D[p, k]
                    dqk = D[q, k]
                    D[p, k] = c * dpk - sn * dqk
                    D[q, k] = sn * dpk + c * dqk
                for k in range(m):
                    ukp = U[k, p]
                    ukq = U[k, q]
                    U[k, p] = c * ukp - sn * ukq
                    U[k, q] = sn * ukp + c * ukq
    for k in range(m):
        lam[k] = D[k, k]
    # ascending order (insertion sort, columns of U with them)
    for k in range(1, m):
        j = k
        while j > 0 and lam[j - 1] > lam[j]:
            lam[j - 1], lam[j] = lam[j], lam[j - 1]
            for r in range(m):
                U[r, j - 1], U[r, j] = U[r, j], U[r, j - 1]
            j -= 1


@njit(cache=True, error_model="numpy")
def _solve_task(J, b, mode, eps, lam_max, rcond, y, eigen):  # pragma: no cover - compiled
    """y from J y ≈ b (J (m, n), m <= n): exact (LU, square J), pinv (J⁺ b, singular values
    at or below rcond·σ_max treated as zero) or DLS y = Jᵀ(JJᵀ + λ²I)⁻¹b with
    λ² = λ_max²(1 − (σ_min/ε)²) when σ_min < ε, else 0 (σ from the eigenvalues of JJᵀ).
    Returns σ_min (NaN if not computed). ``eigen`` None compiles the exact inverse alone
    (:func:`tsid_core`)."""
    m, n = J.shape
    if eigen is None or mode == 0:
        x = lu_solve(J, b)
        for k in range(n):
            y[k] = x[k]
        return np.nan
    A = np.empty((m, m))
    for r in range(m):
        for c in range(r, m):
            acc = 0.0
            for k in range(n):
                acc += J[r, k] * J[c, k]
            A[r, c] = acc
            A[c, r] = acc
    lam = np.empty(m)
    U = np.empty((m, m))
    symmetric_eigen(A, lam, U)
    sigma = math.sqrt(max(lam[0], 0.0))
    smax = math.sqrt(max(lam[m - 1], 0.0))
    if mode == 1 and not (sigma > rcond * smax):
        # rank-deficient within rcond: J⁺ b = Jᵀ U Λ⁺ Uᵀ b over the kept eigenpairs of JJᵀ
        c = np.empty(m)
        x = np.empty(m)
        for k in range(m):
            acc = 0.0
            for r in range(m):
                acc += U[r, k] * b[r]
            s = math.sqrt(max(lam[k], 0.0))
            c[k] = acc / lam[k] if s > rcond * smax else 0.0
        for r in range(m):
            acc = 0.0
            for k in range(m):
                acc += U[r, k] * c[k]
            x[r] = acc
    else:
        if mode == 2 and sigma < eps:
            lam2 = dls_damping(sigma, eps, lam_max)
            for k in range(m):
                A[k, k] += lam2
        x = lu_solve(A, b)
    for k in range(n):
        acc = 0.0
        for r in range(m):
            acc += J[r, k] * x[r]
        y[k] = acc
    return sigma


@kernel("int64(float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[::1], "
      "int64[::1], float64[::1], float64[::1], float64[::1])")
def tsid_tick(packed, q, qd, ref, gains, opts, params, effort, out):  # pragma: no cover
    """One task-space inverse dynamics tick (see the module docstring for the layouts), with
    the code of every option compiled in (:func:`tsid_core`)."""
    return tsid_core(packed, q, qd, ref, gains, opts, params, effort, out, 0, 0, 0)


def variant_of(opts: np.ndarray) -> tuple[int | None, int | None, int | None]:
    """The ``euler``, ``vector``, ``eigen`` arguments of :func:`tsid_core` for a controller
    whose options are ``opts``: 0 for the code its options use, None for the rest, so that
    a run compiles only the law it runs (the first ``armdyn run circle`` compiles neither
    the rotation-vector errors nor the eigen-decomposition inverses)."""
    mode, inverse = int(opts[0]), int(opts[2])
    return (0 if mode == 2 else None, None if mode == 2 else 0, None if inverse == 0 else 0)


@njit(cache=True)
def tsid_core(packed, q, qd, ref, gains, opts, params, effort, out, euler, vector,
              eigen):  # pragma: no cover - compiled
    """:func:`tsid_tick`, with markers that leave the code of unused options out at compile
    time (numba drops a branch on ``x is None`` when the argument x is None): ``euler`` None
    leaves out the Euler-angle errors (opts[0] = 2), ``vector`` None the rotation-vector
    errors (axis-angle, quaternion: opts[0] = 0, 1), ``eigen`` None the pseudo- and damped
    inverses (opts[2] = 1, 2); any other value (0) keeps that code. Returns −1 (no usable
    result, as for a non-finite command) for options the variant was compiled without;
    :func:`variant_of` gives the markers of a controller's options."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n) and finite_vector(ref, 24)
            and out.shape[0] == 3 * n + 19 and effort.shape[0] == n
            and (gains.shape[0] == 12 or gains.shape[0] == 12 + 3 * n)
            and opts.shape[0] == 3 and params.shape[0] == 4):
        raise ValueError("tsid_tick: bad input")
    mode = opts[0]
    if ((euler is None and mode == 2) or (vector is None and mode != 2)
            or (eigen is None and opts[2] != 0)):
        return -1
    T = np.empty((4, 4))
    J = np.empty((6, n))
    jdqd = np.empty(6)
    task_terms_core(packed, q, qd, T, J, jdqd)
    Rd = np.empty((3, 3))
    for r in range(3):
        for c in range(3):
            Rd[r, c] = ref[3 + 3 * r + c]
    v = _matvec(J, qd)
    a = np.empty(6)
    ep = out[3 * n:3 * n + 3]
    eo = out[3 * n + 3:3 * n + 6]
    dep = out[3 * n + 6:3 * n + 9]
    deo = out[3 * n + 9:3 * n + 12]
    for k in range(3):
        ep[k] = ref[k] - T[k, 3]
        dep[k] = ref[12 + k] - v[k]
        a[k] = ref[18 + k] + gains[3 + k] * dep[k] + gains[k] * ep[k]
    if euler is not None and mode == 2:
        seq = opts[1]
        vecs = np.zeros((4, 3))             # φ, φ_d, a zero rate, u (one allocation)
        phe = vecs[0]
        phd = vecs[1]
        zero = vecs[2]
        u = vecs[3]
        euler_from_rotation(T, seq, phe)    # reads the rotation block T[:3, :3]
        euler_from_rotation(Rd, seq, phd)
        mats = np.empty((4, 3, 3))          # T(φ), Ṫ(φ, φ̇), T(φ_d), Ṫ(φ_d, φ̇_d)
        Te = mats[0]
        Tde = mats[1]
        Td = mats[2]
        Tdd = mats[3]
        euler_rate_terms(phe, zero, seq, Te, Tde)
        euler_rate_terms(phd, zero, seq, Td, Tdd)
        phed = lu_solve(Te, v[3:6])         # lu_solve copies its inputs
        phdd = lu_solve(Td, ref[15:18])
        euler_rate_terms(phe, phed, seq, Te, Tde)
        euler_rate_terms(phd, phdd, seq, Td, Tdd)
        rhs = _matvec(Tdd, phdd)             # element loops, no array expressions: those
        for k in range(3):                   # compile numba's shape-error machinery
            rhs[k] = ref[21 + k] - rhs[k]
        phddd = lu_solve(Td, rhs)
        for k in range(3):
            eo[k] = wrap_angle(phd[k] - phe[k])
            deo[k] = phdd[k] - phed[k]
            u[k] = phddd[k] + gains[9 + k] * deo[k] + gains[6 + k] * eo[k]
        ao = _matvec(Te, u)
        ao2 = _matvec(Tde, phed)
        for k in range(3):
            a[3 + k] = ao[k] + ao2[k]
    elif vector is not None:
        _error_rotation_vector(Rd, np.ascontiguousarray(T[:3, :3]), eo, mode == 1)
        for k in range(3):
            deo[k] = ref[15 + k] - v[3 + k]
            a[3 + k] = ref[21 + k] + gains[9 + k] * deo[k] + gains[6 + k] * eo[k]
    for k in range(6):
        out[3 * n + 13 + k] = a[k]
        a[k] -= jdqd[k]
    y = out[2 * n:3 * n]
    posture = gains.shape[0] == 12 + 3 * n
    if posture:
        if opts[2] == 0:        # the exact inverse of a square J leaves no null space
            return -1
        # the posture term z in the null space: y = z + J⁺(b − J z), one solve
        z = np.empty(n)
        for i in range(n):
            z[i] = gains[12 + i] * (gains[12 + 2 * n + i] - q[i]) - gains[12 + n + i] * qd[i]
        for r in range(6):
            acc = 0.0
            for i in range(n):
                acc += J[r, i] * z[i]
            a[r] -= acc
    out[3 * n + 12] = _solve_task(J, a, opts[2], params[0], params[1], params[3], y, eigen)
    if posture:
        for i in range(n):
            y[i] += z[i]
    tau_cmd = out[n:2 * n]
    rnea_core(packed, q, qd, y, tau_cmd)
    saturated = 0
    total = 0.0
    for i in range(n):
        t = tau_cmd[i]
        total += t
        if params[2] != 0.0 and t > effort[i]:
            t = effort[i]
            saturated += 1
        elif params[2] != 0.0 and t < -effort[i]:
            t = -effort[i]
            saturated += 1
        out[i] = t
    if not math.isfinite(total):
        return -1
    return saturated
