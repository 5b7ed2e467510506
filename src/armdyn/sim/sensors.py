"""What the controller measures: encoder quantisation, noise, velocity estimate, and the
random latency of each tick. All randomness comes from ``numpy.random.default_rng`` streams
spawned from the run's seed, one stream per effect, so that switching one effect on or off does
not change the draws of another and equal seeds give bit-for-bit equal runs.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from armdyn.model.model import Model
from armdyn.sim.settings import SimSettings

FloatArray = NDArray[np.float64]

__all__ = ["Sensors", "encoder_resolution", "quantise"]


def encoder_resolution(model: Model, counts_per_motor_turn: int) -> FloatArray:
    """(n,) joint resolution of an encoder on the motor shaft: 2π / (counts · gear_ratio) [rad]
    for revolute joints, 1 / (counts · gear_ratio) [m] for prismatic ones (gear_ratio in motor
    turns per metre). ITECH: 2π / (1024 · 140) ≈ 4.38e-5 rad."""
    turn = np.where(model.is_revolute, 2.0 * math.pi, 1.0)
    return turn / (float(counts_per_motor_turn) * model.gear_ratio)


def quantise(q: FloatArray, resolution: FloatArray) -> FloatArray:
    """The encoder reading floor(q / resolution) · resolution (a counter truncates)."""
    return np.floor(q / resolution) * resolution


class Sensors:
    """The measurement chain of one run.

    Args:
        model: the plant's model (gear ratios, joint types).
        settings: quantisation, noise, velocity source, seed, jitter.
    """

    def __init__(self, model: Model, settings: SimSettings) -> None:
        self._s = settings
        self._n = model.dof
        self._res = (None if settings.encoder_counts_per_motor_turn is None
                     else encoder_resolution(model, settings.encoder_counts_per_motor_turn))
        self._period = 1.0 / settings.control_rate_hz
        self.reset()

    @property
    def resolution(self) -> FloatArray | None:
        """(n,) encoder resolution, or None without quantisation."""
        return None if self._res is None else self._res.copy()

    def reset(self) -> None:
        """Restart the random streams from the seed and forget the last reading."""
        ss = np.random.SeedSequence(self._s.seed)
        pos, vel, lat = ss.spawn(3)
        self._rng_pos = np.random.default_rng(pos)
        self._rng_vel = np.random.default_rng(vel)
        self._rng_lat = np.random.default_rng(lat)
        self._last_q: FloatArray | None = None

    def measure(self, q: FloatArray, qd: FloatArray) -> tuple[FloatArray, FloatArray]:
        """(q_measured, q̇_measured) from the true state at a controller tick (new arrays)."""
        s = self._s
        qm = quantise(q, self._res) if self._res is not None else q.copy()
        if s.position_noise_std > 0:
            qm += self._rng_pos.normal(0.0, s.position_noise_std, self._n)
        if s.velocity_from == "difference" and self._last_q is not None:
            qdm = (qm - self._last_q) / self._period
        else:
            qdm = qd.copy()
        if s.velocity_noise_std > 0:
            qdm += self._rng_vel.normal(0.0, s.velocity_noise_std, self._n)
        self._last_q = qm
        return qm, qdm

    def latency(self) -> float:
        """This tick's sensor-to-actuator latency [s]: delay_s + |N(0, jitter_s²)|."""
        if self._s.jitter_s > 0:
            return self._s.delay_s + abs(float(self._rng_lat.normal(0.0, self._s.jitter_s)))
        return self._s.delay_s

    def tables(self, ticks: int, dt: float) -> tuple[FloatArray, FloatArray, NDArray[np.int64]]:
        """The random draws of the first ``ticks`` controller ticks, made up front from fresh
        streams (the draws do not depend on the state): (ticks, n) position noise, (ticks, n)
        velocity noise (zeros where the noise is off) and (ticks,) int64 latencies in whole
        physics steps of ``dt`` [s]. Row k equals what :meth:`measure` adds and
        ``round(latency() / dt)`` at tick k after :meth:`reset`, bit for bit (the same calls
        in the same order). Leaves the streams reset."""
        s, n = self._s, self._n
        self.reset()
        pos = np.zeros((ticks, n))
        vel = np.zeros((ticks, n))
        if s.position_noise_std > 0:
            for k in range(ticks):
                pos[k] = self._rng_pos.normal(0.0, s.position_noise_std, n)
        if s.velocity_noise_std > 0:
            for k in range(ticks):
                vel[k] = self._rng_vel.normal(0.0, s.velocity_noise_std, n)
        lat = np.empty(ticks, dtype=np.int64)
        if s.jitter_s > 0:
            for k in range(ticks):
                lat[k] = int(round(self.latency() / dt))
        else:
            lat[:] = int(round(s.delay_s / dt))
        self.reset()
        return pos, vel, lat
