"""``Robot``: a constant :class:`~armdyn.model.model.Model` with the kinematics and dynamics
algorithms as methods (the API of DESIGN.md).

Every method takes one state as 1-D arrays, or a batch with a leading axis (N, n), and checks
its inputs cheaply: a wrong length or a NaN raises ValueError naming the argument. Frames:
poses and Jacobians are of the end frame (DH frame n, then the tool), in the base frame;
spatial vectors are [linear; angular].
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn import _checks
from armdyn.dynamics import aba as _aba
from armdyn.dynamics import coriolis as _cor
from armdyn.dynamics import crba as _crba
from armdyn.dynamics import rnea as _rnea
from armdyn.kinematics import forward as _fk
from armdyn.kinematics import jacobian as _jac
from armdyn.kinematics import jacobian_dot as _jdot
from armdyn.kinematics import task_terms as _tt
from armdyn.model.model import Model
from armdyn.model.packed import pack_extended

FloatArray = NDArray[np.float64]


class Robot:
    """A serial arm: its model plus the algorithms over it.

    Args:
        model: the constant model (see :mod:`armdyn.model.model`).

    Attributes:
        model: the model.
        dof: number of joints n.
        joint_names: names of the moving joints, base to tip.

    Each method first tries the compiled kernel on the arrays as given (C-contiguous float64
    of the right size: no conversion, a few hundred ns); anything else (lists, batches, other
    dtypes, wrong sizes, NaN) goes through the checked path, which converts what it can and
    raises ValueError naming the argument otherwise.
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        self._n = model.dof
        # extended packed models indexed by 2 * gravity + armature
        self._pk = [pack_extended(model, gravity=bool(g), armature=bool(a))
                    for g in (0, 1) for a in (0, 1)]
        self._pk_full = self._pk[3]
        self._zeros = np.zeros(self._n)   # read-only by convention: passed as q̇ = 0 or q̈ = 0

    # ----------------------------------------------------------------- description
    @property
    def dof(self) -> int:
        return self._n

    @property
    def name(self) -> str:
        return self.model.name

    @property
    def joint_names(self) -> list[str]:
        return list(self.model.joint_names)

    @property
    def gravity(self) -> FloatArray:
        """(3,) gravity in the base frame [m/s²]."""
        return np.array(self.model.gravity, dtype=float)

    def __repr__(self) -> str:
        return f"Robot({self.model.name!r}, dof={self._n})"

    def with_model(self, model: Model) -> "Robot":
        """A robot over another model (e.g. ``robot.model.with_payload(2.0)``)."""
        return Robot(model)

    # ------------------------------------------------------------------ checks
    def _q(self, q: ArrayLike, name: str = "q") -> FloatArray:
        return _checks.vector_or_batch(q, self._n, name)

    def _same(self, ref: FloatArray, x: ArrayLike, name: str) -> FloatArray:
        arr = _checks.vector_or_batch(x, self._n, name)
        if arr.shape != ref.shape:
            raise ValueError(f"{name}: shape {arr.shape} does not match q's {ref.shape}")
        return arr

    # --------------------------------------------------------------- kinematics
    def forward_kinematics(self, q: ArrayLike) -> FloatArray:
        """(4, 4) pose of the end frame in the base frame, or (N, 4, 4) for a batch."""
        T = np.empty((4, 4))
        try:
            _fk.end_pose(self._pk_full, q, T)
            return T
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        if qa.ndim == 1:
            _fk.end_pose(self._pk_full, qa, T)
            return T
        return _fk.end_pose_batch(self._pk_full, qa)

    def joint_poses(self, q: ArrayLike) -> FloatArray:
        """(n, 4, 4) poses of the joint frames J_i (the frames the joint axes live in)."""
        qa = _checks.vector(q, self._n, "q")
        return _fk.joint_frame_poses(self._pk_full, qa)

    def link_poses(self, q: ArrayLike) -> FloatArray:
        """(n + 1, 4, 4): the base frame (frame 0), then each link frame 1..n in the base frame
        (for DH robots these are DH frames 0..n)."""
        J = self.joint_poses(q)
        out = np.empty((self._n + 1, 4, 4))
        out[0] = np.eye(4)
        out[1:] = J @ self.model.link_offset
        return out

    def jacobian(self, q: ArrayLike) -> FloatArray:
        """(6, n) geometric Jacobian [J_P; J_O] of the end frame's origin in the base frame
        (v = J_P q̇ [m/s], ω = J_O q̇ [rad/s]); (N, 6, n) for a batch."""
        J = np.empty((6, self._n))
        try:
            _jac.jacobian(self._pk_full, q, J)
            return J
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        if qa.ndim == 1:
            _jac.jacobian(self._pk_full, qa, J)
            return J
        return _jac.jacobian_batch(self._pk_full, qa)

    def jacobian_dot(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(6, n) time derivative J̇(q, q̇) of :meth:`jacobian`."""
        qa = _checks.vector(q, self._n, "q")
        qda = _checks.vector(qd, self._n, "qd")
        return _jdot.jacobian_dot(self._pk_full, qa, qda)

    def jacobian_dot_qdot(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(6,) J̇(q, q̇) q̇: the end frame's classical linear [m/s²] and angular [rad/s²]
        acceleration at q̈ = 0, base frame (computed recursively); (N, 6) for a batch."""
        out = np.empty(6)
        try:
            _jdot.jdqd(self._pk_full, q, qd, out)
            return out
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        if qa.ndim == 1:
            _jdot.jdqd(self._pk_full, qa, qda, out)
            return out
        return _jdot.jdqd_batch(self._pk_full, qa, qda)

    def task_terms(self, q: ArrayLike, qd: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """End pose (4, 4), Jacobian (6, n) and J̇q̇ (6,) — base frame — in one compiled pass:
        what a task-space controller needs each tick (with :meth:`inverse_dynamics` for
        B(q) y + N(q, q̇) = RNEA(q, q̇, y)); (N, 4, 4), (N, 6, n), (N, 6) for a batch."""
        T = np.empty((4, 4))
        J = np.empty((6, self._n))
        a = np.empty(6)
        try:
            _tt.task_terms(self._pk_full, q, qd, T, J, a)
            return T, J, a
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        if qa.ndim == 1:
            _tt.task_terms(self._pk_full, qa, qda, T, J, a)
            return T, J, a
        N = qa.shape[0]
        T, J, a = np.empty((N, 4, 4)), np.empty((N, 6, self._n)), np.empty((N, 6))
        _tt.task_terms_batch(self._pk_full, qa, qda, T, J, a)
        return T, J, a

    # ----------------------------------------------------------------- dynamics
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
                         gravity: bool = True, armature: bool = True,
                         friction: bool = False, f_ext: ArrayLike | None = None) -> FloatArray:
        """(n,) joint torques τ = B q̈ + C q̇ + g [N·m or N] by RNEA; (N, n) for a batch.

        Args:
            gravity: include the gravity torques g(q).
            armature: include the armature (reflected rotor inertia) · q̈.
            friction: add the description's viscous and Coulomb friction torques
                f_v q̇ + f_c sign(q̇) (what the motors must overcome).
            f_ext: (6,) wrench [f; μ] that the environment applies to the end link, in the
                base frame, moment about the end frame's origin [N, N·m]; τ −= Jᵀ f_ext.
        """
        pk = self._pk_full if (gravity is True and armature is True) else \
            self._pk[2 * bool(gravity) + bool(armature)]
        if not friction and f_ext is None:
            tau = np.empty(self._n)
            try:
                _rnea.rnea(pk, q, qd, qdd, tau)
                return tau
            except (TypeError, ValueError):
                pass
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        qdda = self._same(qa, qdd, "qdd")
        if qa.ndim == 1:
            tau = np.empty(self._n)
            _rnea.rnea(pk, qa, qda, qdda, tau)
        else:
            tau = _rnea.rnea_batch(pk, qa, qda, qdda)
        if friction:
            tau += self.friction_torques(qda)
        if f_ext is not None:
            if qa.ndim == 1:
                w = _checks.vector(f_ext, 6, "f_ext")
                tau -= self.jacobian(qa).T @ w
            else:
                w = np.ascontiguousarray(f_ext, dtype=float)
                if w.shape != (qa.shape[0], 6) or not np.isfinite(w).all():
                    raise ValueError(f"f_ext: expected finite shape ({qa.shape[0]}, 6), "
                                     f"got {w.shape}")
                tau -= np.einsum("bki,bk->bi", self.jacobian(qa), w)
        return tau

    def friction_torques(self, qd: ArrayLike) -> FloatArray:
        """(n,) viscous + Coulomb friction torques f_v q̇ + f_c sign(q̇) of the description."""
        qda = self._q(qd, "qd")
        return self.model.viscous * qda + self.model.coulomb * np.sign(qda)

    def mass_matrix(self, q: ArrayLike, *, armature: bool = True) -> FloatArray:
        """(n, n) joint-space mass matrix B(q) [kg·m²], symmetric and filled whole, armature on
        the diagonal; (N, n, n) for a batch."""
        pk = self._pk_full if armature is True else self._pk[2]
        B = np.empty((self._n, self._n))
        try:
            _crba.crba(pk, q, B)
            return B
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        if qa.ndim == 1:
            _crba.crba(pk, qa, B)
            return B
        return _crba.crba_batch(pk, qa)

    def gravity_torques(self, q: ArrayLike) -> FloatArray:
        """(n,) gravity torques g(q) [N·m]; (N, n) for a batch."""
        tau = np.empty(self._n)
        try:
            _rnea.rnea(self._pk[2], q, self._zeros, self._zeros, tau)
            return tau
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        if qa.ndim == 1:
            _rnea.rnea(self._pk[2], qa, self._zeros, self._zeros, tau)
            return tau
        zero = np.zeros_like(qa)
        return _rnea.rnea_batch(self._pk[2], qa, zero, zero)

    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(n,) N(q, q̇) = C(q, q̇) q̇ + g(q) (thesis eq. 4.12)."""
        tau = np.empty(self._n)
        try:
            _rnea.rnea(self._pk[2], q, qd, self._zeros, tau)
            return tau
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        if qa.ndim == 1:
            _rnea.rnea(self._pk[2], qa, qda, self._zeros, tau)
            return tau
        return _rnea.rnea_batch(self._pk[2], qa, qda, np.zeros_like(qa))

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(n, n) C(q, q̇) with C q̇ the velocity-product torques and Ḃ − 2C skew-symmetric
        (the Christoffel-consistent factorisation); (N, n, n) for a batch."""
        C = np.empty((self._n, self._n))
        try:
            _cor.coriolis(self._pk_full, q, qd, C)
            return C
        except (TypeError, ValueError):
            pass
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        if qa.ndim == 1:
            _cor.coriolis(self._pk_full, qa, qda, C)
            return C
        return _cor.coriolis_batch(self._pk_full, qa, qda)

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *,
                         gravity: bool = True, armature: bool = True) -> FloatArray:
        """(n,) joint accelerations q̈ = B⁻¹(τ − C q̇ − g); (N, n) for a batch.

        Computed by the articulated-body algorithm (:mod:`armdyn.dynamics.aba`, O(n));
        :mod:`armdyn.dynamics.forward` keeps the CRBA + Cholesky path as the cross-check.

        Raises:
            ValueError: B(q) is singular (a joint moves no mass).
        """
        pk = self._pk_full if (gravity is True and armature is True) else \
            self._pk[2 * bool(gravity) + bool(armature)]
        qdd = np.empty(self._n)
        try:
            ok = _aba.aba(pk, q, qd, tau, qdd)
        except (TypeError, ValueError):
            qa = self._q(q)
            qda = self._same(qa, qd, "qd")
            taua = self._same(qa, tau, "tau")
            if qa.ndim == 1:
                ok = _aba.aba(pk, qa, qda, taua, qdd)
            else:
                qdd, ok = _aba.aba_batch(pk, qa, qda, taua)
        if not ok:
            raise ValueError("forward_dynamics: the mass matrix is singular at q "
                             "(a joint moves no mass or inertia)")
        return qdd

    # ------------------------------------------------------------------- energy
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike, *, armature: bool = True) -> float:
        """½ q̇ᵀ B(q) q̇ [J]."""
        qda = _checks.vector(qd, self._n, "qd")
        B = self.mass_matrix(_checks.vector(q, self._n, "q"), armature=armature)
        return float(0.5 * qda @ B @ qda)

    def potential_energy(self, q: ArrayLike) -> float:
        """−Σ m_i gᵀ c_i(q) [J], c_i the centre of mass of link i in the base frame (zero at
        the base origin's height)."""
        J = self.joint_poses(q)
        c = np.einsum("nij,nj->ni", J[:, :3, :3], self.model.com) + J[:, :3, 3]
        return float(-np.sum(self.model.mass * (c @ self.model.gravity)))

    def center_of_mass(self, q: ArrayLike) -> FloatArray:
        """(3,) centre of mass of the moving links in the base frame [m]."""
        J = self.joint_poses(q)
        c = np.einsum("nij,nj->ni", J[:, :3, :3], self.model.com) + J[:, :3, 3]
        mt = float(self.model.mass.sum())
        return (self.model.mass @ c) / mt if mt > 0 else np.zeros(3)
