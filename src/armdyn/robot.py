"""``Robot``: a constant :class:`~armdyn.model.model.Model` with the kinematics and dynamics
algorithms as methods (the API the README documents).

Every method takes one state as 1-D arrays, or a batch with a leading axis (N, n), and checks
its inputs cheaply: a wrong length, a NaN, a complex or non-numeric entry raises ValueError
naming the argument, and so does a result that is not finite (inputs too large). Lists,
other real dtypes, Fortran-order, strided and read-only arrays are accepted and give results
bit-identical to C-contiguous float64. Frames: poses and Jacobians are of the end frame (DH
frame n, then the tool), in the base frame, unless a method takes a ``frame``; spatial
vectors are [linear; angular].

``out=``: every array-returning method writes into a given C-contiguous writable float64
array of the result's shape and returns it; with the arrays of :meth:`Robot.data` a control
loop allocates nothing per tick.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from numpy.typing import ArrayLike, NDArray

import armdyn._jit  # noqa: F401  (the kernel cache locator, before any kernel module)
from armdyn._jit import KERNEL_ARGUMENT_ERRORS
from armdyn import _checks
from armdyn._stack import STACK_JOINTS
from armdyn.dynamics import aba as _aba
from armdyn.dynamics import coriolis as _cor
from armdyn.dynamics import crba as _crba
from armdyn.dynamics import rnea as _rnea
from armdyn.errors import ModelError
from armdyn.kinematics import forward as _fk
from armdyn.kinematics import jacobian as _jac
from armdyn.kinematics import jacobian_dot as _jdot
from armdyn.kinematics import task_terms as _tt
from armdyn.model.model import Model
from armdyn.model.movable import is_kinematics_only
from armdyn.model.packed import pack_extended

FloatArray = NDArray[np.float64]

REFERENCE_FRAMES = ("local", "world", "local_world_aligned")

_empty = np.empty      # bound once: the fast paths below allocate their result with it


@dataclass
class RobotData:
    """Preallocated outputs for one state (Pinocchio's ``Data``): pass them as ``out=``.

    Attributes (float64, C-contiguous): ``tau`` (n,), ``qdd`` (n,), ``B`` (n, n), ``C`` (n, n),
    ``T`` (4, 4), ``J`` (6, n), ``Jd`` (6, n), ``jdqd`` (6,).
    """

    tau: FloatArray
    qdd: FloatArray
    B: FloatArray
    C: FloatArray
    T: FloatArray
    J: FloatArray
    Jd: FloatArray
    jdqd: FloatArray


#: the methods a robot loaded for kinematics only refuses (:mod:`armdyn.model.movable`)
DYNAMICS_METHODS = ("inverse_dynamics", "mass_matrix", "gravity_torques", "nonlinear_effects",
                    "coriolis_matrix", "forward_dynamics", "kinetic_energy",
                    "potential_energy", "center_of_mass")


def _refuse_dynamics(method: str, name: str, reason: str) -> Callable[..., Any]:
    """A stand-in for ``method`` of a kinematics-only robot: raises ModelError saying why."""
    def refuse(*args: Any, **kwargs: Any) -> Any:
        raise ModelError(f"{method}: robot {name!r} was loaded for kinematics only "
                         f"({reason}); dynamics need a mass and an inertia on every moving link")
    refuse.__name__ = method
    return refuse


class _Singular(Exception):
    """ABA met a non-positive pivot (internal: turned into a ValueError)."""


class Robot:
    """A serial arm: its model plus the algorithms over it.

    Args:
        model: the constant model (see :mod:`armdyn.model.model`).

    Attributes:
        model: the model.
        kinematics_only: "" for a full model; for one loaded with
            ``load_robot(..., kinematics_only=True)`` that cannot move, the reason: its
            dynamics methods (:data:`DYNAMICS_METHODS`) then raise ModelError.
        dof: number of joints n.
        joint_names: names of the moving joints, base to tip.
        packed: the read-only (n + 1, ROW) packed model the kernels read
            (:mod:`armdyn.model.packed`).

    Each kernel-backed method first calls its compiled kernel on the arrays as given (one
    state, C-contiguous writable float64: no conversion; the kernel checks every size and
    value, ``out``'s included); whatever the kernel refuses goes to :meth:`_dispatch`, the one
    checked path, which converts what it can and raises ValueError naming the argument
    otherwise. The fast path is written out in each method (three lines) because a shared
    helper would cost more than the kernel's own work on a 6-joint arm.
    """

    def __init__(self, model: Model) -> None:
        self.model = model
        self._n = model.dof
        self._nn = (model.dof, model.dof)
        # extended packed models indexed by 2 * gravity + armature
        self._pk = [pack_extended(model, gravity=bool(g), armature=bool(a))
                    for g in (0, 1) for a in (0, 1)]
        self._pk_full = self._pk[3]      # kept for callers that read it; use ``packed``
        self._packed_view = self._pk_full.view()
        self._packed_view.flags.writeable = False
        self._zeros = np.zeros(self._n)   # read-only by convention: passed as q̇ = 0 or q̈ = 0
        self._zeros.flags.writeable = True
        self.kinematics_only = is_kinematics_only(model)
        if self.kinematics_only:
            for method in DYNAMICS_METHODS:
                setattr(self, method, _refuse_dynamics(method, model.name, self.kinematics_only))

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

    @property
    def packed(self) -> FloatArray:
        """(n + 1, ROW) read-only packed model (gravity and armature on); a kernel takes a
        writable copy: ``robot.packed.copy()``."""
        return self._packed_view

    def data(self) -> RobotData:
        """Fresh preallocated outputs for one state, to pass as ``out=``."""
        n = self._n
        return RobotData(tau=np.empty(n), qdd=np.empty(n), B=np.empty((n, n)),
                         C=np.empty((n, n)), T=np.empty((4, 4)), J=np.empty((6, n)),
                         Jd=np.empty((6, n)), jdqd=np.empty(6))

    def __repr__(self) -> str:
        kin = ", kinematics_only=True" if self.kinematics_only else ""
        return f"Robot({self.model.name!r}, dof={self._n}{kin})"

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

    def _states(self, args: tuple[ArrayLike, ...], names: tuple[str, ...]
                ) -> list[FloatArray]:
        """Checked states: the first names q (n,) or (N, n); the others match its shape."""
        first = self._q(args[0], names[0])
        return [first] + [self._same(first, a, nm) for a, nm in zip(args[1:], names[1:])]

    @staticmethod
    def _out(out: Any, shape: tuple[int, ...]) -> FloatArray:
        if not (isinstance(out, np.ndarray) and out.dtype == np.float64 and out.shape == shape
                and out.flags.c_contiguous and out.flags.writeable):
            what = (f"{out.dtype} array of shape {out.shape}" if isinstance(out, np.ndarray)
                    else type(out).__name__)
            raise ValueError(f"out: expected a writable C-contiguous float64 array of shape "
                             f"{shape}, got {what}")
        return out

    @staticmethod
    def _not_finite(method: str, arrays: list[FloatArray], names: tuple[str, ...]
                    ) -> ValueError:
        sizes = [float(np.max(np.abs(a))) if a.size else 0.0 for a in arrays]
        k = int(np.argmax(sizes))
        return ValueError(f"{method}: the result is not finite: the inputs are too large "
                          f"(largest |{names[k]}| = {sizes[k]:.3g})")

    def _dispatch(self, method: str, single: Callable[..., Any], batch: Callable[..., Any],
                  pk: FloatArray, args: tuple[ArrayLike, ...], names: tuple[str, ...],
                  shape: tuple[int, ...], out: Any) -> FloatArray:
        """The checked path of every kernel-backed method, after its fast path (the kernel on
        the arrays as given) refused them: check the states (q first, then the others of the
        same shape) and ``out``, run ``single(pk, *states, out)`` for one state or
        ``batch(pk, *states)`` (returning (N, *shape)) for a batch, and turn a non-finite
        result into a ValueError naming the largest input. A robot with more than
        STACK_JOINTS joints runs one state as a batch of one: the one-state kernels keep
        their work arrays in a stack frame of that size (:mod:`armdyn._stack`)."""
        states = self._states(args, names)
        if states[0].ndim == 1:
            res = np.empty(shape) if out is None else self._out(out, shape)
            try:
                if self._n > STACK_JOINTS:   # beyond the one-state kernels' stack frame
                    res[...] = batch(pk, *[s[None] for s in states])[0]
                    if not np.isfinite(res).all():   # (the one-state kernels check it)
                        raise ValueError
                else:
                    single(pk, *states, res)
            except ValueError:
                raise self._not_finite(method, states, names) from None
            return res
        full = (states[0].shape[0], *shape)
        target = None if out is None else self._out(out, full)
        try:
            res = batch(pk, *states)
        except ValueError:
            raise self._not_finite(method, states, names) from None
        if not np.isfinite(res).all():
            raise self._not_finite(method, states, names)
        if target is None:
            return res
        target[...] = res
        return target

    def _per_state(self, method: str, fn: Callable[..., FloatArray], args: tuple[ArrayLike, ...],
                   names: tuple[str, ...], out: Any) -> FloatArray:
        """``fn(*states)`` for one state, stacked over a batch (methods without a batched
        kernel), with the same checks as :meth:`_dispatch`."""
        states = self._states(args, names)
        try:
            if states[0].ndim == 1:
                res = fn(*states)
            else:
                res = np.stack([fn(*row) for row in zip(*states)]) if len(states[0]) else \
                    np.empty((0, *fn(*[np.zeros(self._n)] * len(states)).shape))
        except ValueError:
            raise self._not_finite(method, states, names) from None
        if not np.isfinite(res).all():
            raise self._not_finite(method, states, names)
        if out is None:
            return res
        target = self._out(out, res.shape)
        target[...] = res
        return target

    def _frame_index(self, frame: int | str) -> int:
        """Link frame index 0..n (0 the base, k the link frame moved by joints 1..k), or
        n + 1 for the end frame; ``frame`` may be an index, a link name, "base" or "end"."""
        n = self._n
        if isinstance(frame, str):
            if frame == "base":
                return 0
            if frame == "end":
                return n + 1
            names = list(self.model.link_names)
            if frame in names:
                return names.index(frame) + 1
            raise ValueError(f"frame: unknown frame {frame!r}; expected 'base', 'end', an index "
                             f"0..{n} or one of {names}")
        if isinstance(frame, (bool, np.bool_)) or not isinstance(frame, (int, np.integer)):
            raise ValueError(f"frame: expected an index 0..{n} or a link name, got {frame!r}")
        if not 0 <= int(frame) <= n:
            raise ValueError(f"frame: index must be in 0..{n}, got {frame}")
        return int(frame)

    # --------------------------------------------------------------- kinematics
    def forward_kinematics(self, q: ArrayLike, *, out: FloatArray | None = None) -> FloatArray:
        """(4, 4) pose of the end frame in the base frame, or (N, 4, 4) for a batch."""
        res = _empty((4, 4)) if out is None else out
        try:
            _fk.end_pose(self._pk_full, q, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("forward_kinematics", _fk.end_pose, _fk.end_pose_batch,
                              self._pk_full, (q,), ("q",), (4, 4), out)

    def _joint_poses1(self, q: FloatArray) -> FloatArray:
        T = _fk.joint_frame_poses(self._pk_full, q)
        return T

    def joint_poses(self, q: ArrayLike, *, out: FloatArray | None = None) -> FloatArray:
        """(n, 4, 4) poses of the joint frames J_i (the frames the joint axes live in) in the
        base frame; (N, n, 4, 4) for a batch."""
        return self._per_state("joint_poses", self._joint_poses1, (q,), ("q",), out)

    def _link_poses1(self, q: FloatArray) -> FloatArray:
        J = _fk.joint_frame_poses(self._pk_full, q)
        res = np.empty((self._n + 1, 4, 4))
        res[0] = np.eye(4)
        res[1:] = J @ self.model.link_offset
        return res

    def link_poses(self, q: ArrayLike, *, out: FloatArray | None = None) -> FloatArray:
        """(n + 1, 4, 4): the base frame (frame 0), then each link frame 1..n in the base frame
        (for DH robots these are DH frames 0..n); (N, n + 1, 4, 4) for a batch."""
        return self._per_state("link_poses", self._link_poses1, (q,), ("q",), out)

    def frame_pose(self, q: ArrayLike, frame: int | str, *,
                   out: FloatArray | None = None) -> FloatArray:
        """(4, 4) pose in the base frame of one frame: a link frame (index 0..n as in
        :meth:`link_poses`, or a link name), "base" or "end"; (N, 4, 4) for a batch."""
        k = self._frame_index(frame)
        if k == self._n + 1:
            return self.forward_kinematics(q, out=out)
        return self._per_state("frame_pose", lambda qa: self._link_poses1(qa)[k], (q,), ("q",),
                               out)

    def _frame_jacobian1(self, q: FloatArray, k: int, reference: str) -> FloatArray:
        n = self._n
        Jp = _fk.joint_frame_poses(self._pk_full, q)
        if k == n + 1:
            F = np.empty((4, 4))
            _fk.end_pose(self._pk_full, q, F)
            moved = n
        elif k == 0:
            F = np.eye(4)
            moved = 0
        else:
            F = Jp[k - 1] @ self.model.link_offset[k - 1]
            moved = k
        J = np.zeros((6, n))
        z = np.einsum("nij,nj->ni", Jp[:, :3, :3], self.model.axis)
        origin = np.zeros(3) if reference == "world" else F[:3, 3]
        for j in range(moved):
            if self.model.joint_types[j] == 0:
                J[:3, j] = np.cross(z[j], origin - Jp[j, :3, 3])
                J[3:, j] = z[j]
            else:
                J[:3, j] = z[j]
        if reference == "local":
            R = F[:3, :3]
            J[:3] = R.T @ J[:3]
            J[3:] = R.T @ J[3:]
        return J

    def frame_jacobian(self, q: ArrayLike, frame: int | str, *,
                       reference: str = "local_world_aligned",
                       out: FloatArray | None = None) -> FloatArray:
        """(6, n) Jacobian [J_v; J_ω] of a frame (as in :meth:`frame_pose`), in Pinocchio's
        reference frames: "local_world_aligned" (velocity of the frame's origin, base axes:
        :meth:`jacobian` for "end"), "world" (spatial velocity at the base origin, base axes)
        or "local" (velocity of the frame's origin in the frame's own axes); (N, 6, n) for a
        batch."""
        k = self._frame_index(frame)
        ref = str(reference).lower()
        if ref not in REFERENCE_FRAMES:
            raise ValueError(f"reference: must be one of {', '.join(REFERENCE_FRAMES)}, "
                             f"got {reference!r}")
        return self._per_state("frame_jacobian", lambda qa: self._frame_jacobian1(qa, k, ref),
                               (q,), ("q",), out)

    def jacobian(self, q: ArrayLike, *, out: FloatArray | None = None) -> FloatArray:
        """(6, n) geometric Jacobian [J_P; J_O] of the end frame's origin in the base frame
        (v = J_P q̇ [m/s], ω = J_O q̇ [rad/s]); (N, 6, n) for a batch."""
        res = _empty((6, self._n)) if out is None else out
        try:
            _jac.jacobian(self._pk_full, q, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("jacobian", _jac.jacobian, _jac.jacobian_batch, self._pk_full,
                              (q,), ("q",), (6, self._n), out)

    def jacobian_dot(self, q: ArrayLike, qd: ArrayLike, *,
                     out: FloatArray | None = None) -> FloatArray:
        """(6, n) time derivative J̇(q, q̇) of :meth:`jacobian`; (N, 6, n) for a batch."""
        return self._per_state("jacobian_dot",
                               lambda qa, qda: _jdot.jacobian_dot(self._pk_full, qa, qda),
                               (q, qd), ("q", "qd"), out)

    def jacobian_dot_qdot(self, q: ArrayLike, qd: ArrayLike, *,
                          out: FloatArray | None = None) -> FloatArray:
        """(6,) J̇(q, q̇) q̇: the end frame's classical linear [m/s²] and angular [rad/s²]
        acceleration at q̈ = 0, base frame (computed recursively); (N, 6) for a batch."""
        res = _empty(6) if out is None else out
        try:
            _jdot.jdqd(self._pk_full, q, qd, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("jacobian_dot_qdot", _jdot.jdqd, _jdot.jdqd_batch, self._pk_full,
                              (q, qd), ("q", "qd"), (6,), out)

    def task_terms(self, q: ArrayLike, qd: ArrayLike, *,
                   out: tuple[FloatArray, FloatArray, FloatArray] | None = None
                   ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """End pose (4, 4), Jacobian (6, n) and J̇q̇ (6,) — base frame — in one compiled pass:
        what a task-space controller needs each tick (with :meth:`inverse_dynamics` for
        B(q) y + N(q, q̇) = RNEA(q, q̇, y)); (N, 4, 4), (N, 6, n), (N, 6) for a batch.
        ``out``: a tuple of the three output arrays."""
        n = self._n
        try:
            T, J, a = (_empty((4, 4)), _empty((6, n)), _empty(6)) if out is None else out
            _tt.task_terms(self._pk_full, q, qd, T, J, a)
            return T, J, a
        except KERNEL_ARGUMENT_ERRORS:
            pass
        qa, qda = self._states((q, qd), ("q", "qd"))
        lead = () if qa.ndim == 1 else (qa.shape[0],)
        shapes = ((*lead, 4, 4), (*lead, 6, n), (*lead, 6))
        if out is None:
            T, J, a = (np.empty(s) for s in shapes)
        else:
            if not (isinstance(out, tuple) and len(out) == 3):
                raise ValueError("out: expected a tuple (T, J, jdqd) of three arrays")
            T, J, a = (self._out(o, s) for o, s in zip(out, shapes))
        try:
            if qa.ndim == 1:
                _tt.task_terms(self._pk_full, qa, qda, T, J, a)
            else:
                _tt.task_terms_batch(self._pk_full, qa, qda, T, J, a)
                if not (np.isfinite(T).all() and np.isfinite(J).all() and np.isfinite(a).all()):
                    raise ValueError
        except ValueError:
            raise self._not_finite("task_terms", [qa, qda], ("q", "qd")) from None
        return T, J, a

    # ----------------------------------------------------------------- dynamics
    def inverse_dynamics(self, q: ArrayLike, qd: ArrayLike, qdd: ArrayLike, *,
                         gravity: bool = True, armature: bool = True,
                         friction: bool = False, f_ext: ArrayLike | None = None,
                         out: FloatArray | None = None) -> FloatArray:
        """(n,) joint torques τ = B q̈ + C q̇ + g [N·m or N] by RNEA; (N, n) for a batch.

        Args:
            gravity: include the gravity torques g(q).
            armature: include the armature (reflected rotor inertia) · q̈.
            friction: add the description's viscous and Coulomb friction torques
                f_v q̇ + f_c sign(q̇) (what the motors must overcome).
            f_ext: (6,) or (N, 6) wrench [f; μ] that the environment applies to the end link,
                in the base frame, moment about the end frame's origin [N, N·m];
                τ −= Jᵀ f_ext.
        """
        pk = self._pk_full if (gravity is True and armature is True) else \
            self._pk[2 * bool(gravity) + bool(armature)]
        if friction is False and f_ext is None:
            res = _empty(self._n) if out is None else out
            try:
                _rnea.rnea(pk, q, qd, qdd, res)
                return res
            except KERNEL_ARGUMENT_ERRORS:
                pass
        if not friction and f_ext is None:
            return self._dispatch("inverse_dynamics", _rnea.rnea, _rnea.rnea_batch, pk,
                                  (q, qd, qdd), ("q", "qd", "qdd"), (self._n,), out)
        qa, qda, qdda = self._states((q, qd, qdd), ("q", "qd", "qdd"))
        tau = self._dispatch("inverse_dynamics", _rnea.rnea, _rnea.rnea_batch, pk,
                             (qa, qda, qdda), ("q", "qd", "qdd"), (self._n,), None)
        if friction:
            tau += self.friction_torques(qda)
        if f_ext is not None:
            if qa.ndim == 1:
                w = _checks.vector(f_ext, 6, "f_ext")
                tau -= self.jacobian(qa).T @ w
            else:
                w = _checks.as_float_array(f_ext, "f_ext", "6 numbers per state")
                if w.shape != (qa.shape[0], 6) or not np.isfinite(w).all():
                    raise ValueError(f"f_ext: expected finite shape ({qa.shape[0]}, 6), "
                                     f"got {w.shape}")
                tau -= np.einsum("bki,bk->bi", self.jacobian(qa), w)
        if not np.isfinite(tau).all():
            raise self._not_finite("inverse_dynamics", [qa, qda, qdda], ("q", "qd", "qdd"))
        if out is None:
            return tau
        target = self._out(out, tau.shape)
        target[...] = tau
        return target

    def friction_torques(self, qd: ArrayLike, *, out: FloatArray | None = None) -> FloatArray:
        """(n,) viscous + Coulomb friction torques f_v q̇ + f_c sign(q̇) of the description;
        (N, n) for a batch."""
        qda = self._q(qd, "qd")
        res = self.model.viscous * qda + self.model.coulomb * np.sign(qda)
        if not np.isfinite(res).all():
            raise self._not_finite("friction_torques", [qda], ("qd",))
        if out is None:
            return res
        target = self._out(out, res.shape)
        target[...] = res
        return target

    def mass_matrix(self, q: ArrayLike, *, armature: bool = True,
                    out: FloatArray | None = None) -> FloatArray:
        """(n, n) joint-space mass matrix B(q) [kg·m²], symmetric and filled whole, armature on
        the diagonal; (N, n, n) for a batch."""
        pk = self._pk_full if armature is True else self._pk[2]
        res = _empty(self._nn) if out is None else out
        try:
            _crba.crba(pk, q, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("mass_matrix", _crba.crba, _crba.crba_batch, pk, (q,), ("q",),
                              (self._n, self._n), out)

    def _gravity_batch(self, pk: FloatArray, q: FloatArray) -> FloatArray:
        zero = np.zeros_like(q)
        return _rnea.rnea_batch(pk, q, zero, zero)

    def gravity_torques(self, q: ArrayLike, *, out: FloatArray | None = None) -> FloatArray:
        """(n,) gravity torques g(q) [N·m]; (N, n) for a batch."""
        res = _empty(self._n) if out is None else out
        try:
            _rnea.gravity(self._pk[2], q, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("gravity_torques", _rnea.gravity, self._gravity_batch,
                              self._pk[2], (q,), ("q",), (self._n,), out)

    def _nle1(self, pk: FloatArray, q: Any, qd: Any, tau: FloatArray) -> None:
        _rnea.rnea(pk, q, qd, self._zeros, tau)

    def _nle_batch(self, pk: FloatArray, q: FloatArray, qd: FloatArray) -> FloatArray:
        return _rnea.rnea_batch(pk, q, qd, np.zeros_like(q))

    def nonlinear_effects(self, q: ArrayLike, qd: ArrayLike, *,
                          out: FloatArray | None = None) -> FloatArray:
        """(n,) N(q, q̇) = C(q, q̇) q̇ + g(q) (thesis eq. 4.12); (N, n) for a batch."""
        res = _empty(self._n) if out is None else out
        try:
            _rnea.rnea(self._pk[2], q, qd, self._zeros, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("nonlinear_effects", self._nle1, self._nle_batch, self._pk[2],
                              (q, qd), ("q", "qd"), (self._n,), out)

    def coriolis_matrix(self, q: ArrayLike, qd: ArrayLike, *,
                        out: FloatArray | None = None) -> FloatArray:
        """(n, n) C(q, q̇) with C q̇ the velocity-product torques and Ḃ − 2C skew-symmetric
        (the Christoffel-consistent factorisation); (N, n, n) for a batch."""
        res = _empty(self._nn) if out is None else out
        try:
            _cor.coriolis(self._pk_full, q, qd, res)
            return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        return self._dispatch("coriolis_matrix", _cor.coriolis, _cor.coriolis_batch,
                              self._pk_full, (q, qd), ("q", "qd"), (self._n, self._n), out)

    def _aba1(self, pk: FloatArray, q: Any, qd: Any, tau: Any, qdd: FloatArray) -> None:
        if not _aba.aba(pk, q, qd, tau, qdd):
            raise _Singular

    def _aba_batch(self, pk: FloatArray, q: FloatArray, qd: FloatArray, tau: FloatArray
                   ) -> FloatArray:
        qdd, ok = _aba.aba_batch(pk, q, qd, tau)
        if not ok:
            raise _Singular
        return qdd

    def forward_dynamics(self, q: ArrayLike, qd: ArrayLike, tau: ArrayLike, *,
                         gravity: bool = True, armature: bool = True,
                         out: FloatArray | None = None) -> FloatArray:
        """(n,) joint accelerations q̈ = B⁻¹(τ − C q̇ − g); (N, n) for a batch.

        Computed by the articulated-body algorithm (:mod:`armdyn.dynamics.aba`, O(n));
        :mod:`armdyn.dynamics.forward` keeps the CRBA + Cholesky path as the cross-check.

        Raises:
            ValueError: B(q) is singular (a joint moves no mass).
        """
        pk = self._pk_full if (gravity is True and armature is True) else \
            self._pk[2 * bool(gravity) + bool(armature)]
        res = _empty(self._n) if out is None else out
        try:
            if _aba.aba(pk, q, qd, tau, res):
                return res
        except KERNEL_ARGUMENT_ERRORS:
            pass
        try:
            return self._dispatch("forward_dynamics", self._aba1, self._aba_batch, pk,
                                  (q, qd, tau), ("q", "qd", "tau"), (self._n,), out)
        except _Singular:
            raise ValueError("forward_dynamics: the mass matrix is singular at q "
                             "(a joint moves no mass or inertia)") from None

    # ------------------------------------------------------------------- energy
    def kinetic_energy(self, q: ArrayLike, qd: ArrayLike, *,
                       armature: bool = True) -> float | FloatArray:
        """½ q̇ᵀ B(q) q̇ [J]; (N,) for a batch."""
        qa, qda = self._states((q, qd), ("q", "qd"))
        B = self.mass_matrix(qa, armature=armature)
        e = 0.5 * np.einsum("...i,...ij,...j->...", qda, B, qda)
        if not np.isfinite(e).all():
            raise self._not_finite("kinetic_energy", [qa, qda], ("q", "qd"))
        return float(e) if qa.ndim == 1 else e

    def _link_coms(self, q: ArrayLike) -> tuple[FloatArray, FloatArray]:
        qa = self._q(q)
        J = self.joint_poses(qa)
        c = np.einsum("...nij,nj->...ni", J[..., :3, :3], self.model.com) + J[..., :3, 3]
        return qa, c

    def potential_energy(self, q: ArrayLike) -> float | FloatArray:
        """−Σ m_i gᵀ c_i(q) [J], c_i the centre of mass of link i in the base frame (zero at
        the base origin's height); (N,) for a batch."""
        qa, c = self._link_coms(q)
        e = -np.sum(self.model.mass * (c @ self.model.gravity), axis=-1)
        return float(e) if qa.ndim == 1 else e

    def center_of_mass(self, q: ArrayLike) -> FloatArray:
        """(3,) centre of mass of the moving links in the base frame [m]; (N, 3) for a
        batch."""
        qa, c = self._link_coms(q)
        mt = float(self.model.mass.sum())
        if mt <= 0:
            return np.zeros(c.shape[:-2] + (3,))
        return np.einsum("n,...ni->...i", self.model.mass, c) / mt
