"""The MuJoCo backend: the same plant exported to MJCF (:mod:`armdyn.model.mjcf`), stepped by
MuJoCo's own integrator at the physics rate. The loop, rates, delay and sensors are the
simulator's, exactly as for the builtin backend.

Mapping of the plant:

- links, masses (after ``mass_scale``), armature: from the exported MJCF;
- payload: the MJCF body ``payload`` (a point mass welded at the end frame) that MuJoCo knows
  and the controller does not; for a ``payload_schedule`` its ``body_mass`` is set to the
  payload mass while attached and to 0 while released;
- friction: viscous as joint ``damping``, Coulomb as ``frictionloss`` (MuJoCo's dry friction is
  a soft constraint force, a stick-slip law of its own, not the builtin plant's tanh or
  Karnopp law; for ``stick_slip`` the level is max(coulomb, static)). Its constraint is
  stiffened (``dof_solimp`` near 1, ``dof_solref`` time constant 2 dt) because with MuJoCo's
  defaults a loaded joint creeps through its friction;
- joint limits: limited hinge/slide joints (MuJoCo's soft limit constraints) if
  ``joint_limits``, else unlimited;
- torques: ``ctrl`` of one unclamped motor per joint (gear 1), set before each ``mj_step`` and
  held over the step;
- integrator: ``rk4`` -> MuJoCo ``RK4`` (explicit, ctrl constant within the step, as the builtin
  RK4 holds τ); ``semi_implicit`` -> MuJoCo ``Euler`` (semi-implicit Euler, implicit in the
  joint damping — with viscous friction it therefore differs slightly from the builtin
  semi-implicit step, which treats damping explicitly).

MuJoCo signals a blown-up state by a "bad qacc" warning and resets the data; the backend turns
that into a divergence (status BACKEND_ERROR) at the step where it happened.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from armdyn.errors import ScenarioError
from armdyn.sim import integrators as ig
from armdyn.sim.backends import BACKEND_ERROR
from armdyn.sim.divergence import Bounds
from armdyn.sim.plant import Plant, payload_inertia_matrix
from armdyn.sim.settings import SimSettings

FloatArray = NDArray[np.float64]

__all__ = ["MujocoBackend", "build_mujoco_model"]


def build_mujoco_model(plant: Plant, settings: SimSettings):  # type: ignore[no-untyped-def]
    """(mujoco.MjModel, payload body id or −1) for the plant and settings."""
    try:
        import mujoco  # noqa: F401
    except ImportError as exc:  # pragma: no cover - optional extra
        raise ScenarioError("backend mujoco: mujoco is not installed "
                            "(pip install 'armdyn[mujoco]')") from exc
    from armdyn.model.mjcf import mujoco_model

    spec = plant.spec
    integrator = "RK4" if settings.integrator == "rk4" else "Euler"
    m = mujoco_model(plant.model, timestep=settings.dt, integrator=integrator,
                     payload_mass=spec.payload_kg, payload_com=plant.payload_com_end_m,
                     gravity=True, armature=plant.armature, damping=True, geometry=False)
    n = plant.dof
    if m.nq != n or m.nv != n or m.nu != n:
        raise ScenarioError(f"backend mujoco: exported model has nq={m.nq}, nv={m.nv}, "
                            f"nu={m.nu}, expected {n} each")
    m.dof_damping[:] = plant.viscous
    m.dof_frictionloss[:] = np.maximum(plant.coulomb, plant.static) \
        if plant.friction_code == ig.FRICTION_KARNOPP else plant.coulomb
    if np.any(m.dof_frictionloss > 0):
        # MuJoCo's dry friction is a soft constraint; with its defaults a loaded joint creeps
        # (ITECH at rest under gravity, friction 1.5x the load: 0.7 rad in 1 s). Stiffen it so
        # it sticks (creep below 1e-4 rad/s there): impedance near 1, time constant 2 dt.
        m.dof_solimp[:] = (0.9999, 0.99999, 0.0001, 0.5, 2.0)
        m.dof_solref[:] = (2.0 * settings.dt, 1.0)
    lo, hi = plant.model.lower, plant.model.upper
    finite = np.isfinite(lo) & np.isfinite(hi)
    m.jnt_limited[:] = (finite & settings.joint_limits).astype(m.jnt_limited.dtype)
    m.actuator_ctrllimited[:] = 0
    m.actuator_forcelimited[:] = 0
    pid = -1
    if spec.payload_kg > 0:
        pid = int(mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "payload"))
        if pid < 0:
            raise ScenarioError("backend mujoco: the exported model has no 'payload' body")
        I = payload_inertia_matrix(spec)
        if I is not None:   # a body with its own inertia: principal moments and axes
            w, V = np.linalg.eigh(I)
            if np.linalg.det(V) < 0:
                V[:, 0] = -V[:, 0]
            quat = np.zeros(4)
            mujoco.mju_mat2Quat(quat, np.ascontiguousarray(V).ravel())
            m.body_inertia[pid] = np.maximum(w, 0.0)
            m.body_iquat[pid] = quat
            m.body_sameframe[pid] = 0   # the inertia frame is no longer the body frame
    return m, pid


class MujocoBackend:
    """Steps a ``mujoco.MjData`` of the plant (see the module docstring)."""

    name = "mujoco"
    fills_qdd = False

    def __init__(self, plant: Plant, settings: SimSettings, bounds: Bounds) -> None:
        import mujoco

        self._mj = mujoco
        self.model, self._payload_id = build_mujoco_model(plant, settings)
        self.data = mujoco.MjData(self.model)
        self._payload_mass = float(plant.spec.payload_kg)
        self._payload_inertia = (self.model.body_inertia[self._payload_id].copy()
                                 if self._payload_id >= 0 else np.zeros(3))
        self._attached = 1
        self._vbound = np.asarray(bounds.velocity, dtype=np.float64)
        self._warn = mujoco.mjtWarning.mjWARN_BADQACC
        n = plant.dof
        self.q = np.zeros(n)
        self.qd = np.zeros(n)
        self.bad = np.zeros((2, n))
        self.message = ""

    def reset(self, q0: FloatArray, qd0: FloatArray) -> None:
        self._mj.mj_resetData(self.model, self.data)
        self.data.qpos[:] = q0
        self.data.qvel[:] = qd0
        self.q[:] = q0
        self.qd[:] = qd0

    def _set_payload(self, on: int) -> None:
        if self._payload_id >= 0 and on != self._attached:
            self.model.body_mass[self._payload_id] = self._payload_mass if on else 0.0
            self.model.body_inertia[self._payload_id] = self._payload_inertia if on else 0.0
            self._attached = on

    def advance(self, taus: FloatArray, plant_index: NDArray[np.int64], out_q: FloatArray,
                out_qd: FloatArray, out_qdd: FloatArray) -> tuple[int, int, int]:
        # out_qdd is not filled (MuJoCo's RK4 leaves a stage's qacc in MjData): the loop
        # computes q̈ from the plant model afterwards (fills_qdd = False)
        mj, m, d = self._mj, self.model, self.data
        warn = d.warning[self._warn]
        qpos, qvel, ctrl = d.qpos, d.qvel, d.ctrl
        steps = taus.shape[0]
        for j in range(steps):
            out_q[j] = qpos
            out_qd[j] = qvel
            if plant_index[j] != self._attached:
                self._set_payload(int(plant_index[j]))
            ctrl[:] = taus[j]
            before = warn.number
            mj.mj_step(m, d)
            if warn.number != before:       # MuJoCo gave up and reset the data
                self.q[:] = out_q[j]
                self.qd[:] = out_qd[j]
                self.bad[0] = qpos
                self.bad[1] = qvel
                self.message = "MuJoCo reported bad accelerations (mjWARN_BADQACC)"
                return j, BACKEND_ERROR, -1
        # finiteness and the velocity bound, checked for the whole chunk at once: row r + 1
        # (or the final state) is the result of step r
        vel = np.concatenate([out_qd[1:steps], qvel[None, :]])
        pos = np.concatenate([out_q[1:steps], qpos[None, :]])
        finite = np.isfinite(vel).all(axis=1) & np.isfinite(pos).all(axis=1)
        over = np.abs(vel) > self._vbound
        bad_rows = ~finite | over.any(axis=1)
        if bad_rows.any():
            r = int(np.argmax(bad_rows))
            self.q[:] = out_q[r]
            self.qd[:] = out_qd[r]
            self.bad[0] = pos[r]
            self.bad[1] = vel[r]
            if not finite[r]:
                return r, ig.NOT_FINITE, -1
            return r, ig.VELOCITY, int(np.argmax(over[r]))
        self.q[:] = qpos
        self.qd[:] = qvel
        return steps, ig.OK, -1
