"""The first ``armdyn run circle`` after install: wall time from an empty numba cache (every
kernel the run uses compiled), and the same command again with that cache (loaded).

    python benchmarks/bench_first_run.py              # writes benchmarks/results/first_run.json
    python benchmarks/bench_first_run.py --quick      # one cold run, two warm runs

Each run is ``python -m armdyn run circle --no-save --json`` in a subprocess, with this tree's
``src`` first on PYTHONPATH and NUMBA_CACHE_DIR set to a fresh temporary folder for each cold
run (armdyn's cache locator honours it: nothing in ``src/**/__pycache__`` is read), so a cold
run really compiles everything. Warm runs reuse the folder of the last cold run. The time is
the command's whole wall time (interpreter start, imports, compilation or cache load, the
simulation, the metrics); the user and system CPU time of the child is recorded too, since on
a shared machine the wall time also counts the time other processes held the cores.

On a cold cache the run compiles the builtin plant in a worker process while it compiles the
controller (``armdyn.sim.compiled_loop``); ``ARMDYN_PARALLEL_COMPILE=0`` measures the run
compiling everything in one process (the CPU figures count the worker too).

Target (issue 12): cold < 15 s. Reported: every cold and warm time, their medians, and the
circle's figures of each run (they must all be the same).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TARGET_S = 15.0
FIGURES = ("iae_position_mm_s", "max_position_error_mm", "iae_orientation_deg_s",
           "max_orientation_error_deg")


def _child_cpu() -> float:
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def run_circle(cache: str) -> dict:
    """One ``armdyn run circle`` with numba's cache in ``cache``: wall and CPU seconds, and
    the run's figures."""
    env = dict(os.environ, NUMBA_CACHE_DIR=cache,
               PYTHONPATH=os.pathsep.join([str(ROOT / "src"), os.environ.get("PYTHONPATH", "")]))
    env.pop("NUMBA_DISABLE_JIT", None)
    cpu0 = _child_cpu()
    t0 = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "armdyn", "run", "circle", "--no-save", "--json"],
                       env=env, capture_output=True, text=True, check=True, cwd=ROOT)
    wall = time.perf_counter() - t0
    cpu = _child_cpu() - cpu0
    result = json.loads(p.stdout)
    return {"wall_s": wall, "cpu_s": cpu, "figures": {k: result[k] for k in FIGURES},
            "compiled": "compiling" in p.stderr}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one cold run, two warm runs")
    ap.add_argument("--cold", type=int, default=None, help="cold runs (default 3; quick 1)")
    ap.add_argument("--warm", type=int, default=None, help="warm runs (default 5; quick 2)")
    ap.add_argument("--out", default=str(HERE / "results" / "first_run.json"))
    args = ap.parse_args()
    n_cold = args.cold or (1 if args.quick else 3)
    n_warm = args.warm or (2 if args.quick else 5)
    load0 = os.getloadavg()[0]
    cold, warm = [], []
    with tempfile.TemporaryDirectory() as top:
        for i in range(n_cold):
            cache = os.path.join(top, f"cache{i}")
            os.mkdir(cache)
            cold.append(run_circle(cache))
            print(f"cold {i + 1}: {cold[-1]['wall_s']:.1f} s wall, {cold[-1]['cpu_s']:.1f} s CPU",
                  flush=True)
        for i in range(n_warm):
            warm.append(run_circle(cache))
            print(f"warm {i + 1}: {warm[-1]['wall_s']:.2f} s wall, {warm[-1]['cpu_s']:.2f} s CPU",
                  flush=True)
    figures = [r["figures"] for r in cold + warm]
    same = all(f == figures[0] for f in figures)
    cold_med = statistics.median(r["wall_s"] for r in cold)
    res = {
        "command": "python -m armdyn run circle --no-save --json",
        "parallel_compile": os.environ.get("ARMDYN_PARALLEL_COMPILE", "1") != "0",
        "machine": {"python": platform.python_version(), "cpus": os.cpu_count(),
                    "platform": platform.platform(), "load_avg_1min_before": load0,
                    "load_avg_1min_after": os.getloadavg()[0]},
        "cold_wall_s": [r["wall_s"] for r in cold], "cold_cpu_s": [r["cpu_s"] for r in cold],
        "warm_wall_s": [r["wall_s"] for r in warm], "warm_cpu_s": [r["cpu_s"] for r in warm],
        "cold_median_wall_s": cold_med,
        "cold_median_cpu_s": statistics.median(r["cpu_s"] for r in cold),
        "warm_median_wall_s": statistics.median(r["wall_s"] for r in warm),
        "warm_median_cpu_s": statistics.median(r["cpu_s"] for r in warm),
        "cold_runs_compiled": all(r["compiled"] for r in cold),
        "warm_runs_compiled": any(r["compiled"] for r in warm),
        "figures": figures[0], "figures_identical": same,
        "target": {"cold_wall_s_below": TARGET_S, "met": cold_med < TARGET_S},
    }
    print(f"cold (empty cache): median {cold_med:.1f} s wall "
          f"({res['cold_median_cpu_s']:.1f} s CPU); warm: median "
          f"{res['warm_median_wall_s']:.2f} s wall; figures identical: {same}")
    print(f"target cold < {TARGET_S:.0f} s: {'met' if res['target']['met'] else 'MISSED'}")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=2) + "\n")
    print(f"wrote {args.out}")
    return 0 if same and res["cold_runs_compiled"] and not res["warm_runs_compiled"] else 1


if __name__ == "__main__":
    raise SystemExit(main())
