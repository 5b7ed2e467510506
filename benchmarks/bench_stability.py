"""Closed-form stability maps (armdyn.control.stability): time a 10,000-cell map.

    python benchmarks/bench_stability.py
"""

from __future__ import annotations

import time

import numpy as np

from armdyn.control.stability import spectral_radius


def main() -> None:
    kp = np.linspace(50.0, 3000.0, 100)
    kd = np.linspace(5.0, 150.0, 100)
    K, D = np.meshgrid(kp, kd)
    spectral_radius(K[:2, :2], D[:2, :2], 100.0, 0.01)       # warm up
    for rate, periods in ((250.0, 0.0), (100.0, 1.0), (50.0, 2.0), (50.0, 1.5)):
        t = time.perf_counter()
        rho = spectral_radius(K, D, rate, periods / rate)
        dt = time.perf_counter() - t
        print(f"{K.size} cells, {rate:g} Hz, delay {periods:g} periods: {dt * 1e3:.1f} ms, "
              f"{(rho < 1).mean() * 100:.1f} % stable")


if __name__ == "__main__":
    main()
