"""The dynamics regressor: the inverse dynamics are linear in the inertial parameters,

    τ = Y(q, q̇, q̈) π  (+ armature · q̈, which is not an inertial parameter),

with π the stacked 10 standard parameters of every link (Khalil & Dombre 2004 §9.3; Atkeson,
An & Hollerbach 1986). Link i's parameters are taken in its joint frame J_i (the frame the
packed model keeps them in, see :mod:`armdyn.model.packed`), in Pinocchio's order::

    π_i = [m, m c_x, m c_y, m c_z, I_xx, I_xy, I_yy, I_xz, I_yz, I_zz]   (PARAMS)

m [kg], m·c the first moment of mass about the J_i origin [kg·m], I the rotational inertia
about the J_i origin with J_i's axes [kg·m²] (I = I_c + m(|c|²1 − c cᵀ)).

Per link, with the body-frame angular velocity ω, angular acceleration ω̇ and classical linear
acceleration a of the frame origin (gravity entering as a base acceleration −g), the wrench the
body needs is linear in π_i (:func:`body_regressor`, 6 x 10):

    f = m a + ω̇ × h + ω × (ω × h)
    μ = I ω̇ + ω × (I ω) + h × a

and joint j's torque is the sum over the links i ≥ j of those wrenches moved to J_j, projected
on joint j's axis (angular part for a revolute joint, linear part for a prismatic one).

:func:`joint_torque_regressor` is the compiled kernel (O(n²)); the payload regressor
(:func:`payload_regressor`) maps a payload's own parameters about the end frame onto the last
link's columns; :func:`base_parameters` finds the identifiable combinations of π by QR with
column pivoting on stacked regressors.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit, prange
from numpy.typing import ArrayLike, NDArray

from armdyn import _checks
from armdyn._jit import kernel
from armdyn.kinematics._spatial import finite_states3, finite_vector, joint_rp
from armdyn.model.model import Model
from armdyn.model.packed import end_offset, pack_extended

FloatArray = NDArray[np.float64]

__all__ = ["PARAMS", "N_PARAMS", "BaseParameters", "base_parameters", "body_regressor",
           "end_frame_parameters", "inertial_parameters", "joint_torque_regressor",
           "joint_torque_regressor_batch", "parameters_from", "payload_regressor",
           "regressor_packed", "shift_parameters", "shift_matrix"]

#: the names of one link's 10 parameters, in the regressor's column order
PARAMS = ("m", "mc_x", "mc_y", "mc_z", "I_xx", "I_xy", "I_yy", "I_xz", "I_yz", "I_zz")
N_PARAMS = 10
# positions of the inertia entries in PARAMS
_IXX, _IXY, _IYY, _IXZ, _IYZ, _IZZ = 4, 5, 6, 7, 8, 9


# ---------------------------------------------------------------------------------------------
# compiled kernel
# ---------------------------------------------------------------------------------------------

@njit(cache=True, inline="always")
def _body_columns(w, wd, a, A):  # pragma: no cover - compiled
    """Fill A (6, 10) with the body regressor of (ω, ω̇, a) (see the module docstring)."""
    for r in range(6):
        for c in range(10):
            A[r, c] = 0.0
    # f: m a
    A[0, 0] = a[0]
    A[1, 0] = a[1]
    A[2, 0] = a[2]
    # f: ([ω̇×] + [ω×][ω×]) h
    w0, w1, w2 = w[0], w[1], w[2]
    d0, d1, d2 = wd[0], wd[1], wd[2]
    A[0, 1] = -(w1 * w1 + w2 * w2)
    A[0, 2] = -d2 + w0 * w1
    A[0, 3] = d1 + w0 * w2
    A[1, 1] = d2 + w0 * w1
    A[1, 2] = -(w0 * w0 + w2 * w2)
    A[1, 3] = -d0 + w1 * w2
    A[2, 1] = -d1 + w0 * w2
    A[2, 2] = d0 + w1 * w2
    A[2, 3] = -(w0 * w0 + w1 * w1)
    # μ: h × a = −[a×] h
    A[3, 2] = a[2]
    A[3, 3] = -a[1]
    A[4, 1] = -a[2]
    A[4, 3] = a[0]
    A[5, 1] = a[1]
    A[5, 2] = -a[0]
    # μ: I ω̇ + ω × (I ω) = (L(ω̇) + [ω×] L(ω)) ι, L(v) ι = I v
    # L(ω) rows: [w0, w1, 0, w2, 0, 0], [0, w0, w1, 0, w2, 0], [0, 0, 0, w0, w1, w2]
    A[3, 4] = d0
    A[3, 5] = d1
    A[3, 7] = d2
    A[4, 5] = d0
    A[4, 6] = d1
    A[4, 8] = d2
    A[5, 7] = d0
    A[5, 8] = d1
    A[5, 9] = d2
    # [ω×] L(ω): row0 = −w2 L1 + w1 L2, row1 = w2 L0 − w0 L2, row2 = −w1 L0 + w0 L1
    A[3, 5] += -w2 * w0
    A[3, 6] += -w2 * w1
    A[3, 8] += -w2 * w2
    A[3, 7] += w1 * w0
    A[3, 8] += w1 * w1
    A[3, 9] += w1 * w2
    A[4, 4] += w2 * w0
    A[4, 5] += w2 * w1
    A[4, 7] += w2 * w2
    A[4, 7] += -w0 * w0
    A[4, 8] += -w0 * w1
    A[4, 9] += -w0 * w2
    A[5, 4] += -w1 * w0
    A[5, 5] += -w1 * w1
    A[5, 7] += -w1 * w2
    A[5, 5] += w0 * w0
    A[5, 6] += w0 * w1
    A[5, 8] += w0 * w2


@njit(cache=True)
def regressor_core(packed, q, qd, qdd, Y):  # pragma: no cover - compiled
    """Write into Y (n, 10 n) the joint torque regressor at one state (no input checks).

    Args:
        packed: (n + 1, 32) extended packed model; only the geometry and gravity are read.
        q, qd, qdd: (n,) joint positions, velocities, accelerations.
        Y: (n, 10 n) output: column block i holds link i's 10 parameters (PARAMS order).
    """
    n = packed.shape[0] - 1
    W = np.empty((n, 18))
    A = np.empty((n, 6, 10))
    w = np.zeros(3)
    wd = np.zeros(3)
    a = np.empty(3)
    for k in range(3):
        a[k] = -packed[n, k]
    wn = np.empty(3)
    wdn = np.empty(3)
    an = np.empty(3)
    t = np.empty(3)
    for i in range(n):
        joint_rp(packed, i, q[i], W)
        p0, p1, p2 = W[i, 9], W[i, 10], W[i, 11]
        # a + ω̇ × p + ω × (ω × p), parent axes
        c0 = wd[1] * p2 - wd[2] * p1
        c1 = wd[2] * p0 - wd[0] * p2
        c2 = wd[0] * p1 - wd[1] * p0
        u0 = w[1] * p2 - w[2] * p1
        u1 = w[2] * p0 - w[0] * p2
        u2 = w[0] * p1 - w[1] * p0
        t[0] = a[0] + c0 + w[1] * u2 - w[2] * u1
        t[1] = a[1] + c1 + w[2] * u0 - w[0] * u2
        t[2] = a[2] + c2 + w[0] * u1 - w[1] * u0
        for r in range(3):   # Rᵀ x
            wn[r] = W[i, r] * w[0] + W[i, 3 + r] * w[1] + W[i, 6 + r] * w[2]
            wdn[r] = W[i, r] * wd[0] + W[i, 3 + r] * wd[1] + W[i, 6 + r] * wd[2]
            an[r] = W[i, r] * t[0] + W[i, 3 + r] * t[1] + W[i, 6 + r] * t[2]
        s0, s1, s2 = packed[i, 12], packed[i, 13], packed[i, 14]
        if packed[i, 15] == 0.0:
            x0 = wn[1] * s2 - wn[2] * s1
            x1 = wn[2] * s0 - wn[0] * s2
            x2 = wn[0] * s1 - wn[1] * s0
            wn[0] += s0 * qd[i]
            wn[1] += s1 * qd[i]
            wn[2] += s2 * qd[i]
            wdn[0] += s0 * qdd[i] + x0 * qd[i]
            wdn[1] += s1 * qdd[i] + x1 * qd[i]
            wdn[2] += s2 * qdd[i] + x2 * qd[i]
        else:
            x0 = wn[1] * s2 - wn[2] * s1
            x1 = wn[2] * s0 - wn[0] * s2
            x2 = wn[0] * s1 - wn[1] * s0
            an[0] += s0 * qdd[i] + 2.0 * x0 * qd[i]
            an[1] += s1 * qdd[i] + 2.0 * x1 * qd[i]
            an[2] += s2 * qdd[i] + 2.0 * x2 * qd[i]
        for r in range(3):
            w[r] = wn[r]
            wd[r] = wdn[r]
            a[r] = an[r]
        _body_columns(w, wd, a, A[i])
    for r in range(n):
        for c in range(10 * n):
            Y[r, c] = 0.0
    F = np.empty((6, 10))
    for i in range(n):
        for r in range(6):
            for c in range(10):
                F[r, c] = A[i, r, c]
        for j in range(i, -1, -1):
            s0, s1, s2 = packed[j, 12], packed[j, 13], packed[j, 14]
            off = 0 if packed[j, 15] == 1.0 else 3
            for c in range(10):
                Y[j, 10 * i + c] = s0 * F[off, c] + s1 * F[off + 1, c] + s2 * F[off + 2, c]
            if j > 0:
                # to J_{j-1}: f' = R f, μ' = R μ + p × (R f)
                for c in range(10):
                    f0 = W[j, 0] * F[0, c] + W[j, 1] * F[1, c] + W[j, 2] * F[2, c]
                    f1 = W[j, 3] * F[0, c] + W[j, 4] * F[1, c] + W[j, 5] * F[2, c]
                    f2 = W[j, 6] * F[0, c] + W[j, 7] * F[1, c] + W[j, 8] * F[2, c]
                    m0 = W[j, 0] * F[3, c] + W[j, 1] * F[4, c] + W[j, 2] * F[5, c]
                    m1 = W[j, 3] * F[3, c] + W[j, 4] * F[4, c] + W[j, 5] * F[5, c]
                    m2 = W[j, 6] * F[3, c] + W[j, 7] * F[4, c] + W[j, 8] * F[5, c]
                    p0, p1, p2 = W[j, 9], W[j, 10], W[j, 11]
                    F[0, c] = f0
                    F[1, c] = f1
                    F[2, c] = f2
                    F[3, c] = m0 + p1 * f2 - p2 * f1
                    F[4, c] = m1 + p2 * f0 - p0 * f2
                    F[5, c] = m2 + p0 * f1 - p1 * f0


_SIG1 = "void(float64[:, ::1], float64[::1], float64[::1], float64[::1], float64[:, ::1])"
_SIG2 = "float64[:, :, ::1](float64[:, ::1], float64[:, ::1], float64[:, ::1], float64[:, ::1])"


@kernel(_SIG1)
def regressor_packed(packed, q, qd, qdd, Y):  # pragma: no cover - compiled
    """Write into Y (n, 10 n) the regressor at one state; ValueError on a wrong length or a
    non-finite value."""
    n = packed.shape[0] - 1
    if not (finite_vector(q, n) and finite_vector(qd, n) and finite_vector(qdd, n)
            and Y.shape[0] == n and Y.shape[1] == 10 * n):
        raise ValueError("regressor: bad input")
    regressor_core(packed, q, qd, qdd, Y)


@kernel(_SIG2, parallel=True)
def regressor_packed_batch(packed, q, qd, qdd):  # pragma: no cover - compiled
    """(N, n, 10 n) regressors of a batch of states (N, n)."""
    n = packed.shape[0] - 1
    N = q.shape[0]
    if not finite_states3(n, q, qd, qdd):
        raise ValueError("regressor: bad input")
    Y = np.empty((N, n, 10 * n))
    for b in prange(N):
        regressor_core(packed, q[b], qd[b], qdd[b], Y[b])
    return Y


# ---------------------------------------------------------------------------------------------
# Python API
# ---------------------------------------------------------------------------------------------

def _packed_of(model: Model) -> FloatArray:
    return pack_extended(model, gravity=True, armature=False)


def joint_torque_regressor(model: Model, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
                           packed: FloatArray | None = None) -> FloatArray:
    """(n, 10 n) regressor Y with Y π = τ − armature · q̈ (gravity included).

    Args:
        model: the arm (its geometry and gravity; masses are not read).
        q, qd, qdd: (n,) joint positions [rad, m], velocities, accelerations.
        packed: ``pack_extended(model, gravity=True, armature=False)`` if the caller keeps it
            (saves packing at every call).
    """
    n = model.dof
    pk = _packed_of(model) if packed is None else packed
    qa = _checks.vector(q, n, "q")
    qda = _checks.vector(qd, n, "qd")
    qdda = _checks.vector(qdd, n, "qdd")
    Y = np.empty((n, 10 * n))
    regressor_packed(pk, qa, qda, qdda, Y)
    return Y


def joint_torque_regressor_batch(model: Model, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
                                 packed: FloatArray | None = None) -> FloatArray:
    """(N, n, 10 n) regressors of N states (each argument (N, n))."""
    n = model.dof
    pk = _packed_of(model) if packed is None else packed
    qa = np.atleast_2d(_checks.vector_or_batch(q, n, "q"))
    qda = np.atleast_2d(_checks.vector_or_batch(qd, n, "qd"))
    qdda = np.atleast_2d(_checks.vector_or_batch(qdd, n, "qdd"))
    if not (qa.shape == qda.shape == qdda.shape):
        raise ValueError(f"q, qd, qdd: shapes {qa.shape}, {qda.shape}, {qdda.shape} differ")
    return regressor_packed_batch(pk, qa, qda, qdda)


def parameters_from(mass: float, com: ArrayLike, inertia_com: ArrayLike) -> FloatArray:
    """(10,) parameters of one body about its frame's origin from its mass [kg], centre of mass
    (3,) [m] and inertia about the CoM (3, 3) [kg·m²], all in that frame."""
    c = np.asarray(com, dtype=float)
    I = np.asarray(inertia_com, dtype=float) + mass * (c @ c * np.eye(3) - np.outer(c, c))
    return np.array([mass, *(mass * c), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def inertia_matrix(pi: ArrayLike) -> FloatArray:
    """(3, 3) rotational inertia about the frame origin held in a parameter vector (10,)."""
    p = np.asarray(pi, dtype=float)
    return np.array([[p[_IXX], p[_IXY], p[_IXZ]],
                     [p[_IXY], p[_IYY], p[_IYZ]],
                     [p[_IXZ], p[_IYZ], p[_IZZ]]])


def inertial_parameters(model: Model) -> FloatArray:
    """(10 n,) the model's parameters π, link by link, in J_i (PARAMS order)."""
    return np.concatenate([parameters_from(float(model.mass[i]), model.com[i], model.inertia[i])
                           for i in range(model.dof)])


