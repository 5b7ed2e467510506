"""``Robot``: a constant :class:`~armdyn.model.model.Model` with the kinematics and dynamics
algorithms as methods (the API of DESIGN.md).

Every method takes one state as 1-D arrays, or a batch with a leading axis (N, n), and checks
its inputs cheaply: a wrong length or a NaN raises ValueError naming the argument. Frames:
poses and Jacobians are of the end frame (DH frame n, then the tool), in the base frame;
spatial vectors are [linear; angular].
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from armdyn import _checks
from armdyn.dynamics.crba import crba_batch_kernel, crba_kernel
from armdyn.dynamics.forward import forward_dynamics_batch_kernel, forward_dynamics_kernel
from armdyn.dynamics.rnea import rnea_batch_kernel, rnea_kernel
from armdyn.kinematics.forward import end_pose_batch_kernel, end_pose_kernel, joint_frame_poses
from armdyn.kinematics.jacobian import jacobian_batch_kernel, jacobian_kernel
from armdyn.kinematics.jacobian_dot import (jacobian_dot_kernel, jdqd_batch_kernel,
                                            jdqd_kernel)
from armdyn.model.model import Model
from armdyn.model.packed import end_offset, pack

FloatArray = NDArray[np.float64]
_ZERO3 = np.zeros(3)


class Robot:
    """A serial arm: its model plus the algorithms over it.

    Args:
        model: the constant model (see :mod:`armdyn.model.model`).

    Attributes:
        model: the model.
        dof: number of joints n.
        joint_names: names of the moving joints, base to tip.
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        self._packed = pack(model)
        self._end = end_offset(model)
        self._gravity = np.ascontiguousarray(model.gravity, dtype=np.float64)
        self._n = model.dof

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
        return self._gravity.copy()

    def __repr__(self) -> str:
        return f"Robot({self.model.name!r}, dof={self._n})"

    def with_model(self, model: Model) -> "Robot":
        """A robot over another model (e.g. ``robot.model.with_payload(2.0)``)."""
        return Robot(model)

    @cached_property
    def _packed_no_armature(self) -> FloatArray:
        p = self._packed.copy()
        p[:, 29] = 0.0
        return p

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
        qa = self._q(q)
        if qa.ndim == 1:
            T = np.empty((4, 4))
            end_pose_kernel(self._packed, self._end, qa, T)
        else:
            T = np.empty((qa.shape[0], 4, 4))
            end_pose_batch_kernel(self._packed, self._end, qa, T)
        return T

    def joint_poses(self, q: ArrayLike) -> FloatArray:
        """(n, 4, 4) poses of the joint frames J_i (the frames the joint axes live in)."""
        qa = _checks.vector(q, self._n, "q")
        return joint_frame_poses(self._packed, qa)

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
        qa = self._q(q)
        if qa.ndim == 1:
            J = np.empty((6, self._n))
            jacobian_kernel(self._packed, self._end, qa, J)
        else:
            J = np.empty((qa.shape[0], 6, self._n))
            jacobian_batch_kernel(self._packed, self._end, qa, J)
        return J

    def jacobian_dot(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(6, n) time derivative J̇(q, q̇) of :meth:`jacobian`."""
        qa = _checks.vector(q, self._n, "q")
        qda = _checks.vector(qd, self._n, "qd")
        Jd = np.empty((6, self._n))
        jacobian_dot_kernel(self._packed, self._end, qa, qda, Jd)
        return Jd

    def jacobian_dot_qdot(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(6,) J̇(q, q̇) q̇: the end frame's classical linear [m/s²] and angular [rad/s²]
        acceleration at q̈ = 0, base frame (computed recursively); (N, 6) for a batch."""
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        if qa.ndim == 1:
            out = np.empty(6)
            jdqd_kernel(self._packed, self._end, qa, qda, out)
        else:
            out = np.empty((qa.shape[0], 6))
            jdqd_batch_kernel(self._packed, self._end, qa, qda, out)
        return out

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
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        qdda = self._same(qa, qdd, "qdd")
        g = self._gravity if gravity else _ZERO3
        if qa.ndim == 1:
            tau = np.empty(self._n)
            rnea_kernel(self._packed, qa, qda, qdda, g, armature, tau)
        else:
            tau = np.empty(qa.shape)
            rnea_batch_kernel(self._packed, qa, qda, qdda, g, armature, tau)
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
        qa = self._q(q)
        if qa.ndim == 1:
            B = np.empty((self._n, self._n))
            crba_kernel(self._packed, qa, armature, B)
        else:
            B = np.empty((qa.shape[0], self._n, self._n))
            crba_batch_kernel(self._packed, qa, armature, B)
        return B

    def gravity_torques(self, q: ArrayLike) -> FloatArray:
        """(n,) gravity torques g(q) [N·m]; (N, n) for a batch."""
        qa = self._q(q)
        zero = np.zeros_like(qa)
        if qa.ndim == 1:
            tau = np.empty(self._n)
            rnea_kernel(self._packed, qa, zero, zero, self._gravity, False, tau)
        else:
            tau = np.empty(qa.shape)
            rnea_batch_kernel(self._packed, qa, zero, zero, self._gravity, False, tau)
        return tau

    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(n,) N(q, q̇) = C(q, q̇) q̇ + g(q) (thesis eq. 4.12)."""
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        zero = np.zeros_like(qa)
        if qa.ndim == 1:
            tau = np.empty(self._n)
            rnea_kernel(self._packed, qa, qda, zero, self._gravity, False, tau)
        else:
            tau = np.empty(qa.shape)
            rnea_batch_kernel(self._packed, qa, qda, zero, self._gravity, False, tau)
        return tau

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike) -> FloatArray:
        """(n, n) C(q, q̇) with C q̇ the velocity-product torques and Ḃ − 2C skew-symmetric
        (the Christoffel-consistent factorisation); (N, n, n) for a batch."""
        from armdyn.dynamics.coriolis import coriolis_batch_kernel, coriolis_kernel

        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        if qa.ndim == 1:
            C = np.empty((self._n, self._n))
            coriolis_kernel(self._packed, qa, qda, C)
        else:
            C = np.empty((qa.shape[0], self._n, self._n))
            coriolis_batch_kernel(self._packed, qa, qda, C)
        return C

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *,
                         gravity: bool = True, armature: bool = True) -> FloatArray:
        """(n,) joint accelerations q̈ = B⁻¹(τ − C q̇ − g); (N, n) for a batch.

        Raises:
            ValueError: B(q) is singular (a joint moves no mass).
        """
        qa = self._q(q)
        qda = self._same(qa, qd, "qd")
        taua = self._same(qa, tau, "tau")
        g = self._gravity if gravity else _ZERO3
        if qa.ndim == 1:
            qdd = np.empty(self._n)
            ok = forward_dynamics_kernel(self._packed, qa, qda, taua, g, armature, qdd)
            bad = 0 if ok else 1
        else:
            qdd = np.empty(qa.shape)
            bad = forward_dynamics_batch_kernel(self._packed, qa, qda, taua, g, armature, qdd)
        if bad:
            raise ValueError("forward_dynamics: the mass matrix is singular at q "
                             "(a joint moves no mass or inertia)")
        return qdd

    # ------------------------------------------------------------------- energy
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike, *, armature: bool = True) -> float:
        """½ q̇ᵀ B(q) q̇ [J]."""
        qda = _checks.vector(qd, self._n, "qd")
        return float(0.5 * qda @ self.mass_matrix(q, armature=armature) @ qda)

    def potential_energy(self, q: ArrayLike) -> float:
        """−Σ m_i gᵀ c_i(q) [J], c_i the centre of mass of link i in the base frame (zero at
        the base origin's height)."""
        J = self.joint_poses(q)
        c = np.einsum("nij,nj->ni", J[:, :3, :3], self.model.com) + J[:, :3, 3]
        return float(-np.sum(self.model.mass * (c @ self._gravity)))

    def center_of_mass(self, q: ArrayLike) -> FloatArray:
        """(3,) centre of mass of the moving links in the base frame [m]."""
        J = self.joint_poses(q)
        c = np.einsum("nij,nj->ni", J[:, :3, :3], self.model.com) + J[:, :3, 3]
        mt = float(self.model.mass.sum())
        return (self.model.mass @ c) / mt if mt > 0 else np.zeros(3)
