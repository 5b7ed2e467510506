"""Soak: many `armdyn run`s with random valid options in one process, into one temporary folder.

    python benchmarks/soak_runs.py [--runs 200]      # writes benchmarks/results/soak_runs.json

Each run goes through the CLI's `main` (load, build, simulate, write the run folder), with
random rate (250/125/100/50 Hz), gains, payload, delay, seed and a short duration, half of them
saving their files. Recorded: the resident set size (RSS) after every 20 runs (a leak shows as
growth after the warm-up), the exit codes, and what is left in the temporary folder besides the
run folders (staging folders, locks: there must be none).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import random
import resource
import tempfile
import time
from pathlib import Path

from armdyn.cli import main

HERE = Path(__file__).resolve().parent


def rss_mb() -> float:
    """Current resident set size [MB] (from /proc; peak RSS where /proc is absent)."""
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def main_soak(runs: int, seed: int) -> dict:
    rng = random.Random(seed)
    codes: dict[int, int] = {}
    samples: list[tuple[int, float]] = []
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        cwd = os.getcwd()
        os.chdir(tmp)
        try:
            for k in range(runs):
                argv = ["run", rng.choice(["circle", "pick-place", "joint-pd"]),
                        "--rate", str(rng.choice([250, 125, 100, 50])),
                        "--kp", f"{rng.uniform(200, 2000):.1f}", "--kd", f"{rng.uniform(10, 80):.1f}",
                        "--payload", f"{rng.choice([0, 0, 0.5, 1, 2])}",
                        "--delay", f"{rng.choice([0, 0, 0.004, 0.01])}",
                        "--seed", str(rng.randrange(1000)), "--duration", "0.3", "--no-plots"]
                if rng.random() < 0.5:
                    argv.append("--no-save")
                code = main(argv, stdout=io.StringIO(), stderr=io.StringIO())
                codes[code] = codes.get(code, 0) + 1
                if (k + 1) % 20 == 0:
                    samples.append((k + 1, round(rss_mb(), 1)))
            left = sorted(str(p.relative_to(tmp)) for p in Path(tmp).rglob("*")
                          if p.name.startswith("."))
            folders = sum(1 for p in Path(tmp).glob("results/*/*") if p.is_dir())
        finally:
            os.chdir(cwd)
    warm = [r for n, r in samples if n >= 40]
    return {"runs": runs, "exit_codes": codes, "run_folders": folders,
            "hidden_files_left": left, "rss_mb_every_20_runs": samples,
            "rss_growth_after_warmup_mb": round(max(warm) - min(warm), 1) if warm else None,
            "wall_s": round(time.perf_counter() - t0, 1)}


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    res = main_soak(a.runs, a.seed)
    out = HERE / "results" / "soak_runs.json"
    out.write_text(json.dumps(res, indent=2) + "\n")
    print(json.dumps(res, indent=2))