def _skew(v: FloatArray) -> FloatArray:
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def shift_parameters(pi: ArrayLike, R: ArrayLike, p: ArrayLike) -> FloatArray:
    """A body's parameters (10,) about frame B, expressed about frame A, where B's pose in A is
    (R, p) (x_A = R x_B + p):  m' = m, h' = m p + R h,
    ``I'_A = R I_B Rᵀ − m [p×]² − [p×][(Rh)×] − [(Rh)×][p×]``. Linear in ``pi``."""
    v = np.asarray(pi, dtype=float)
    Rm = np.asarray(R, dtype=float)
    pv = np.asarray(p, dtype=float)
    m = v[0]
    h = Rm @ v[1:4]
    S = _skew(pv)
    H = _skew(h)
    I = Rm @ inertia_matrix(v) @ Rm.T - m * S @ S - S @ H - H @ S
    return np.array([m, *(m * pv + h), I[0, 0], I[0, 1], I[1, 1], I[0, 2], I[1, 2], I[2, 2]])


def shift_matrix(R: ArrayLike, p: ArrayLike) -> FloatArray:
    """(10, 10) T with ``shift_parameters(pi, R, p) == T @ pi`` for every pi."""
    return np.column_stack([shift_parameters(e, R, p) for e in np.eye(N_PARAMS)])


