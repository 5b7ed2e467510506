"""Circular paths in task space (the thesis §5 scenario: a 10 cm circle at 0.86 m/s peak)."""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numpy.typing import ArrayLike

from armdyn.errors import TrajectoryError
from armdyn.trajectory import _validate
from armdyn.trajectory.base import FloatArray, TaskSample
from armdyn.trajectory.sampling import TaskSamples
from armdyn.trajectory.timing import (MAX_DURATION, MIN_DURATION, LawLike, TimingLaw,
                                     resolve_law, timing_law)

__all__ = ["Circle", "MIN_LENGTH", "plane_basis"]

#: shortest path a circle or arc accepts [m] (radius · arc)
MIN_LENGTH = 1.0e-9


def plane_basis(normal: ArrayLike) -> tuple[FloatArray, FloatArray]:
    """Orthonormal (u, v), each (3,), spanning the plane with unit normal n = u × v.

    u is the base x axis projected onto the plane (the base y axis if x is within ~25° of the
    normal), so that a circle's ``start_angle`` has a definite meaning.

    Raises:
        TrajectoryError: a zero or non-finite normal.
    """
    n = _validate.vector(normal, 3, "normal")
    norm = float(np.linalg.norm(n))
    if norm < 1e-12:
        raise TrajectoryError("normal: a zero vector gives no plane")
    n = n / norm
    ref = np.array([1.0, 0.0, 0.0]) if abs(n[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    u = ref - (ref @ n) * n
    u /= np.linalg.norm(u)
    return u, np.cross(n, u)


def _basis_from(u: ArrayLike, v: ArrayLike) -> tuple[FloatArray, FloatArray]:
    a = _validate.vector(u, 3, "basis[0]")
    b = _validate.vector(v, 3, "basis[1]")
    na = float(np.linalg.norm(a))
    if na < 1e-12:
        raise TrajectoryError("basis[0]: a zero vector gives no direction")
    a = a / na
    b = b - (b @ a) * a
    nb = float(np.linalg.norm(b))
    if nb < 1e-9 * max(1.0, float(np.linalg.norm(v))):
        raise TrajectoryError("basis: the two vectors are parallel (or zero) and span no plane")
    return a, b / nb


class Circle:
    """A circular arc traversed with a timing law on its arc length, at constant orientation.

    Position: p(s) = c + ρ (cos α u + sin α v), α = θ_0 + σ s / ρ, with s(t) = L r(t) the arc
    length [m] travelled, L = ρ |arc| and σ = +1 (counter-clockwise about n = u × v) or −1.
    Then ṗ = ṡ e_t and p̈ = s̈ e_t − (ṡ² / ρ) e_r, with e_r = cos α u + sin α v and
    e_t = σ (−sin α u + cos α v): tangential plus centripetal acceleration. ω = ω̇ = 0.

    Args:
        center: (3,) c [m], base frame.
        radius: ρ [m], > 0.
        normal: (3,) plane normal n; u, v from :func:`plane_basis`. Default: base z.
        basis: (u, v) two (3,) vectors spanning the plane, instead of ``normal``; u is
            normalised and v made orthogonal to it (Gram–Schmidt).
        start_angle: θ_0 [rad], measured from u towards v.
        direction: +1 / ``"ccw"`` or −1 / ``"cw"`` about n = u × v.
        arc: angle swept [rad], > 0 (default 2π: one full circle).
        law: timing law kind on the arc length (name, class or instance; default ``"quintic"``).
        duration: t_f [s]. Exactly one of ``duration`` and ``peak_speed`` (or a TimingLaw
            instance as ``law`` and neither).
        peak_speed: max ‖ṗ‖ [m/s]; t_f = L · k_v / peak_speed with k_v the law's velocity
            factor, so the peak speed is met exactly.
        rotation: (3, 3) constant orientation of the end frame (default identity).

    Raises:
        TrajectoryError: NaN, non-positive radius / arc / duration / peak speed, zero normal,
            parallel basis vectors, or both or neither of ``duration`` / ``peak_speed``.
    """

    def __init__(
        self,
        center: ArrayLike,
        radius: float,
        *,
        normal: ArrayLike | None = None,
        basis: tuple[ArrayLike, ArrayLike] | None = None,
        start_angle: float = 0.0,
        direction: Literal[1, -1, "ccw", "cw"] = 1,
        arc: float = 2.0 * math.pi,
        law: LawLike = "quintic",
        duration: float | None = None,
        peak_speed: float | None = None,
        rotation: ArrayLike | None = None,
    ) -> None:
        self._c = _validate.vector(center, 3, "center")
        self._rho = _validate.scalar(radius, "radius", positive=True)
        if normal is not None and basis is not None:
            raise TrajectoryError("normal, basis: give one of them, not both")
        if basis is not None:
            if len(basis) != 2:
                raise TrajectoryError(f"basis: expected two vectors (u, v), got {len(basis)}")
            self._u, self._v = _basis_from(basis[0], basis[1])
        else:
            self._u, self._v = plane_basis([0.0, 0.0, 1.0] if normal is None else normal)
        self._theta0 = _validate.scalar(start_angle, "start_angle")
        if direction in (1, "ccw"):
            self._sigma = 1.0
        elif direction in (-1, "cw"):
            self._sigma = -1.0
        else:
            raise TrajectoryError(f"direction: must be 1, -1, 'ccw' or 'cw', got {direction!r}")
        self._arc = _validate.scalar(arc, "arc", positive=True)
        self._length = self._rho * self._arc
        if not self._length >= MIN_LENGTH:
            raise TrajectoryError(f"radius, arc: the path is radius * arc = {self._rho:.3g} m * "
                                  f"{self._arc:.3g} rad = {self._length:.3g} m long; at least "
                                  f"{MIN_LENGTH:g} m")
        self._R = np.eye(3) if rotation is None else _validate.rotation(rotation, "rotation")

        if duration is not None and peak_speed is not None:
            raise TrajectoryError("duration, peak_speed: give one of them, not both")
        if peak_speed is not None:
            v = _validate.scalar(peak_speed, "peak_speed", positive=True)
            template = timing_law(law, 1.0)
            tf = self._length * template.velocity_factor / v
            if not MIN_DURATION <= tf <= MAX_DURATION:
                raise TrajectoryError(f"peak_speed: {v:.3g} m/s on a {self._length:.3g} m path "
                                      f"takes {tf:.3g} s; the duration must be within "
                                      f"[{MIN_DURATION:g}, {MAX_DURATION:g}] s")
            self._law: TimingLaw = template.with_duration(tf)
        else:
            self._law = resolve_law(law, duration)

    # -- geometry ------------------------------------------------------------------------------

    @property
    def duration(self) -> float:
        """t_f [s]."""
        return self._law.duration

    @property
    def law(self) -> TimingLaw:
        """The timing law r(t) on the arc length."""
        return self._law

    @property
    def center(self) -> FloatArray:
        """(3,) c [m]."""
        return self._c.copy()

    @property
    def radius(self) -> float:
        """ρ [m]."""
        return self._rho

    @property
    def basis(self) -> tuple[FloatArray, FloatArray]:
        """(u, v), the orthonormal in-plane axes."""
        return self._u.copy(), self._v.copy()

    @property
    def normal(self) -> FloatArray:
        """(3,) n = u × v (the circle turns counter-clockwise about n when direction = +1)."""
        return np.cross(self._u, self._v)

    @property
    def arc_length(self) -> float:
        """L = ρ · arc [m]."""
        return self._length

    @property
    def rotation(self) -> FloatArray:
        """(3, 3) the constant orientation."""
        return self._R.copy()

    @property
    def peak_speed(self) -> float:
        """max ‖ṗ‖ = L max ṙ [m/s]."""
        return self._length * self._law.peak_velocity

    @property
    def peak_acceleration(self) -> float:
        """max ‖p̈‖ = max sqrt(s̈² + (ṡ²/ρ)²) [m/s²], over a fine grid of τ plus the law's
        breakpoints approached from both sides (relative accuracy ~1e-8)."""
        taus = np.linspace(0.0, 1.0, 20001)
        extra = [x for b in self._law.breakpoints for x in (np.nextafter(b, 0.0), np.nextafter(b, 1.0))]
        tf = self._law.duration
        _, dr, ddr = self._law.shape_many(np.concatenate([taus, np.asarray(extra, dtype=np.float64)]))
        sd, sdd = self._length * dr / tf, self._length * ddr / (tf * tf)
        return float(np.max(np.hypot(sdd, sd * sd / self._rho)))

    def point(self, angle: float) -> FloatArray:
        """(3,) point of the circle at polar angle ``angle`` [rad] from u towards v."""
        a = _validate.scalar(angle, "angle")
        return self._c + self._rho * (math.cos(a) * self._u + math.sin(a) * self._v)

    @property
    def start_position(self) -> FloatArray:
        """(3,) p(0) [m]."""
        return self.point(self._theta0)

    @property
    def end_position(self) -> FloatArray:
        """(3,) p(t_f) [m]."""
        return self.point(self._theta0 + self._sigma * self._arc)

    # -- evaluation ----------------------------------------------------------------------------

    def sample(self, t: float) -> TaskSample:
        """Reference at time ``t`` [s] (clamped to [0, duration])."""
        r, rd, rdd = self._law.evaluate(t)
        L, rho = self._length, self._rho
        s, sd, sdd = L * r, L * rd, L * rdd
        alpha = self._theta0 + self._sigma * s / rho
        ca, sa = math.cos(alpha), math.sin(alpha)
        e_r = ca * self._u + sa * self._v
        e_t = self._sigma * (-sa * self._u + ca * self._v)
        z = np.zeros(3)
        return TaskSample(
            t=float(t),
            position=self._c + rho * e_r,
            rotation=self._R.copy(),
            linear_velocity=sd * e_t,
            angular_velocity=z,
            linear_acceleration=sdd * e_t - (sd * sd / rho) * e_r,
            angular_acceleration=z.copy(),
        )

    def sample_many(self, times: ArrayLike) -> TaskSamples:
        """The reference at ``times`` (N,) [s] (clamped to [0, duration]), in array arithmetic.

        Row k equals :meth:`sample` at ``times[k]``: positions (N, 3) [m], rotations (N, 3, 3),
        linear velocities (N, 3) [m/s] and accelerations (N, 3) [m/s²]; ω = ω̇ = 0.
        """
        t = _validate.times(times)
        r, rd, rdd = self._law.evaluate_many(t)
        L, rho = self._length, self._rho
        s, sd, sdd = L * r, L * rd, L * rdd
        alpha = self._theta0 + self._sigma * s / rho
        ca, sa = np.cos(alpha)[:, None], np.sin(alpha)[:, None]
        e_r = ca * self._u + sa * self._v
        e_t = self._sigma * (-sa * self._u + ca * self._v)
        n = t.size
        return TaskSamples(
            t=t,
            position=self._c + rho * e_r,
            rotation=np.tile(self._R, (n, 1, 1)),
            linear_velocity=sd[:, None] * e_t,
            angular_velocity=np.zeros((n, 3)),
            linear_acceleration=sdd[:, None] * e_t - ((sd * sd / rho)[:, None]) * e_r,
            angular_acceleration=np.zeros((n, 3)),
        )
