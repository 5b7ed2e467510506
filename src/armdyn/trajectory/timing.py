"""Timing laws r(t): the normalised progress along a path (thesis §4.1.1).

A timing law maps time t [s] on [0, t_f] to progress r ∈ [0, 1] with r(0) = 0, r(t_f) = 1, and
gives ṙ [1/s] and r̈ [1/s²] analytically. A path of length D then moves as s(t) = D r(t)
(thesis eq. 4.1–4.2: q(t) = q_i + r(t)(q_f − q_i)). Outside [0, t_f] the law rests:
r = 0 before, r = 1 after, with zero derivatives.

Each law has a fixed shape on the normalised time τ = t / t_f, so its peak rate and peak
acceleration are ``velocity_factor / t_f`` and ``acceleration_factor / t_f²``. The minimum-time
choice of t_f for a distance D under limits v_max, a_max is the larger of the velocity-limited
and the acceleration-limited time (thesis eq. 4.5); at that t_f the binding limit is met exactly
and the other is respected.

=============  ===================================  ===========  ===============
law            r(τ)                                 ṙ_max·t_f    |r̈|_max·t_f²
=============  ===================================  ===========  ===============
Linear         τ (eq. 4.3)                          1            0 (impulses at the ends)
Cubic          3τ² − 2τ³ (eq. 4.4)                  3/2          6
Quintic        10τ³ − 15τ⁴ + 6τ⁵                    15/8         10/√3
Trapezoidal    accel / cruise / decel, blend β      1/(1−β)      1/(β(1−β))
=============  ===================================  ===========  ===============
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from typing import ClassVar, Literal, TypeAlias, Union

import numpy as np
from numpy.typing import ArrayLike

from armdyn.errors import TrajectoryError
from armdyn.trajectory import _validate
from armdyn.trajectory._validate import FloatArray

LawName = Literal["linear", "cubic", "quintic", "trapezoidal"]

__all__ = [
    "MAX_DURATION",
    "MIN_DURATION",
    "check_duration",
    "TimingLaw",
    "Linear",
    "Cubic",
    "Quintic",
    "Trapezoidal",
    "LawName",
    "LawLike",
    "TIMING_LAWS",
    "timing_law",
    "fastest_timing_law",
    "resolve_law",
]


#: shortest and longest duration a timing law accepts [s]: outside these, 1/t_f² under- or
#: overflows, or a run would need more samples than any log holds
MIN_DURATION = 1.0e-9
MAX_DURATION = 1.0e9


def check_duration(duration: object, name: str = "duration") -> float:
    """A duration t_f [s] in [MIN_DURATION, MAX_DURATION], else TrajectoryError naming ``name``."""
    tf = _validate.scalar(duration, name, positive=True)
    if tf < MIN_DURATION:
        raise TrajectoryError(f"{name}: {tf:.3g} s is shorter than {MIN_DURATION:g} s")
    if tf > MAX_DURATION:
        raise TrajectoryError(f"{name}: {tf:.3g} s is longer than {MAX_DURATION:g} s "
                              f"(a speed or acceleration limit too small?)")
    return tf


class TimingLaw(ABC):
    """Normalised progress r(t) on [0, ``duration``] with analytic ṙ and r̈.

    Subclasses define the shape on τ ∈ [0, 1]; ``duration`` [s] stretches it.
    """

    name: ClassVar[str]

    def __init__(self, duration: float) -> None:
        self._duration = check_duration(duration)

    @property
    def duration(self) -> float:
        """t_f [s]."""
        return self._duration

    # -- shape ---------------------------------------------------------------------------------

    @abstractmethod
    def shape(self, tau: float) -> tuple[float, float, float]:
        """(r, dr/dτ, d²r/dτ²) at normalised time ``tau`` ∈ [0, 1]."""

    def shape_many(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(r, dr/dτ, d²r/dτ²), each (N,), at normalised times ``tau`` (N,) ∈ [0, 1].

        The same numbers as :meth:`shape` sample by sample. This default loops over ``tau``;
        the bundled laws override it with array arithmetic.
        """
        out = np.array([self.shape(float(x)) for x in tau], dtype=np.float64).reshape(-1, 3)
        return out[:, 0].copy(), out[:, 1].copy(), out[:, 2].copy()

    @property
    @abstractmethod
    def velocity_factor(self) -> float:
        """max dr/dτ: the peak rate is ``velocity_factor / duration`` [1/s]."""

    @property
    @abstractmethod
    def acceleration_factor(self) -> float:
        """max |d²r/dτ²|: the peak |r̈| is ``acceleration_factor / duration²`` [1/s²]."""

    @property
    def breakpoints(self) -> tuple[float, ...]:
        """Normalised times τ in (0, 1) where r̈ jumps (empty for polynomial laws)."""
        return ()

    @abstractmethod
    def with_duration(self, duration: float) -> TimingLaw:
        """The same law shape stretched to ``duration`` [s]."""

    # -- evaluation ------------------------------------------------------------------------------

    def evaluate(self, t: float) -> tuple[float, float, float]:
        """(r, ṙ [1/s], r̈ [1/s²]) at time ``t`` [s]; (0, 0, 0) before 0 and (1, 0, 0) after t_f."""
        t = _validate.time(t)
        tf = self._duration
        if t < 0.0:
            return 0.0, 0.0, 0.0
        if t > tf:
            return 1.0, 0.0, 0.0
        r, dr, ddr = self.shape(t / tf)
        return r, dr / tf, ddr / (tf * tf)

    def evaluate_many(self, t: ArrayLike) -> tuple[FloatArray, FloatArray, FloatArray]:
        """(r, ṙ [1/s], r̈ [1/s²]), each (N,), at times ``t`` (N,) [s].

        Equal to :meth:`evaluate` sample by sample: (0, 0, 0) before 0, (1, 0, 0) after t_f,
        and the law's shape on [0, t_f] (both ends included).

        Raises:
            TrajectoryError: ``t`` not a 1-D array of finite numbers.
        """
        ta = _validate.times(t)
        tf = self._duration
        before, after = ta < 0.0, ta > tf
        r, dr, ddr = self.shape_many(np.clip(ta, 0.0, tf) / tf)
        rd = dr / tf
        rdd = ddr / (tf * tf)
        outside = before | after
        if outside.any():
            r = np.where(before, 0.0, np.where(after, 1.0, r))
            rd = np.where(outside, 0.0, rd)
            rdd = np.where(outside, 0.0, rdd)
        return r, rd, rdd

    @property
    def peak_velocity(self) -> float:
        """max ṙ over ``[0, t_f]`` [1/s]."""
        return self.velocity_factor / self._duration

    @property
    def peak_acceleration(self) -> float:
        """max |r̈| over ``[0, t_f]`` [1/s²] (0 for Linear, whose accelerations are end impulses)."""
        return self.acceleration_factor / self._duration**2

    # -- minimum time ----------------------------------------------------------------------------

    @classmethod
    def minimum_time(cls, distance: float, v_max: float, a_max: float) -> float:
        """Shortest t_f [s] moving ``distance`` with |velocity| ≤ ``v_max``, |accel.| ≤ ``a_max``.

        ``distance`` (> 0) and the limits share a unit (m, m/s, m/s² or rad, rad/s, rad/s²).
        For fixed-shape laws t_f = max(k_v D / v_max, sqrt(k_a D / a_max)) with k_v, k_a the
        factors in the module table (thesis eq. 4.5 for Cubic).
        """
        d, v, a = _limits(distance, v_max, a_max)
        proto = cls._prototype()
        t_v = proto.velocity_factor * d / v
        t_a = math.sqrt(proto.acceleration_factor * d / a)
        return max(t_v, t_a)

    @classmethod
    def from_limits(cls, distance: float, v_max: float, a_max: float) -> TimingLaw:
        """The law of this kind with the :meth:`minimum_time` duration."""
        return cls._prototype().with_duration(cls.minimum_time(distance, v_max, a_max))

    @classmethod
    def _prototype(cls) -> TimingLaw:
        return cls(1.0)  # type: ignore[call-arg]

    def __repr__(self) -> str:
        return f"{type(self).__name__}(duration={self._duration!r})"


