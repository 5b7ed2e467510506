"""The peer of armdyn's closed loop: a plain ``mujoco.mj_step`` loop with a task-space inverse
dynamics controller composed from Pinocchio calls, on the thesis's circle.

What a user would write by hand without armdyn: the plant is the MuJoCo model armdyn's MuJoCo
backend steps (exported from the same robot), the controller the same law as armdyn's
(thesis eq. 4.11-4.23: ZYZ Euler-angle orientation error, exact inverse of J, τ = RNEA(q, q̇, y),
saturation at the effort limits), ticking at the scenario's control rate with the torque held
over the physics steps between ticks; the loop records q and q̇ at every physics step. Kinematics
and dynamics are Pinocchio's (forward kinematics with velocities, frame Jacobian, classical
frame acceleration J̇q̇, RNEA); the few 3×3 Euler-angle terms are numpy.

    python benchmarks/peer_loop.py        # one run: its real-time factor and its agreement
                                          # with armdyn's MuJoCo run of the same circle
"""

from __future__ import annotations

import math
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE.parent / "tests"))

import mujoco  # noqa: E402
import pinocchio as pin  # noqa: E402

from armdyn.experiments.build import build  # noqa: E402
from armdyn.experiments.scenario import load_scenario  # noqa: E402
from armdyn.sim.backends.mujoco import build_mujoco_model  # noqa: E402
from armdyn.sim.plant import build_plant  # noqa: E402
from peers import to_pinocchio  # noqa: E402

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


def zyz(R: np.ndarray) -> np.ndarray:
    """ZYZ Euler angles of R (θ ∈ [0, π])."""
    st = math.hypot(R[0, 2], R[1, 2])
    return np.array([math.atan2(R[1, 2], R[0, 2]), math.atan2(st, R[2, 2]),
                     math.atan2(R[2, 1], -R[2, 0])])


def zyz_rate(phi: np.ndarray, phid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """T(φ) with ω = T φ̇ (base frame) and its time derivative Ṫ(φ, φ̇), ZYZ."""
    ca, sa = math.cos(phi[0]), math.sin(phi[0])
    cb, sb = math.cos(phi[1]), math.sin(phi[1])
    T = np.array([[0.0, -sa, ca * sb], [0.0, ca, sa * sb], [1.0, 0.0, cb]])
    da, db = phid[0], phid[1]
    Td = np.array([[0.0, -ca * da, -sa * sb * da + ca * cb * db],
                   [0.0, -sa * da, ca * sb * da + sa * cb * db],
                   [0.0, 0.0, -sb * db]])
    return T, Td


def wrap(x: np.ndarray) -> np.ndarray:
    return (x + math.pi) % (2.0 * math.pi) - math.pi


@dataclass
class PeerRun:
    wall_s: float
    simulated_s: float
    q: np.ndarray        # (N + 1, n) at every physics step
    qd: np.ndarray

    @property
    def real_time_factor(self) -> float:
        return self.simulated_s / self.wall_s


class PeerCircle:
    """The circle scenario set up for the peer loop (built once; :meth:`run` repeats it)."""

    def __init__(self, overrides: dict | None = None) -> None:
        sc = load_scenario("circle", {"backend": "mujoco", **(overrides or {})})
        b = build(sc)
        s = b.settings
        self.q0 = b.q0
        self.N, self.m = s.n_steps, s.steps_per_tick
        self.K = -(-self.N // self.m)
        self.dt = s.dt
        plant = build_plant(b.robot, b.plant, s, b.q0)
        self.mjm, _ = build_mujoco_model(plant, s)
        self.mjd = mujoco.MjData(self.mjm)
        self.pm, self.fid = to_pinocchio(b.robot.model)
        self.pd = self.pm.createData()
        ref = b.reference.sample_many(np.arange(self.K) * self.m * self.dt)
        self.ref = ref
        c = b.controller.config
        self.kpp, self.kdp = float(c.kp_position), float(c.kd_position)
        self.kpo = self.kpp if c.kp_orientation is None else float(c.kp_orientation)
        self.kdo = self.kdp if c.kd_orientation is None else float(c.kd_orientation)
        self.effort = np.array(b.robot.model.effort_limit, dtype=np.float64)
        self.n = b.robot.dof

    def tick(self, q: np.ndarray, qd: np.ndarray, k: int) -> np.ndarray:
        pm, pd, fid, r = self.pm, self.pd, self.fid, self.ref
        pin.forwardKinematics(pm, pd, q, qd, np.zeros(pm.nv))
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacement(pm, pd, fid)
        J = pin.getFrameJacobian(pm, pd, fid, LWA)
        jdqd = pin.getFrameClassicalAcceleration(pm, pd, fid, LWA).vector
        M = pd.oMf[fid]
        v = J @ qd
        a = np.empty(6)
        a[:3] = (r.linear_acceleration[k] + self.kdp * (r.linear_velocity[k] - v[:3])
                 + self.kpp * (r.position[k] - M.translation))
        phi = zyz(M.rotation)
        phi_d = zyz(r.rotation[k])
        T, _ = zyz_rate(phi, np.zeros(3))
        phid = np.linalg.solve(T, v[3:])
        T, Td = zyz_rate(phi, phid)
        Tdes, _ = zyz_rate(phi_d, np.zeros(3))
        phid_d = np.linalg.solve(Tdes, r.angular_velocity[k])
        Tdes, Tddes = zyz_rate(phi_d, phid_d)
        phidd_d = np.linalg.solve(Tdes, r.angular_acceleration[k] - Tddes @ phid_d)
        a[3:] = T @ (phidd_d + self.kdo * (phid_d - phid) + self.kpo * wrap(phi_d - phi)) \
            + Td @ phid
        y = np.linalg.solve(J, a - jdqd)
        tau = pin.rnea(pm, pd, q, qd, y)
        return np.clip(tau, -self.effort, self.effort)

    def run(self) -> PeerRun:
        m, d = self.mjm, self.mjd
        N, steps = self.N, self.m
        Q = np.empty((N + 1, self.n))
        QD = np.empty((N + 1, self.n))
        t0 = time.perf_counter()
        mujoco.mj_resetData(m, d)
        d.qpos[:] = self.q0
        d.qvel[:] = 0.0
        for k in range(self.K):
            i0 = k * steps
            q = d.qpos.copy()
            qd = d.qvel.copy()
            d.ctrl[:] = self.tick(q, qd, k)
            for i in range(i0, min(i0 + steps, N)):
                Q[i] = d.qpos
                QD[i] = d.qvel
                mujoco.mj_step(m, d)
        Q[N] = d.qpos
        QD[N] = d.qvel
        wall = time.perf_counter() - t0
        return PeerRun(wall_s=wall, simulated_s=N * self.dt, q=Q, qd=QD)


def main() -> int:
    from armdyn.sim import simulate

    peer = PeerCircle()
    peer.run()
    r = peer.run()
    b = build(load_scenario("circle", {"backend": "mujoco"}))
    log = simulate(b.robot, b.controller, b.reference, b.settings, b.plant, backend="mujoco",
                   q0=b.q0)
    dq = float(np.max(np.abs(log.q - r.q)))
    print(f"peer loop (mj_step + Pinocchio TSID): {r.simulated_s:.3f} s simulated in "
          f"{r.wall_s:.3f} s -> {r.real_time_factor:.0f}x real time")
    print(f"max |q_armdyn - q_peer| over the run: {dq:.3g} rad")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
