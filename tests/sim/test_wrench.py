"""External wrench on the end effector: MuJoCo's xfrc_applied (force at the body's CoM, world
frame) against qfrc_applied = Jᵀ F with armdyn's Jacobian, the builtin backend (τ_ext = Jᵀ F in
its dynamics) against the MuJoCo backend (xfrc_applied) in closed loop, the spring contact, and
bad input."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import armdyn
from armdyn.control import TaskImpedance, ImpedanceConfig
from armdyn.errors import ScenarioError
from armdyn.sim import PlantSpec, SimSettings, simulate
from armdyn.sim.wrench import ExternalWrench
from armdyn.trajectory import Hold

Q0 = np.array([-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085])


@pytest.mark.parametrize("name", ["itech", "panda"])
def test_xfrc_applied_equals_jacobian_transpose(name: str) -> None:
    from armdyn.model.mjcf import mujoco_model

    robot = armdyn.load_robot(name)
    m = mujoco_model(robot.model, geometry=False)
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "end_effector")
    body = m.site_bodyid[site]
    base = m.body_parentid[m.jnt_bodyid[0]]                 # the base frame's body
    rng = np.random.default_rng(3)
    n = robot.dof
    for _ in range(4):
        q, qd = rng.uniform(-1, 1, n), rng.uniform(-1, 1, n)
        w = rng.normal(size=6) * [10, 10, 10, 1, 1, 1]        # base frame, at the end frame
        for d in (d1, d2):
            d.qpos[:], d.qvel[:] = q, qd
            mujoco.mj_kinematics(m, d)
        R = d1.xmat[base].reshape(3, 3)
        f, mu = R @ w[:3], R @ w[3:]
        d1.xfrc_applied[body, :3] = f
        d1.xfrc_applied[body, 3:] = mu + np.cross(d1.site_xpos[site] - d1.xipos[body], f)
        d2.qfrc_applied[:] = robot.jacobian(q).T @ w
        mujoco.mj_forward(m, d1)
        mujoco.mj_forward(m, d2)
        np.testing.assert_allclose(d1.qacc, d2.qacc, rtol=1e-9, atol=1e-9)


def _push_run(backend: str, wrench: ExternalWrench, duration: float = 1.5):
    robot = armdyn.load_robot("itech")
    T0 = robot.forward_kinematics(Q0)
    ctrl = TaskImpedance(robot, ImpedanceConfig(stiffness_position=400.0,
                                                stiffness_orientation=40.0))
    return simulate(robot, ctrl, Hold.at(T0[:3, 3], T0[:3, :3], duration),
                    SimSettings(duration_s=duration),
                    PlantSpec(friction="none", external_wrench=wrench), backend=backend, q0=Q0)


def test_builtin_and_mujoco_push_agree() -> None:
    w = ExternalWrench(kind="push", force_n=(3.0, -6.0, 4.0), torque_nm=(0.2, 0.0, -0.3),
                       start_s=0.2, duration_s=0.8)
    a = _push_run("builtin", w)
    b = _push_run("mujoco", w)
    assert a.stable and b.stable
    moved = np.abs(a.position - a.position[0]).max()
    assert moved > 0.01                              # the push does move the arm (> 10 mm)
    assert np.abs(a.position - b.position).max() < 1e-6 * max(1.0, moved / 1e-3)
    np.testing.assert_array_equal(a.external_wrench[:200], 0.0)
    np.testing.assert_array_equal(a.external_wrench[200:1000], [[3, -6, 4, 0.2, 0, -0.3]] * 800)
    np.testing.assert_array_equal(a.external_wrench[1000:], 0.0)


def test_spring_contact_pulls_back_to_its_anchor() -> None:
    robot = armdyn.load_robot("itech")
    p0 = robot.forward_kinematics(Q0)[:3, 3]
    anchor = p0 + np.array([0.0, 0.02, 0.0])
    w = ExternalWrench(kind="spring", stiffness_n_m=400.0, damping_n_s_m=5.0,
                       anchor_m=tuple(anchor), start_s=0.0)
    log = _push_run("builtin", w, duration=2.0)
    # two equal springs in series: the end frame settles half way to the anchor
    np.testing.assert_allclose(log.position[-1], p0 + 0.5 * (anchor - p0), atol=2e-5)
    f = log.external_wrench[-1, :3]
    np.testing.assert_allclose(f, -400.0 * (log.position[-1] - anchor), atol=0.02)


def test_bad_wrench() -> None:
    with pytest.raises(ScenarioError, match="kind"):
        ExternalWrench(kind="shove")
    with pytest.raises(ScenarioError, match="force_n"):
        ExternalWrench(force_n=(1.0, 2.0))
    with pytest.raises(ScenarioError, match="duration_s"):
        ExternalWrench(duration_s=-1.0)
    with pytest.raises(ScenarioError, match="unknown"):
        PlantSpec(external_wrench={"force": [1, 2, 3]})