def end_frame_parameters(model: Model, pi_link: ArrayLike | None = None) -> FloatArray:
    """(10,) the last link's parameters (default the model's) about the end frame."""
    E = end_offset(model)
    pi = (inertial_parameters(model)[-N_PARAMS:] if pi_link is None
          else np.asarray(pi_link, dtype=float))
    # E = J_{n-1} <- end; we want about the end frame: pose of J_{n-1} in the end frame
    Rt = E[:3, :3].T
    return shift_parameters(pi, Rt, -Rt @ E[:3, 3])


def payload_regressor(model: Model, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
                      packed: FloatArray | None = None) -> FloatArray:
    """(n, 10) regressor of a payload rigidly attached to the end frame whose own parameters
    π_p (PARAMS order) are about the end frame, end-frame axes:
    τ(with payload) − τ(without) = Y_p π_p."""
    Y = joint_torque_regressor(model, q, qd, qdd, packed=packed)
    E = end_offset(model)
    return Y[:, -N_PARAMS:] @ shift_matrix(E[:3, :3], E[:3, 3])


def body_regressor(w: ArrayLike, wd: ArrayLike, a: ArrayLike) -> FloatArray:
    """(6, 10) or (N, 6, 10): the wrench [f; μ] a rigid body needs, as a linear map of its
    parameters about a frame O fixed in it, from that frame's angular velocity ω [rad/s],
    angular acceleration ω̇ [rad/s²] and classical linear acceleration a of O minus gravity
    [m/s²], all in O's axes (one state (3,) each, or (N, 3))."""
    W = np.atleast_2d(np.asarray(w, dtype=float))
    D = np.atleast_2d(np.asarray(wd, dtype=float))
    Aa = np.atleast_2d(np.asarray(a, dtype=float))
    N = W.shape[0]
    out = np.zeros((N, 6, 10))
    for b in range(N):
        _body_columns(np.ascontiguousarray(W[b]), np.ascontiguousarray(D[b]),
                      np.ascontiguousarray(Aa[b]), out[b])
    return out[0] if np.ndim(w) == 1 else out


