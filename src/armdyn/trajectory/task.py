"""Task-space segments: straight lines with interpolated orientation, and holds (thesis §4.1.2).

Everything is expressed in the robot's base frame: positions [m], linear velocities [m/s] and
accelerations [m/s²], angular velocities ω [rad/s] and accelerations ω̇ [rad/s²].
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from armdyn.errors import TrajectoryError
from armdyn.kinematics import rotations as rot
from armdyn.kinematics.so3 import wrap_angles
from armdyn.trajectory import _validate
from armdyn.trajectory.base import FloatArray, TaskSample
from armdyn.trajectory.sampling import TaskSamples
from armdyn.trajectory.timing import LawLike, TimingLaw, fastest_timing_law, resolve_law

OrientationInterpolation = Literal["slerp", "euler"]

__all__ = ["LineSegment", "Hold", "OrientationInterpolation", "euler_reference"]


class LineSegment:
    """Straight-line position with orientation interpolated along the same timing law.

    Position (thesis eq. 4.7): p(t) = p_0 + r(t)(p_1 − p_0), ṗ = ṙ Δp, p̈ = r̈ Δp.

    Orientation, ``orientation="slerp"`` (default, the geodesic): with (k, θ) the axis-angle of
    R_0ᵀ R_1 (k in R_0's frame), R(t) = R_0 exp(r(t) θ S(k)), ω = ṙ θ R_0 k and
    ω̇ = r̈ θ R_0 k: the end frame turns about one fixed axis, the shortest way.

    Orientation, ``orientation="euler"`` (thesis eq. 4.8): φ(t) = φ_0 + r(t)(φ_1 − φ_0) for the
    Euler angles of ``euler_sequence``; R = R(φ), ω = T(φ) φ̇, ω̇ = T(φ) φ̈ + Ṫ(φ, φ̇) φ̇. The end
    angles come from :func:`~armdyn.kinematics.rotations.rotation_to_euler` (standard branch),
    with φ_1's first and third angles shifted by multiples of 2π to lie within π of φ_0's, unless
    ``euler_start`` / ``euler_end`` are given. :meth:`euler` returns φ, φ̇, φ̈.

    Duration: give ``duration`` [s]; or limits, for the minimum time in which ‖ṗ‖ ≤ ``v_max``
    [m/s], ‖p̈‖ ≤ ``a_max`` [m/s²] and, if given, the rotation rate ≤ ``omega_max`` [rad/s] and
    its acceleration ≤ ``alpha_max`` [rad/s²] (for slerp these bound ‖ω‖, ‖ω̇‖; for Euler
    interpolation they bound each |φ̇_i|, |φ̈_i|); or pass a TimingLaw instance as ``law``.

    Args:
        p_start, p_end: (3,) positions [m].
        R_start, R_end: (3, 3) rotation matrices.
        law: timing law kind (name, class, or instance; default ``"quintic"``).

    Raises:
        TrajectoryError: bad arrays, non-rotations, t_f ≤ 0, non-positive limits, both a
            duration and limits, or limits on a segment that does not move.
    """

    def __init__(
        self,
        p_start: ArrayLike,
        R_start: ArrayLike,
        p_end: ArrayLike,
        R_end: ArrayLike,
        *,
        duration: float | None = None,
        v_max: float | None = None,
        a_max: float | None = None,
        omega_max: float | None = None,
        alpha_max: float | None = None,
        law: LawLike = "quintic",
        orientation: OrientationInterpolation = "slerp",
        euler_sequence: str = "ZYZ",
        euler_start: ArrayLike | None = None,
        euler_end: ArrayLike | None = None,
    ) -> None:
        self._p0 = _validate.vector(p_start, 3, "p_start")
        self._p1 = _validate.vector(p_end, 3, "p_end")
        self._R0 = _validate.rotation(R_start, "R_start")
        self._R1 = _validate.rotation(R_end, "R_end")
        self._dp = self._p1 - self._p0
        if orientation not in ("slerp", "euler"):
            raise TrajectoryError(f"orientation: must be 'slerp' or 'euler', got {orientation!r}")
        self._mode: OrientationInterpolation = orientation
        try:
            self._seq = rot.check_euler_sequence(euler_sequence)
        except ValueError as exc:
            raise TrajectoryError(str(exc)) from exc

        if orientation == "slerp":
            if euler_start is not None or euler_end is not None:
                raise TrajectoryError("euler_start/euler_end: only used with orientation='euler'")
            axis, angle = rot.rotation_to_axis_angle(self._R0.T @ self._R1)
            self._angle = angle
            self._w = angle * (self._R0 @ axis)  # rotation vector of R_1 R_0ᵀ, base frame
            angular_distance: FloatArray = np.array([angle])
        else:
            self._phi0 = self._given_euler(euler_start, self._R0, "euler_start")
            self._phi1 = self._given_euler(euler_end, self._R1, "euler_end")
            if euler_end is None:
                delta = self._phi1 - self._phi0
                delta[[0, 2]] = wrap_angles(delta[[0, 2]])
                self._phi1 = self._phi0 + delta
            self._dphi = self._phi1 - self._phi0
            angular_distance = np.abs(self._dphi)

        limits = (v_max, a_max, omega_max, alpha_max)
        if duration is not None and any(x is not None for x in limits):
            raise TrajectoryError("duration: give either a duration or limits, not both")
        if duration is None and any(x is not None for x in limits):
            self._law = self._fit(angular_distance, v_max, a_max, omega_max, alpha_max, law)
        else:
            self._law = resolve_law(law, duration)

    def _given_euler(self, value: ArrayLike | None, R: FloatArray, name: str) -> FloatArray:
        if value is None:
            return rot.rotation_to_euler(R, self._seq)
        phi = _validate.vector(value, 3, name)
        if not np.allclose(rot.euler_to_rotation(phi, self._seq), R, atol=1e-6):
            raise TrajectoryError(f"{name}: the Euler angles {phi} do not describe the given rotation")
        return phi

    def _fit(
        self,
        angular: FloatArray,
        v_max: float | None,
        a_max: float | None,
        omega_max: float | None,
        alpha_max: float | None,
        law: LawLike,
    ) -> TimingLaw:
        if (v_max is None) != (a_max is None):
            raise TrajectoryError("v_max, a_max: give both linear limits or neither")
        if (omega_max is None) != (alpha_max is None):
            raise TrajectoryError("omega_max, alpha_max: give both angular limits or neither")
        dist, vel, acc = [], [], []
        length = float(np.linalg.norm(self._dp))
        if v_max is not None:
            vel.append(_validate.scalar(v_max, "v_max", positive=True))
            acc.append(_validate.scalar(a_max, "a_max", positive=True))
            dist.append(length)
        elif length > 0.0:
            raise TrajectoryError("v_max, a_max: needed to time a segment whose position moves")
        if omega_max is not None:
            w = _validate.scalar(omega_max, "omega_max", positive=True)
            al = _validate.scalar(alpha_max, "alpha_max", positive=True)
            for d in angular:
                dist.append(float(d))
                vel.append(w)
                acc.append(al)
        return fastest_timing_law(law, dist, vel, acc)

    @classmethod
    def from_pose_vectors(
        cls, x_start: ArrayLike, x_end: ArrayLike, *, euler_sequence: str = "ZYZ", **kwargs: object
    ) -> LineSegment:
        """Segment between pose vectors X = [p; φ] (6,) (thesis eq. 4.6), Euler-interpolated.

        The given Euler angles are interpolated as they are (no branch change, no unwrapping).
        Other keyword arguments are those of :class:`LineSegment`.
        """
        xi = _validate.vector(x_start, 6, "x_start")
        xf = _validate.vector(x_end, 6, "x_end")
        try:
            Ri = rot.euler_to_rotation(xi[3:], euler_sequence)
            Rf = rot.euler_to_rotation(xf[3:], euler_sequence)
        except ValueError as exc:
            raise TrajectoryError(str(exc)) from exc
        return cls(
            xi[:3], Ri, xf[:3], Rf, orientation="euler", euler_sequence=euler_sequence,
            euler_start=xi[3:], euler_end=xf[3:], **kwargs,  # type: ignore[arg-type]
        )

    # -- properties ----------------------------------------------------------------------------

    @property
    def duration(self) -> float:
        """t_f [s]."""
        return self._law.duration

    @property
    def law(self) -> TimingLaw:
        """The timing law r(t)."""
        return self._law

    @property
    def orientation(self) -> OrientationInterpolation:
        """``"slerp"`` or ``"euler"``."""
        return self._mode

    @property
    def euler_sequence(self) -> str:
        """Euler sequence used for ``orientation="euler"`` (and for :meth:`euler`)."""
        return self._seq

    @property
    def length(self) -> float:
        """‖p_1 − p_0‖ [m]."""
        return float(np.linalg.norm(self._dp))

    @property
    def rotation_angle(self) -> float:
        """Angle [rad] of R_0ᵀ R_1 (the geodesic distance between the end orientations)."""
        return rot.geodesic_angle(self._R0, self._R1)

    @property
    def peak_speed(self) -> float:
        """max ‖ṗ‖ [m/s]."""
        return self.length * self._law.peak_velocity

    @property
    def peak_acceleration(self) -> float:
        """max ‖p̈‖ [m/s²] (0 for a Linear law, whose accelerations are end impulses)."""
        return self.length * self._law.peak_acceleration

    # -- evaluation ----------------------------------------------------------------------------

    def euler(self, t: float) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(φ, φ̇, φ̈), each (3,), of the interpolated Euler angles at ``t`` [s] (Euler mode only).

        Raises:
            TrajectoryError: the segment interpolates with slerp (use :func:`euler_reference`).
        """
        if self._mode != "euler":
            raise TrajectoryError("euler: this segment uses slerp; use euler_reference(sample, seq)")
        r, rd, rdd = self._law.evaluate(t)
        return self._phi0 + r * self._dphi, rd * self._dphi, rdd * self._dphi

    def sample(self, t: float) -> TaskSample:
        """Reference at time ``t`` [s] (clamped to [0, duration])."""
        r, rd, rdd = self._law.evaluate(t)
        if self._mode == "slerp":
            R = rot.rotation_exp(r * self._w) @ self._R0
            omega = rd * self._w
            omegad = rdd * self._w
        else:
            phi = self._phi0 + r * self._dphi
            phid = rd * self._dphi
            phidd = rdd * self._dphi
            R = rot.euler_to_rotation(phi, self._seq)
            T = rot.euler_rate_matrix(phi, self._seq)
            omega = T @ phid
            omegad = T @ phidd + rot.euler_rate_matrix_dot(phi, phid, self._seq) @ phid
        return TaskSample(
            t=float(t),
            position=self._p0 + r * self._dp,
            rotation=R,
            linear_velocity=rd * self._dp,
            angular_velocity=omega,
            linear_acceleration=rdd * self._dp,
            angular_acceleration=omegad,
        )

    def sample_many(self, times: ArrayLike) -> TaskSamples:
        """The reference at ``times`` (N,) [s] (clamped to [0, duration]), in array arithmetic.

        Row k equals :meth:`sample` at ``times[k]``: positions (N, 3) [m], rotations (N, 3, 3),
        velocities (N, 3) [m/s, rad/s], accelerations (N, 3) [m/s², rad/s²].
        """
        t = _validate.times(times)
        r, rd, rdd = self._law.evaluate_many(t)
        r_, rd_, rdd_ = r[:, None], rd[:, None], rdd[:, None]
        if self._mode == "slerp":
            R = rot.rotation_exp_many(r_ * self._w) @ self._R0
            omega = rd_ * self._w
            omegad = rdd_ * self._w
        else:
            phi = self._phi0 + r_ * self._dphi
            phid = rd_ * self._dphi
            phidd = rdd_ * self._dphi
            R = rot.euler_to_rotation_many(phi, self._seq)
            T = rot.euler_rate_matrix_many(phi, self._seq)
            Td = rot.euler_rate_matrix_dot_many(phi, phid, self._seq)
            omega = np.einsum("nij,nj->ni", T, phid)
            omegad = np.einsum("nij,nj->ni", T, phidd) + np.einsum("nij,nj->ni", Td, phid)
        return TaskSamples(
            t=t,
            position=self._p0 + r_ * self._dp,
            rotation=R,
            linear_velocity=rd_ * self._dp,
            angular_velocity=omega,
            linear_acceleration=rdd_ * self._dp,
            angular_acceleration=omegad,
        )


class Hold:
    """Rest at a fixed pose for ``duration`` [s] (zero velocities and accelerations).

    Args:
        pose: (4, 4) homogeneous transform base <- end frame.
        duration: [s], > 0.
    """

    def __init__(self, pose: ArrayLike, duration: float) -> None:
        T = _validate.matrix(pose, (4, 4), "pose")
        self._p = T[:3, 3].copy()
        self._R = _validate.rotation(T[:3, :3], "pose rotation")
        self._duration = _validate.scalar(duration, "duration", positive=True)

    @classmethod
    def at(cls, position: ArrayLike, rotation: ArrayLike, duration: float) -> Hold:
        """Hold at ``position`` (3,) [m] and ``rotation`` (3, 3)."""
        p = _validate.vector(position, 3, "position")
        R = _validate.rotation(rotation, "rotation")
        return cls(rot.homogeneous(R, p), duration)

    @property
    def duration(self) -> float:
        """[s]."""
        return self._duration

    def sample(self, t: float) -> TaskSample:
        """The held pose, with zero velocity and acceleration, at any ``t`` [s]."""
        _validate.time(t)
        z = np.zeros(3)
        return TaskSample(
            t=float(t), position=self._p.copy(), rotation=self._R.copy(), linear_velocity=z,
            angular_velocity=z.copy(), linear_acceleration=z.copy(), angular_acceleration=z.copy(),
        )

    def sample_many(self, times: ArrayLike) -> TaskSamples:
        """The held pose at every one of ``times`` (N,) [s]: positions (N, 3) [m], rotations
        (N, 3, 3), zero (N, 3) velocities and accelerations."""
        t = _validate.times(times)
        n = t.size
        return TaskSamples(
            t=t, position=np.tile(self._p, (n, 1)), rotation=np.tile(self._R, (n, 1, 1)),
            linear_velocity=np.zeros((n, 3)), angular_velocity=np.zeros((n, 3)),
            linear_acceleration=np.zeros((n, 3)), angular_acceleration=np.zeros((n, 3)),
        )


def euler_reference(
    sample: TaskSample, seq: str = "ZYZ", *, singular_tol: float = 1e-6
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Euler-angle form (φ, φ̇, φ̈), each (3,), of a task sample's orientation reference.

    φ = rotation_to_euler(R) (standard branch), φ̇ = T(φ)⁻¹ ω, φ̈ = T(φ)⁻¹ (ω̇ − Ṫ(φ, φ̇) φ̇):
    what an Euler-angle controller (thesis eq. 4.20–4.24) needs from any TaskTrajectory.

    Raises:
        TrajectoryError: at (within ``singular_tol`` of) a representation singularity, where
            T(φ) cannot be inverted, or for an unknown sequence.
    """
    try:
        phi = rot.rotation_to_euler(sample.rotation, seq)
        T = rot.euler_rate_matrix(phi, seq)
    except ValueError as exc:
        raise TrajectoryError(str(exc)) from exc
    if abs(np.linalg.det(T)) < singular_tol:
        raise TrajectoryError(
            f"euler_reference: orientation at t = {sample.t} is at a {seq} Euler-angle singularity"
        )
    phid = np.linalg.solve(T, sample.angular_velocity)
    Td = rot.euler_rate_matrix_dot(phi, phid, seq)
    phidd = np.linalg.solve(T, sample.angular_acceleration - Td @ phid)
    return phi, phid, phidd
