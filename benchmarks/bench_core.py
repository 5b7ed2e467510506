"""armdyn against Pinocchio and MuJoCo, side by side in one process, on the same states.

    python benchmarks/bench_core.py                 # full run, writes benchmarks/results/core.json
    python benchmarks/bench_core.py --quick         # fewer repeats (a smoke run)

Times are medians over repeats of the mean time per call in a tight loop (µs). Ratios are
armdyn / peer: below 1 means armdyn is faster. Everything is measured in this one process, and
armdyn and its peer take turns (one repeat each, then the next pair): a ratio is the median of
the per-pair ratios, so a load that comes and goes on a shared machine falls on both sides.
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
import timeit
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
sys.path.insert(0, str(ROOT / "tests"))

import pinocchio as pin  # noqa: E402

import armdyn  # noqa: E402
from armdyn.control.fused import tsid_tick  # noqa: E402
from armdyn.dynamics import forward as cholesky_path  # noqa: E402
from armdyn.model.packed import pack_extended  # noqa: E402
from armdyn.model.random import random_dh_model  # noqa: E402
from peers import to_pinocchio  # noqa: E402

REPEATS = 9
TIMER = time.perf_counter
"""The clock of the per-call timings: wall time, or with ``--timer thread`` the CPU time of the
calling thread (time.thread_time), which leaves out the time another process held the core."""


def per_call_us(fn, number: int, repeats: int = REPEATS) -> float:
    """Median over ``repeats`` of the mean time per call of ``fn`` (µs)."""
    fn()
    runs = timeit.Timer(fn, timer=TIMER).repeat(number=number, repeat=repeats)
    return statistics.median(runs) / number * 1e6


def paired_us(a_fn, p_fn, number: int, repeats: int = REPEATS) -> tuple[float, float, float]:
    """armdyn's and the peer's time per call (µs, medians) and the median of their ratios,
    timed in turns: repeat k of ``a_fn`` is followed at once by repeat k of ``p_fn``."""
    a_fn()
    p_fn()
    a_runs, p_runs = [], []
    for _ in range(repeats):
        a_runs.append(timeit.Timer(a_fn, timer=TIMER).timeit(number=number) / number * 1e6)
        p_runs.append(timeit.Timer(p_fn, timer=TIMER).timeit(number=number) / number * 1e6)
    ratio = statistics.median(a / p for a, p in zip(a_runs, p_runs))
    return statistics.median(a_runs), statistics.median(p_runs), ratio


def pin_tick_factory(pm, pd, fid, q, qd, a_des):
    """The task-space inverse dynamics tick composed from Pinocchio calls: forward kinematics
    with velocities, frame Jacobian, classical acceleration (J̇q̇), solve, rnea."""
    zero = np.zeros(pm.nv)

    def tick():
        pin.forwardKinematics(pm, pd, q, qd, zero)
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacement(pm, pd, fid)
        J = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
        jdqd = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED).vector
        pose = pd.oMf[fid]
        e = a_des.copy()
        e[:3] += pose.translation * 0.0
        y = np.linalg.solve(J, e - jdqd)
        return pin.rnea(pm, pd, q, qd, y)

    return tick


def bench_itech(quick: bool) -> dict:
    import mujoco

    from armdyn.model.mjcf import mujoco_model

    robot = armdyn.load_robot("itech")
    model = robot.model
    pm, fid = to_pinocchio(model)
    pd = pm.createData()
    rng = np.random.default_rng(0)
    q, qd, qdd = rng.uniform(-1, 1, size=(3, 6))
    N = 2000 if quick else 20000
    rows = {}

    def row(name, a_fn, p_fn, peer="pinocchio"):
        a, p, ratio = paired_us(a_fn, p_fn, N)
        rows[name] = {"armdyn_us": a, f"{peer}_us": p, "peer": peer, "ratio": ratio}

    row("forward_kinematics", lambda: robot.forward_kinematics(q),
        lambda: (pin.forwardKinematics(pm, pd, q), pin.updateFramePlacement(pm, pd, fid)))
    row("jacobian", lambda: robot.jacobian(q),
        lambda: pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED))
    zero = np.zeros(6)
    row("jacobian_dot_qdot", lambda: robot.jacobian_dot_qdot(q, qd),
        lambda: (pin.forwardKinematics(pm, pd, q, qd, zero),
                 pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)))
    row("inverse_dynamics (rnea)", lambda: robot.inverse_dynamics(q, qd, qdd),
        lambda: pin.rnea(pm, pd, q, qd, qdd))
    row("mass_matrix (crba)", lambda: robot.mass_matrix(q), lambda: pin.crba(pm, pd, q))
    row("forward_dynamics (aba)", lambda: robot.forward_dynamics(q, qd, qdd),
        lambda: pin.aba(pm, pd, q, qd, qdd))
    row("coriolis_matrix", lambda: robot.coriolis_matrix(q, qd),
        lambda: pin.computeCoriolisMatrix(pm, pd, q, qd))
    d = robot.data()
    row("inverse_dynamics (rnea, out=)", lambda: robot.inverse_dynamics(q, qd, qdd, out=d.tau),
        lambda: pin.rnea(pm, pd, q, qd, qdd))
    row("mass_matrix (crba, out=)", lambda: robot.mass_matrix(q, out=d.B),
        lambda: pin.crba(pm, pd, q))
    row("coriolis_matrix (out=)", lambda: robot.coriolis_matrix(q, qd, out=d.C),
        lambda: pin.computeCoriolisMatrix(pm, pd, q, qd))
    row("gravity_torques", lambda: robot.gravity_torques(q),
        lambda: pin.computeGeneralizedGravity(pm, pd, q))

    mm = mujoco_model(model, armature=True, damping=False)
    md = mujoco.MjData(mm)
    md.qpos[:] = q
    md.qvel[:] = qd
    md.qacc[:] = qdd

    def mj_inv():
        mujoco.mj_inverse(mm, md)

    row("inverse_dynamics vs mj_inverse", lambda: robot.inverse_dynamics(q, qd, qdd), mj_inv,
        peer="mujoco")

    # fused control tick vs the Pinocchio-composed tick
    T = robot.forward_kinematics(q)
    ref = np.zeros(24)
    ref[0:3] = T[:3, 3] + 0.01
    ref[3:12] = T[:3, :3].ravel()
    gains = np.array([1000.0] * 3 + [50.0] * 3 + [1000.0] * 3 + [50.0] * 3)
    opts = np.array([0, 0, 0], dtype=np.int64)
    params = np.array([0.04, 0.04, 1.0, 0.0])
    out = np.empty(3 * 6 + 19)
    eff = model.effort_limit.copy()
    pk = robot.packed.copy()
    a_des = rng.normal(size=6)
    row("control tick (fused TSID) vs pinocchio-composed",
        lambda: tsid_tick(pk, q, qd, ref, gains, opts, params, eff, out),
        pin_tick_factory(pm, pd, fid, q, qd, a_des))
    opts_e = np.array([2, 0, 1], dtype=np.int64)
    row("control tick (fused TSID, Euler ZYZ, pinv) vs pinocchio-composed",
        lambda: tsid_tick(pk, q, qd, ref, gains, opts_e, params, eff, out),
        pin_tick_factory(pm, pd, fid, q, qd, a_des))

    # MuJoCo step for reference (armdyn's builtin RK4 step is 4 forward_dynamics calls)
    mm_rk = mujoco_model(model, integrator="RK4", armature=True, damping=False)
    md_rk = mujoco.MjData(mm_rk)
    md_rk.qpos[:] = q

    def mj_step():
        mujoco.mj_step(mm_rk, md_rk)

    def rk4():
        h = 1e-3
        k1 = robot.forward_dynamics(q, qd, qdd)
        k2 = robot.forward_dynamics(q + 0.5 * h * qd, qd + 0.5 * h * k1, qdd)
        k3 = robot.forward_dynamics(q + 0.5 * h * qd, qd + 0.5 * h * k2, qdd)
        k4 = robot.forward_dynamics(q + h * qd, qd + h * k3, qdd)
        return k4

    row("RK4 step (4x forward_dynamics, Python) vs mj_step RK4", rk4, mj_step, peer="mujoco")
    return rows


def bench_batch(quick: bool) -> dict:
    robot = armdyn.load_robot("itech")
    pm, _ = to_pinocchio(robot.model)
    pd = pm.createData()
    rng = np.random.default_rng(1)
    M = 10_000
    Q, QD, QDD = rng.uniform(-1, 1, size=(3, M, 6))
    robot.inverse_dynamics(Q[:2], QD[:2], QDD[:2])
    reps = 3 if quick else 7

    def batch():
        robot.inverse_dynamics(Q, QD, QDD)

    def loop():
        for k in range(M):
            pin.rnea(pm, pd, Q[k], QD[k], QDD[k])

    tb = statistics.median(timeit.repeat(batch, number=1, repeat=reps))
    tl = statistics.median(timeit.repeat(loop, number=1, repeat=reps))
    return {"states": M, "armdyn_batch_states_per_s": M / tb,
            "pinocchio_loop_states_per_s": M / tl, "throughput_ratio": tl / tb}


def bench_scaling(quick: bool) -> dict:
    out = {}
    for n in (6, 12, 24, 48):
        model = random_dh_model(np.random.default_rng(n), n, prismatic=0.2)
        robot = armdyn.Robot(model)
        pm, _ = to_pinocchio(model)
        pd = pm.createData()
        rng = np.random.default_rng(2)
        q, qd, qdd = rng.uniform(-1, 1, size=(3, n))
        N = 1000 if quick else 10000
        a, p, rnea_ratio = paired_us(lambda: robot.inverse_dynamics(q, qd, qdd),
                                     lambda: pin.rnea(pm, pd, q, qd, qdd), N)
        am, pmm, crba_ratio = paired_us(lambda: robot.mass_matrix(q), lambda: pin.crba(pm, pd, q),
                                        N)
        tau = rng.uniform(-1, 1, size=n)
        pk = pack_extended(model)
        out_qdd = np.empty(n)
        af = per_call_us(lambda: robot.forward_dynamics(q, qd, tau), N)
        ac = per_call_us(lambda: cholesky_path.forward_dynamics(pk, q, qd, tau, out_qdd), N)
        pf = per_call_us(lambda: pin.aba(pm, pd, q, qd, tau), N)
        out[str(n)] = {"rnea_armdyn_us": a, "rnea_pinocchio_us": p, "rnea_ratio": rnea_ratio,
                       "crba_armdyn_us": am, "crba_pinocchio_us": pmm, "crba_ratio": crba_ratio,
                       "fd_aba_armdyn_us": af, "fd_cholesky_armdyn_us": ac,
                       "fd_aba_pinocchio_us": pf, "fd_ratio": af / pf}
    return out


_FIRST = ("import time; t0 = time.perf_counter(); import numpy as np, armdyn; "
          "r = armdyn.load_robot('itech'); r.inverse_dynamics(np.zeros(6), np.zeros(6), "
          "np.zeros(6)); r.forward_dynamics(np.zeros(6), np.zeros(6), np.zeros(6)); "
          "r.jacobian(np.zeros(6)); print(time.perf_counter() - t0)")


def bench_startup() -> dict:
    """Cold: a fresh numba cache folder (compile everything); warm: the same folder again."""
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        cold = float(subprocess.run([sys.executable, "-c", _FIRST], env=env, check=True,
                                    capture_output=True, text=True).stdout)
        warm = [float(subprocess.run([sys.executable, "-c", _FIRST], env=env, check=True,
                                     capture_output=True, text=True).stdout) for _ in range(3)]
    return {"cold_first_result_s": cold, "warm_first_result_s": statistics.median(warm)}


TARGETS = [
    ("inverse_dynamics (rnea)", "ratio", 1.0),
    ("mass_matrix (crba)", "ratio", 1.0),
    ("coriolis_matrix", "ratio", 1.0),
    ("inverse_dynamics (rnea, out=)", "ratio", 1.0),
    ("mass_matrix (crba, out=)", "ratio", 1.0),
    ("coriolis_matrix (out=)", "ratio", 1.0),
    ("forward_dynamics (aba)", "ratio", 1.0),
    ("control tick (fused TSID) vs pinocchio-composed", "ratio", 0.25),
]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--out", default=str(HERE / "results" / "core.json"))
    ap.add_argument("--timer", choices=("wall", "thread"), default="wall",
                    help="clock of the per-call timings: wall time (default) or the calling "
                         "thread's CPU time (steadier on a shared machine)")
    args = ap.parse_args()
    global TIMER
    TIMER = time.perf_counter if args.timer == "wall" else time.thread_time
    t0 = time.time()
    res = {
        "machine": {"python": platform.python_version(), "cpu_count": os.cpu_count(),
                    "platform": platform.platform(), "numpy": np.__version__,
                    "pinocchio": pin.__version__, "armdyn": armdyn.__version__,
                    "timer": args.timer},
        "itech": bench_itech(args.quick),
        "batch_inverse_dynamics": bench_batch(args.quick),
        "scaling": bench_scaling(args.quick),
        "startup": bench_startup(),
    }
    import mujoco
    res["machine"]["mujoco"] = mujoco.__version__
    res["peak_rss_mb"] = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0
    res["wall_s"] = time.time() - t0

    print(f"{'ITECH arm, per call':58s} {'armdyn µs':>10s} {'peer µs':>10s} {'ratio':>7s}")
    for name, r in res["itech"].items():
        peer_us = r[f"{r['peer']}_us"]
        print(f"{name:58s} {r['armdyn_us']:10.2f} {peer_us:10.2f} {r['ratio']:7.2f}  ({r['peer']})")
    b = res["batch_inverse_dynamics"]
    print(f"batched inverse_dynamics, {b['states']} states: {b['armdyn_batch_states_per_s']:.3g} "
          f"states/s vs pin.rnea loop {b['pinocchio_loop_states_per_s']:.3g} states/s "
          f"-> {b['throughput_ratio']:.1f}x")
    print(f"{'scaling n':10s} {'rnea armdyn':>12s} {'rnea pin':>10s} {'ratio':>7s} "
          f"{'crba armdyn':>12s} {'crba pin':>10s} {'ratio':>7s}")
    for n, r in res["scaling"].items():
        print(f"{n:10s} {r['rnea_armdyn_us']:12.2f} {r['rnea_pinocchio_us']:10.2f} "
              f"{r['rnea_ratio']:7.2f} {r['crba_armdyn_us']:12.2f} {r['crba_pinocchio_us']:10.2f} "
              f"{r['crba_ratio']:7.2f}")
    print(f"{'scaling n':10s} {'fd aba':>12s} {'fd chol':>10s} {'aba pin':>10s} {'ratio':>7s}")
    for n, r in res["scaling"].items():
        print(f"{n:10s} {r['fd_aba_armdyn_us']:12.2f} {r['fd_cholesky_armdyn_us']:10.2f} "
              f"{r['fd_aba_pinocchio_us']:10.2f} {r['fd_ratio']:7.2f}")
    s = res["startup"]
    print(f"first result: cold (compile) {s['cold_first_result_s']:.1f} s, warm "
          f"{s['warm_first_result_s']:.2f} s; peak RSS {res['peak_rss_mb']:.0f} MB")
    verdicts = {}
    for name, key, limit in TARGETS:
        v = res["itech"][name][key]
        verdicts[name] = {"value": v, "target": limit, "met": v <= limit}
    verdicts["batched throughput >= 4x"] = {"value": b["throughput_ratio"], "target": 4.0,
                                            "met": b["throughput_ratio"] >= 4.0}
    worst = max(r["rnea_ratio"] for r in res["scaling"].values())
    verdicts["scaling rnea <= 1.5x at every n"] = {"value": worst, "target": 1.5,
                                                   "met": worst <= 1.5}
    verdicts["cold start < 20 s"] = {"value": s["cold_first_result_s"], "target": 20.0,
                                     "met": s["cold_first_result_s"] < 20.0}
    verdicts["warm first result < 1 s"] = {"value": s["warm_first_result_s"], "target": 1.0,
                                           "met": s["warm_first_result_s"] < 1.0}
    res["targets"] = verdicts
    print("targets:")
    for name, v in verdicts.items():
        print(f"  {'met   ' if v['met'] else 'MISSED'} {name}: {v['value']:.3g} (target {v['target']})")
    Path(args.out).parent.mkdir(parents=True, exist_ok=True)
    Path(args.out).write_text(json.dumps(res, indent=2))
    print(f"wrote {args.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