# ---------------------------------------------------------------------------------------------
# base parameters
# ---------------------------------------------------------------------------------------------

def _pivoted_qr_order(Y: FloatArray) -> tuple[NDArray[np.int64], FloatArray]:
    """Column order and |R_kk| of QR with column pivoting (Businger & Golub 1965), by modified
    Gram–Schmidt: at each step the remaining column of largest norm is taken and the others are
    orthogonalised against it."""
    Q = np.array(Y, dtype=float, copy=True)
    p = Q.shape[1]
    order = np.arange(p)
    diag = np.zeros(p)
    for k in range(p):
        norms = np.einsum("ij,ij->j", Q[:, k:], Q[:, k:])
        j = k + int(np.argmax(norms))
        if j != k:
            Q[:, [k, j]] = Q[:, [j, k]]
            order[[k, j]] = order[[j, k]]
        nk = float(np.sqrt(norms[j - k]))
        diag[k] = nk
        if nk == 0.0:
            break
        qk = Q[:, k] / nk
        Q[:, k] = qk
        Q[:, k + 1:] -= np.outer(qk, qk @ Q[:, k + 1:])
    return order, diag


@dataclass(frozen=True)
class BaseParameters:
    """The identifiable combinations of the standard parameters (Gautier 1991's numerical form).

    Y P = [Y_1 Y_2] with Y_2 = Y_1 K on every state (QR with column pivoting), so
    Y π = Y_1 (π_1 + K π_2) = Y_1 π_b.

    Attributes:
        independent: (r,) column indices of π that form the base parameters.
        dependent: column indices that regroup into them.
        K: (r, len(dependent)) regrouping matrix.
        names: (r,) names like ``"link3.I_zz"`` of the independent columns.
    """

    independent: NDArray[np.int64]
    dependent: NDArray[np.int64]
    K: FloatArray
    names: tuple[str, ...]

    @property
    def rank(self) -> int:
        return int(self.independent.size)

    def of(self, pi: ArrayLike) -> FloatArray:
        """(r,) base parameters π_b = π_1 + K π_2 of a full parameter vector (10 n,)."""
        v = np.asarray(pi, dtype=float)
        return v[self.independent] + self.K @ v[self.dependent]

    def regressor(self, Y: ArrayLike) -> FloatArray:
        """The base regressor: the independent columns of Y (..., 10 n) -> (..., r)."""
        return np.asarray(Y, dtype=float)[..., self.independent]