def _limits(distance: float, v_max: float, a_max: float) -> tuple[float, float, float]:
    d = _validate.scalar(distance, "distance", nonnegative=True)
    if d == 0.0:
        raise TrajectoryError("distance: a zero-length motion has no minimum time; give a duration")
    v = _validate.scalar(v_max, "v_max", positive=True)
    a = _validate.scalar(a_max, "a_max", positive=True)
    return d, v, a


class Linear(TimingLaw):
    """r = t / t_f (thesis eq. 4.3): constant rate, velocity jumps at both ends.

    Its accelerations are impulses at t = 0 and t = t_f, so ``minimum_time`` is set by the
    velocity limit alone (``a_max`` is checked but cannot be honoured at the ends).
    """

    name = "linear"

    def shape(self, tau: float) -> tuple[float, float, float]:
        return tau, 1.0, 0.0

    def shape_many(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.asarray(tau, dtype=np.float64)
        return t.copy(), np.ones_like(t), np.zeros_like(t)

    @property
    def velocity_factor(self) -> float:
        return 1.0

    @property
    def acceleration_factor(self) -> float:
        return 0.0

    def with_duration(self, duration: float) -> Linear:
        return Linear(duration)

    @classmethod
    def minimum_time(cls, distance: float, v_max: float, a_max: float) -> float:
        d, v, _ = _limits(distance, v_max, a_max)
        return d / v


class Cubic(TimingLaw):
    """r = 3τ² − 2τ³ (thesis eq. 4.4): zero end velocities; r̈ = ±6/t_f² at the ends."""

    name = "cubic"

    def shape(self, tau: float) -> tuple[float, float, float]:
        return tau * tau * (3.0 - 2.0 * tau), 6.0 * tau * (1.0 - tau), 6.0 - 12.0 * tau

    def shape_many(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.asarray(tau, dtype=np.float64)
        return t * t * (3.0 - 2.0 * t), 6.0 * t * (1.0 - t), 6.0 - 12.0 * t

    @property
    def velocity_factor(self) -> float:
        return 1.5

    @property
    def acceleration_factor(self) -> float:
        return 6.0

    def with_duration(self, duration: float) -> Cubic:
        return Cubic(duration)


class Quintic(TimingLaw):
    """r = 10τ³ − 15τ⁴ + 6τ⁵: zero end velocities and accelerations.

    Peak rate 15/8 / t_f at τ = 1/2; peak |r̈| = 10/√3 / t_f² at τ = 1/2 ∓ √3/6.
    """

    name = "quintic"

    def shape(self, tau: float) -> tuple[float, float, float]:
        t2 = tau * tau
        r = t2 * tau * (10.0 + tau * (-15.0 + 6.0 * tau))
        dr = 30.0 * t2 * (1.0 - tau) ** 2
        ddr = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau)
        return r, dr, ddr

    def shape_many(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.asarray(tau, dtype=np.float64)
        t2 = t * t
        u = 1.0 - t
        r = t2 * t * (10.0 + t * (-15.0 + 6.0 * t))
        dr = 30.0 * t2 * (u * u)
        ddr = 60.0 * t * u * (1.0 - 2.0 * t)
        return r, dr, ddr

    @property
    def velocity_factor(self) -> float:
        return 1.875

    @property
    def acceleration_factor(self) -> float:
        return 10.0 / math.sqrt(3.0)

    def with_duration(self, duration: float) -> Quintic:
        return Quintic(duration)


class Trapezoidal(TimingLaw):
    """Trapezoidal velocity: constant acceleration for β t_f, cruise, constant deceleration.

    Args:
        duration: t_f [s].
        blend: β = t_blend / t_f ∈ (0, 0.5], the fraction of t_f spent accelerating (and
            again decelerating); β = 0.5 is the triangular (bang-bang) profile.

    Peak rate 1 / ((1 − β) t_f), acceleration ±1 / (β (1 − β) t_f²).
    """

    name = "trapezoidal"

    def __init__(self, duration: float, blend: float = 0.25) -> None:
        super().__init__(duration)
        b = _validate.scalar(blend, "blend", positive=True)
        if b > 0.5:
            raise TrajectoryError(f"blend: must be in (0, 0.5], got {b}")
        self._blend = b
        self._acc = 1.0 / (b * (1.0 - b))

    @property
    def blend(self) -> float:
        """β = t_blend / t_f."""
        return self._blend

    def shape(self, tau: float) -> tuple[float, float, float]:
        b, acc = self._blend, self._acc
        if tau < b:
            return 0.5 * acc * tau * tau, acc * tau, acc
        if tau <= 1.0 - b:
            return (tau - 0.5 * b) / (1.0 - b), 1.0 / (1.0 - b), 0.0
        u = 1.0 - tau
        return 1.0 - 0.5 * acc * u * u, acc * u, -acc

    def shape_many(self, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        t = np.asarray(tau, dtype=np.float64)
        b, acc = self._blend, self._acc
        accel = t < b
        cruise = ~accel & (t <= 1.0 - b)
        u = 1.0 - t
        r = np.where(accel, 0.5 * acc * t * t,
                     np.where(cruise, (t - 0.5 * b) / (1.0 - b), 1.0 - 0.5 * acc * u * u))
        dr = np.where(accel, acc * t, np.where(cruise, 1.0 / (1.0 - b), acc * u))
        ddr = np.where(accel, acc, np.where(cruise, 0.0, -acc))
        return r, dr, ddr

    @property
    def velocity_factor(self) -> float:
        return 1.0 / (1.0 - self._blend)

    @property
    def acceleration_factor(self) -> float:
        return self._acc

    @property
    def breakpoints(self) -> tuple[float, ...]:
        return (self._blend, 1.0 - self._blend)

    def with_duration(self, duration: float) -> Trapezoidal:
        return Trapezoidal(duration, self._blend)

    @classmethod
    def minimum_time(cls, distance: float, v_max: float, a_max: float) -> float:
        """t_f = D/v_max + v_max/a_max if the cruise speed is reached (D > v_max²/a_max, both
        limits met), else the triangular 2 sqrt(D/a_max) (acceleration limit met)."""
        d, v, a = _limits(distance, v_max, a_max)
        if d * a <= v * v:
            return 2.0 * math.sqrt(d / a)
        return d / v + v / a

    @classmethod
    def from_limits(cls, distance: float, v_max: float, a_max: float) -> Trapezoidal:
        """The minimum-time trapezoid; its blend follows from the limits."""
        d, v, a = _limits(distance, v_max, a_max)
        tf = cls.minimum_time(d, v, a)
        if d * a <= v * v:
            return Trapezoidal(tf, 0.5)
        return Trapezoidal(tf, min(0.5, (v / a) / tf))

    def __repr__(self) -> str:
        return f"Trapezoidal(duration={self._duration!r}, blend={self._blend!r})"


TIMING_LAWS: dict[str, type[TimingLaw]] = {
    "linear": Linear,
    "cubic": Cubic,
    "quintic": Quintic,
    "trapezoidal": Trapezoidal,
}

LawLike: TypeAlias = Union[TimingLaw, type[TimingLaw], str]
"""A timing law given as an instance (its shape is kept), a class, or a name."""


def _law_template(law: LawLike) -> TimingLaw:
    if isinstance(law, TimingLaw):
        return law
    if isinstance(law, type) and issubclass(law, TimingLaw):
        return law._prototype()
    if isinstance(law, str) and law.lower() in TIMING_LAWS:
        return TIMING_LAWS[law.lower()]._prototype()
    valid = ", ".join(repr(k) for k in TIMING_LAWS)
    raise TrajectoryError(f"law: unknown timing law {law!r}; valid laws are {valid} (or a TimingLaw)")


def timing_law(law: LawLike, duration: float) -> TimingLaw:
    """A timing law of kind ``law`` lasting ``duration`` [s].

    ``law`` is a name (``"linear"``, ``"cubic"``, ``"quintic"``, ``"trapezoidal"``), a TimingLaw
    class, or a TimingLaw instance whose shape (e.g. a trapezoid's blend) is kept.
    """
    return _law_template(law).with_duration(_validate.scalar(duration, "duration", positive=True))


def _float_array(value: ArrayLike, name: str) -> np.ndarray:
    try:
        return np.atleast_1d(np.asarray(value, dtype=np.float64))
    except (TypeError, ValueError) as exc:
        raise TrajectoryError(f"{name}: expected numbers, got {value!r}") from exc


def _per_coordinate(value: ArrayLike, n: int, name: str) -> np.ndarray:
    arr = _float_array(value, name)
    if arr.shape == (1,):
        arr = np.full(n, arr[0])
    return _validate.vector(arr, n, name)


def fastest_timing_law(
    law: LawLike, distances: ArrayLike, v_max: ArrayLike, a_max: ArrayLike
) -> TimingLaw:
    """Shortest law of kind ``law`` that moves every coordinate i within its limits.

    Coordinate i moves |distances[i]| along the common progress r(t), so its velocity is
    |D_i| ṙ and its acceleration |D_i| r̈. The law must satisfy ṙ ≤ min_i v_i/|D_i| and
    |r̈| ≤ min_i a_i/|D_i| over coordinates with D_i ≠ 0: the slowest coordinate sets t_f and
    meets its binding limit exactly; the others stay under theirs. A Trapezoidal template's
    blend is replaced by the one the limits call for.

    Args:
        law: see :func:`timing_law`.
        distances: (n,) signed or unsigned distances (units of the coordinate).
        v_max, a_max: (n,) positive limits, or scalars applied to every coordinate.

    Raises:
        TrajectoryError: non-positive or NaN limits, or all distances zero (nothing to time).
    """
    d = _float_array(distances, "distances")
    if d.ndim != 1:
        raise TrajectoryError(f"distances: expected a 1-D array, got shape {d.shape}")
    n = d.shape[0]
    d = np.abs(_validate.vector(d, n, "distances"))
    v = _per_coordinate(v_max, n, "v_max")
    a = _per_coordinate(a_max, n, "a_max")
    if (v <= 0.0).any():
        raise TrajectoryError(f"v_max: limits must be > 0, got {v}")
    if (a <= 0.0).any():
        raise TrajectoryError(f"a_max: limits must be > 0, got {a}")
    moving = d > 0.0
    if not moving.any():
        raise TrajectoryError(
            "zero-length motion: every distance is 0, so limits cannot set a duration; give a duration"
        )
    rate = float(np.min(v[moving] / d[moving]))
    accel = float(np.min(a[moving] / d[moving]))
    template = _law_template(law)
    return type(template).from_limits(1.0, rate, accel)


def resolve_law(law: LawLike, duration: float | None) -> TimingLaw:
    """The timing law to use: ``law`` stretched to ``duration``, or the instance as given.

    Raises:
        TrajectoryError: a law given by name or class without a duration.
    """
    if duration is not None:
        return timing_law(law, duration)
    if isinstance(law, TimingLaw):
        return law
    raise TrajectoryError(f"duration: needed when the law is given as {law!r} rather than a TimingLaw")
