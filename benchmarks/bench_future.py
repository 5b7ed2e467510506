"""The regressor and the operational-space terms against Pinocchio, side by side in one
process, on the same states (issue 14).

    python benchmarks/bench_future.py            # writes benchmarks/results/future.json
    python benchmarks/bench_future.py --quick    # fewer repeats

Times are medians over repeats of the mean time per call (µs); ratio = armdyn / Pinocchio
(below 1: armdyn is faster).
"""

from __future__ import annotations

import argparse
import json
import platform
import statistics
import sys
import timeit
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import pinocchio as pin  # noqa: E402

import armdyn  # noqa: E402
from armdyn.dynamics.operational_space import operational_space  # noqa: E402
from armdyn.dynamics.regressor import regressor_packed  # noqa: E402
from armdyn.model.packed import pack_extended  # noqa: E402
from peers import to_pinocchio  # noqa: E402


def per_call_us(fn, number: int, repeats: int) -> float:
    fn()
    return statistics.median(timeit.repeat(fn, number=number, repeat=repeats)) / number * 1e6


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--quick", action="store_true")
    args = ap.parse_args()
    repeats, number = (3, 200) if args.quick else (9, 2000)
    rows = []
    for name in ("itech", "panda"):
        robot = armdyn.load_robot(name)
        n = robot.dof
        pm, fid = to_pinocchio(robot.model)
        pd = pm.createData()
        rng = np.random.default_rng(0)
        q, qd, qdd = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        pk = pack_extended(robot.model, gravity=True, armature=False)
        Y = np.empty((n, 10 * n))
        a = per_call_us(lambda: regressor_packed(pk, q, qd, qdd, Y), number, repeats)
        p = per_call_us(lambda: pin.computeJointTorqueRegressor(pm, pd, q, qd, qdd), number,
                        repeats)
        rows.append({"robot": name, "what": "joint torque regressor", "armdyn_us": a,
                     "pinocchio_us": p, "ratio": a / p})
        zero = np.zeros(n)

        def pin_lambda():
            B = pin.crba(pm, pd, q)
            B = np.triu(B) + np.triu(B, 1).T + np.diag(pm.armature)
            pin.computeJointJacobians(pm, pd, q)
            pin.forwardKinematics(pm, pd, q, qd, zero)
            pin.updateFramePlacements(pm, pd)
            J = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
            acc = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED).vector
            nle = pin.nonLinearEffects(pm, pd, q, qd)
            g = pin.computeGeneralizedGravity(pm, pd, q)
            Bi = np.linalg.inv(B)
            Lam = np.linalg.inv(J @ Bi @ J.T)
            return Lam, Lam @ (J @ Bi @ (nle - g) - acc)

        a = per_call_us(lambda: operational_space(robot, q, qd), number // 4, repeats)
        p = per_call_us(pin_lambda, number // 4, repeats)
        rows.append({"robot": name, "what": "operational space (Λ, μ, p, J̄, N) / pin Λ, μ",
                     "armdyn_us": a, "pinocchio_us": p, "ratio": a / p})
    out = {"python": platform.python_version(), "pinocchio": pin.__version__,
           "quick": args.quick, "results": rows}
    (HERE / "results").mkdir(exist_ok=True)
    (HERE / "results" / "future.json").write_text(json.dumps(out, indent=2) + "\n")
    for r in rows:
        print(f"{r['robot']:<6} {r['what']:<48} armdyn {r['armdyn_us']:8.2f} µs  "
              f"pinocchio {r['pinocchio_us']:8.2f} µs  ratio {r['ratio']:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