def base_parameters(Y_stacked: ArrayLike, *, rtol: float = 1e-8,
                    link_names: tuple[str, ...] | None = None,
                    extra_names: tuple[str, ...] = ()) -> BaseParameters:
    """Base parameters from a stack of regressors (rows of many random states, (M, 10 n)).

    Args:
        Y_stacked: (M, 10 n) regressors of M / n states stacked; states should be random and
            many (M ≫ 10 n) so that only the structural dependencies remain.
        rtol: a column is dependent when its |R_kk| is below rtol · |R_00|.
        link_names: names for the parameter labels (default link1..).
        extra_names: names of columns after the 10 n inertial ones (e.g. one armature per
            joint), if the stack has such columns.
    """
    Y = np.asarray(Y_stacked, dtype=float)
    ne = len(extra_names)
    if Y.ndim != 2 or (Y.shape[1] - ne) % N_PARAMS or Y.shape[1] <= ne:
        raise ValueError(f"Y_stacked: expected shape (M, 10 n + {ne}), got {Y.shape}")
    piv, d = _pivoted_qr_order(Y)
    r = int(np.sum(d > rtol * d[0])) if d.size and d[0] > 0 else 0
    ind = np.sort(piv[:r])
    dep = np.sort(piv[r:])
    # Y_dep = Y_ind K, by least squares on the stack (exact up to rounding)
    K = np.linalg.lstsq(Y[:, ind], Y[:, dep], rcond=None)[0] if dep.size else np.zeros((r, 0))
    n = (Y.shape[1] - ne) // N_PARAMS
    ln = link_names or tuple(f"link{i + 1}" for i in range(n))
    names = tuple(f"{ln[k // N_PARAMS]}.{PARAMS[k % N_PARAMS]}" if k < N_PARAMS * n
                  else extra_names[k - N_PARAMS * n] for k in ind)
    K[np.abs(K) < 1e-10 * max(1.0, float(np.abs(K).max(initial=0.0)))] = 0.0
    return BaseParameters(independent=ind.astype(np.int64), dependent=dep.astype(np.int64),
                          K=K, names=names)
