"""Real-time factor of the thesis's circle (250 Hz controller, 1 kHz physics) on each backend,
and the wall time of the whole `armdyn run circle` command.

    python benchmarks/bench_sim.py            # writes benchmarks/results/sim.json

The real-time factor is simulated time / wall time of `simulate()` alone (controller ticks,
physics and the log at the physics rate), median of repeats in this process after one
warm-up run; the command's wall time is the median of repeated subprocess runs (start-up,
numba cache load, simulation, metrics, plots and files included).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.sim import simulate

HERE = Path(__file__).resolve().parent


def rtf(backend: str, repeats: int) -> dict:
    scenario = load_scenario("circle", {"backend": backend})
    walls = []
    simulated = 0.0
    for k in range(repeats + 1):
        b = build(scenario)
        t0 = time.perf_counter()
        log = simulate(b.robot, b.controller, b.reference, b.settings, b.plant,
                       backend=backend, q0=b.q0)
        wall = time.perf_counter() - t0
        simulated = float(log.t[-1])
        if k > 0:
            walls.append(wall)
    med = statistics.median(walls)
    return {"simulated_s": simulated, "wall_s": med, "real_time_factor": simulated / med}


def command_wall(args: list[str], repeats: int) -> float:
    exe = Path(sys.executable).with_name("armdyn")
    cmd = [str(exe)] if exe.exists() else [sys.executable, "-m", "armdyn.cli"]
    walls = []
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run(cmd + args + ["--out", out], check=True, capture_output=True)
            walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--out", default=str(HERE / "results" / "sim.json"))
    a = ap.parse_args()
    res = {b: rtf(b, a.repeats) for b in ("builtin", "mujoco")}
    res["command_wall_s"] = {
        "armdyn run circle": command_wall(["run", "circle"], 3),
        "armdyn run circle --no-plots": command_wall(["run", "circle", "--no-plots"], 3),
        "armdyn run circle --backend mujoco": command_wall(["run", "circle", "--backend", "mujoco"], 3),
    }
    for b in ("builtin", "mujoco"):
        r = res[b]
        print(f"circle, 250 Hz, {b:8s}: {r['simulated_s']:.2f} s simulated in {r['wall_s']:.3f} s "
              f"-> {r['real_time_factor']:.0f}x real time")
    for k, v in res["command_wall_s"].items():
        print(f"{k}: {v:.2f} s wall")
    print(f"target: builtin >= 100x real time: {'met' if res['builtin']['real_time_factor'] >= 100 else 'MISSED'}")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2))
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
