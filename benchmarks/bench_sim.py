"""Real-time factor of the thesis's circle (250 Hz controller, 1 kHz physics) on each backend,
against a hand-written peer loop on the same machine in the same run, and the wall time of the
whole `armdyn run circle` command.

    python benchmarks/bench_sim.py            # writes benchmarks/results/sim.json
    python benchmarks/bench_sim.py --quick    # fewer repeats, no command timings

Measured side by side, the repeats interleaved (the machine is shared: each repeat runs every
variant once, so a busy spell hits them all):

- armdyn ``simulate()`` on the builtin backend and on the MuJoCo backend: simulated time / wall
  time of the call (controller ticks, physics, the whole log at the physics rate);
- the peer (benchmarks/peer_loop.py): a plain ``mujoco.mj_step`` loop with a task-space
  inverse dynamics controller composed from Pinocchio calls, the same law, rates and plant,
  recording q and q̇ at every step;
- the engine alone: the same number of bare ``mujoco.mj_step`` calls (what MuJoCo itself
  costs, the floor of any loop on it).

Reported: the median real-time factor of each, its spread (min, max over the repeats), and
the ratios armdyn / peer (targets: builtin >= 4, MuJoCo >= 1.0) with the spread of the
per-repeat ratios. The command's wall time is the median of repeated subprocess runs
(start-up, numba cache load, simulation, metrics, plots and files included).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco

from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.sim import simulate

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

from peer_loop import PeerCircle  # noqa: E402

TARGETS = {"builtin": 4.0, "mujoco": 1.0}


def armdyn_run(backend: str) -> float:
    """Wall time [s] of one simulate() of the circle on ``backend``."""
    b = build(load_scenario("circle", {"backend": backend}))
    t0 = time.perf_counter()
    simulate(b.robot, b.controller, b.reference, b.settings, b.plant, backend=backend,
             q0=b.q0)
    return time.perf_counter() - t0


def engine_run(peer: PeerCircle) -> float:
    """Wall time [s] of the circle's number of bare mj_step calls."""
    m, d = peer.mjm, peer.mjd
    mujoco.mj_resetData(m, d)
    d.qpos[:] = peer.q0
    t0 = time.perf_counter()
    for _ in range(peer.N):
        mujoco.mj_step(m, d)
    return time.perf_counter() - t0


def spread(values: list[float]) -> dict:
    return {"median": statistics.median(values), "min": min(values), "max": max(values)}


def command_wall(args: list[str], repeats: int) -> float:
    cmd = [sys.executable, "-m", "armdyn"]
    walls = []
    env = dict(os.environ, MPLBACKEND="Agg")
    with tempfile.TemporaryDirectory() as out:
        for _ in range(repeats):
            t0 = time.perf_counter()
            subprocess.run(cmd + args + ["--out", out, "--overwrite"], check=True, capture_output=True,
                           env=env)
            walls.append(time.perf_counter() - t0)
    return statistics.median(walls)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=15)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default=str(HERE / "results" / "sim.json"))
    a = ap.parse_args()
    repeats = 5 if a.quick else a.repeats
    peer = PeerCircle()
    simulated = peer.N * peer.dt
    # warm-up: numba cache loads, first MuJoCo models
    for backend in ("builtin", "mujoco"):
        armdyn_run(backend)
    peer.run()
    engine_run(peer)
    walls: dict[str, list[float]] = {"builtin": [], "mujoco": [], "peer": [], "engine": []}
    for _ in range(repeats):
        walls["builtin"].append(armdyn_run("builtin"))
        walls["mujoco"].append(armdyn_run("mujoco"))
        walls["peer"].append(peer.run().wall_s)
        walls["engine"].append(engine_run(peer))
    rtf = {k: [simulated / w for w in v] for k, v in walls.items()}
    res: dict = {
        "scenario": "circle (ITECH, 250 Hz control, 1 kHz physics, RK4)",
        "simulated_s": simulated, "repeats": repeats,
        "machine": {"cpus": os.cpu_count(), "load_avg_1min": os.getloadavg()[0],
                    "python": platform.python_version(), "mujoco": mujoco.__version__},
        "real_time_factor": {k: spread(v) for k, v in rtf.items()},
        "wall_s": {k: spread(v) for k, v in walls.items()},
        "ratio_to_peer": {}, "ratio_to_engine": {},
    }
    for b in ("builtin", "mujoco"):
        per = [x / y for x, y in zip(rtf[b], rtf["peer"])]
        res["ratio_to_peer"][b] = {**spread(per), "target": TARGETS[b],
                                   "met": statistics.median(per) >= TARGETS[b]}
        res["ratio_to_engine"][b] = spread([x / y for x, y in zip(rtf[b], rtf["engine"])])
    # the MuJoCo backend's own cost beyond the engine's [s per run]
    res["mujoco_overhead_beyond_engine_s"] = spread(
        [x - y for x, y in zip(walls["mujoco"], walls["engine"])])
    if not a.quick:
        res["command_wall_s"] = {
            "armdyn run circle": command_wall(["run", "circle"], 3),
            "armdyn run circle --no-plots": command_wall(["run", "circle", "--no-plots"], 3),
            "armdyn run circle --backend mujoco": command_wall(
                ["run", "circle", "--backend", "mujoco"], 3),
        }
    for k in ("builtin", "mujoco", "peer", "engine"):
        r = res["real_time_factor"][k]
        print(f"circle {k:8s}: {r['median']:6.0f}x real time (min {r['min']:.0f}, "
              f"max {r['max']:.0f})")
    for b in ("builtin", "mujoco"):
        r = res["ratio_to_peer"][b]
        print(f"{b} / peer: {r['median']:.2f} (min {r['min']:.2f}, max {r['max']:.2f}); "
              f"target >= {r['target']}: {'met' if r['met'] else 'MISSED'}")
    for k, v in res.get("command_wall_s", {}).items():
        print(f"{k}: {v:.2f} s wall")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    Path(a.out).write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
