"""Soak: many ``simulate`` runs in a row with random valid options, in one process.

    python benchmarks/soak_simulate.py                 # 200 runs; writes benchmarks/results/soak_simulate.json
    python benchmarks/soak_simulate.py --runs 50

Each run draws its options (backend, rates, delay, jitter, encoder, noise, velocity estimate,
integrator, payload and its schedule, friction, mass error, controller gains and inverse) from a
seeded generator, runs the circle scenario for a random part of its length with the current
folder set to an empty temporary folder, and checks afterwards that nothing was written there.
The resident set size (RSS) is sampled after every run: a leak shows as a steady climb after
the first runs (numba compilation and MuJoCo's first models take their memory once). Not a
test: the figures are for the report (first, after warm-up, last, and the slope over the
second half).
"""

from __future__ import annotations

import argparse
import dataclasses
import gc
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.sim import simulate

HERE = Path(__file__).resolve().parent


def rss_mib() -> float:
    """Resident set size of this process [MiB] (Linux /proc; else the peak from resource)."""
    try:
        with open("/proc/self/statm") as f:
            pages = int(f.read().split()[1])
        return pages * os.sysconf("SC_PAGE_SIZE") / 2**20
    except OSError:
        import resource
        return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def random_run(rng: np.random.Generator, mujoco: bool) -> tuple[dict, dict, dict, str, float]:
    """(scenario overrides, settings changes, plant changes, backend, duration) of one run."""
    backend = "mujoco" if mujoco and rng.random() < 0.4 else "builtin"
    control = float(rng.choice([250.0, 100.0, 50.0, 500.0]))
    over = {"rates.control_hz": control,
            "controller.kp": float(rng.uniform(300.0, 1500.0)),
            "controller.kd": float(rng.uniform(20.0, 80.0)),
            "controller.inverse": str(rng.choice(["inverse", "pinv", "dls"])),
            "payload.mass_kg": float(rng.choice([0.0, 0.0, 0.5, 2.0]))}
    sim = {"integrator": str(rng.choice(["rk4", "rk4", "semi_implicit"])),
           "delay_s": float(rng.choice([0.0, 0.001, 0.004, 0.01])),
           "jitter_s": float(rng.choice([0.0, 0.0, 0.002])),
           "encoder_counts_per_motor_turn": [None, 512, 4096][int(rng.integers(3))],
           "position_noise_std": float(rng.choice([0.0, 1e-5])),
           "velocity_noise_std": float(rng.choice([0.0, 1e-3])),
           "velocity_from": str(rng.choice(["true", "difference"])),
           "initial_torque": str(rng.choice(["first_command", "zero"])),
           "seed": int(rng.integers(1 << 30))}
    plant = {"friction": str(rng.choice(["none", "model", "stick_slip"])),
             "mass_scale": float(rng.uniform(0.8, 1.2))}
    if rng.random() < 0.3:
        plant["payload_kg"] = 1.0
        plant["payload_schedule"] = ((0.3, float(rng.uniform(0.5, 2.0))),)
    duration = float(rng.uniform(0.5, 6.6))
    return over, sim, plant, backend, duration


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", default=str(HERE / "results" / "soak_simulate.json"))
    a = ap.parse_args()
    try:
        import mujoco  # noqa: F401
        have_mujoco = True
    except ImportError:
        have_mujoco = False
    rng = np.random.default_rng(a.seed)
    rss: list[float] = []
    left: list[str] = []
    stable = 0
    backends = {"builtin": 0, "mujoco": 0}
    home = os.getcwd()
    t0 = time.perf_counter()
    for i in range(a.runs):
        over, sim, plant, backend, duration = random_run(rng, have_mujoco)
        with tempfile.TemporaryDirectory() as tmp:
            os.chdir(tmp)
            try:
                b = build(load_scenario("circle", {"backend": backend, **over}))
                s = dataclasses.replace(b.settings, duration_s=duration, **sim)
                p = dataclasses.replace(b.plant, **plant)
                log = simulate(b.robot, b.controller, b.reference, s, p, backend=backend,
                               q0=b.q0)
                stable += bool(log.stable)
                backends[backend] += 1
                del log, b
            finally:
                os.chdir(home)
            left += [f"run {i}: {name}" for name in os.listdir(tmp)]
        gc.collect()
        rss.append(rss_mib())
    wall = time.perf_counter() - t0
    half = rss[len(rss) // 2:]
    slope = float(np.polyfit(np.arange(len(half)), half, 1)[0]) if len(half) > 1 else 0.0
    res = {"runs": a.runs, "seed": a.seed, "stable_runs": stable, "backends": backends,
           "wall_s": wall, "rss_mib_first": rss[0], "rss_mib_after_10": rss[min(9, len(rss) - 1)],
           "rss_mib_last": rss[-1], "rss_mib_max": max(rss),
           "rss_slope_mib_per_run_second_half": slope, "files_left": left}
    print(json.dumps(res, indent=2))
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2))
    return 0 if not left else 1


if __name__ == "__main__":
    raise SystemExit(main())
