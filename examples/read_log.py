"""Read what `armdyn run` wrote: the log as numpy arrays, as a CSV table, and as a SimLog.

    armdyn run circle --out results/circle-run
    python examples/read_log.py results/circle-run

Without --out, `armdyn run circle` writes results/circle/<run-id>/; given results/circle, this
reads the newest run in it.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from armdyn.experiments.metrics import compute_metrics
from armdyn.sim import SimLog

out = Path(sys.argv[1] if len(sys.argv) > 1 else "results/circle")
if not (out / "log.npz").exists():      # a scenario's folder of runs: take the newest
    runs = sorted((d for d in out.iterdir() if (d / "log.npz").exists()),
                  key=lambda d: d.stat().st_mtime)
    if not runs:
        sys.exit(f"{out}: no log.npz here or in its run folders")
    out = runs[-1]

# 1. plain numpy: every array of the run at the physics rate (SI units)
with np.load(out / "log.npz") as data:
    t, p, p_ref = data["t"], data["position"], data["position_ref"]
    print(f"{t.size} samples over {t[-1]:.3f} s; arrays: {', '.join(sorted(data.files))}")
    print(f"max |p_ref - p| = {1e3 * np.linalg.norm(p_ref - p, axis=1).max():.4f} mm")

# 2. the CSV (also pandas.read_csv(out / "log.csv")): columns named with their units
table = np.genfromtxt(out / "log.csv", delimiter=",", names=True)
print(f"CSV columns: {', '.join(table.dtype.names[:8])}, ... ({len(table.dtype.names)} in all)")
print(f"max e_o (eq. 5.3) = {np.degrees(table['e_o_rad']).max():.4f} deg")

# 3. back as a SimLog, and the thesis's criteria from it
log = SimLog.load(out / "log.npz")
print(log)
m = compute_metrics(log)
print(f"IAE position {m.iae_position_mm_s:.4f} mm·s, IAE orientation {m.iae_orientation_deg_s:.4f} deg·s")
