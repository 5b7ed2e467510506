"""Inverse dynamics (RNEA) against Pinocchio's rnea (with armature and external forces) and
MuJoCo's mj_inverse, on ITECH and random chains.

The MuJoCo model is written here from the armdyn model with a minimal MJCF builder of this
file's own (independent of armdyn's exporter): one body per joint, placed by the joint's
constant placement, the link's inertia as a full inertia about its CoM.
"""

from __future__ import annotations

import sys
from pathlib import Path

import mujoco
import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import (CHAIN_IDS, assert_close, pin_for, random_dh_model, random_q,  # noqa: E402
                         robot_for, states)
from peers import to_pinocchio  # noqa: E402

from armdyn.model.model import Model
from armdyn.robot import Robot


def _quat(R: np.ndarray) -> np.ndarray:
    """(w, x, y, z) of a rotation matrix (scalar part chosen >= 0; MuJoCo normalises)."""
    tr = np.trace(R)
    cands = [1 + tr, 1 + 2 * R[0, 0] - tr, 1 + 2 * R[1, 1] - tr, 1 + 2 * R[2, 2] - tr]
    k = int(np.argmax(cands))
    s = 0.5 / np.sqrt(cands[k])
    if k == 0:
        q = [0.25 / s, (R[2, 1] - R[1, 2]) * s, (R[0, 2] - R[2, 0]) * s, (R[1, 0] - R[0, 1]) * s]
    elif k == 1:
        q = [(R[2, 1] - R[1, 2]) * s, 0.25 / s, (R[0, 1] + R[1, 0]) * s, (R[0, 2] + R[2, 0]) * s]
    elif k == 2:
        q = [(R[0, 2] - R[2, 0]) * s, (R[0, 1] + R[1, 0]) * s, 0.25 / s, (R[1, 2] + R[2, 1]) * s]
    else:
        q = [(R[1, 0] - R[0, 1]) * s, (R[0, 2] + R[2, 0]) * s, (R[1, 2] + R[2, 1]) * s, 0.25 / s]
    return np.array(q)


def _v(x) -> str:
    return " ".join(repr(float(v)) for v in np.ravel(x))


def mjcf_of(model: Model) -> str:
    """A minimal MJCF string of ``model``: bodies nested joint by joint, no contacts."""
    open_tags, close_tags = [], []
    for i in range(model.dof):
        P = model.placement[i]
        I = model.inertia[i]
        full = [I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]]
        jtype = "hinge" if model.joint_types[i] == 0 else "slide"
        open_tags.append(
            f'<body name="b{i}" pos="{_v(P[:3, 3])}" quat="{_v(_quat(P[:3, :3]))}">'
            f'<joint name="j{i}" type="{jtype}" axis="{_v(model.axis[i])}" '
            f'armature="{float(model.armature[i])!r}" damping="0" limited="false"/>'
            f'<inertial pos="{_v(model.com[i])}" mass="{float(model.mass[i])!r}" '
            f'fullinertia="{_v(full)}"/>')
        close_tags.append("</body>")
    return (f'<mujoco><compiler angle="radian" balanceinertia="false" boundmass="0" '
            f'boundinertia="0"/><option gravity="{_v(model.gravity)}" timestep="0.001">'
            f'<flag contact="disable" constraint="disable"/></option>'
            f'<worldbody>{"".join(open_tags)}{"".join(close_tags)}</worldbody></mujoco>')


def mj_inverse_torques(model: Model, states_) -> list[np.ndarray]:
    mm = mujoco.MjModel.from_xml_string(mjcf_of(model))
    md = mujoco.MjData(mm)
    out = []
    for q, qd, qdd in states_:
        md.qpos[:], md.qvel[:], md.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(mm, md)
        out.append(md.qfrc_inverse.copy())
    return out


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_rnea_matches_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    for q, qd, qdd, _ in states(cid):
        assert_close(robot.inverse_dynamics(q, qd, qdd), pin.rnea(pm, pd, q, qd, qdd), f"{cid} τ")


@pytest.mark.parametrize("cid", ["itech", "std7p", "mdh12p"])
def test_rnea_without_gravity_matches_pinocchio_in_zero_gravity(cid: str) -> None:
    robot = robot_for(cid)
    pm, _ = to_pinocchio(robot.model.with_changes(gravity=np.zeros(3)))
    pd = pm.createData()
    for q, qd, qdd, _ in states(cid):
        assert_close(robot.inverse_dynamics(q, qd, qdd, gravity=False),
                     pin.rnea(pm, pd, q, qd, qdd), f"{cid} τ without gravity")


@pytest.mark.parametrize("n,conv", [(6, "standard_dh"), (7, "modified_dh")])
def test_rnea_with_armature_matches_pinocchio(n: int, conv: str) -> None:
    rng = np.random.default_rng(n)
    model = random_dh_model(rng, n, conv, prismatic=0.3, armature=True)
    assert (model.armature > 0).all()
    robot = Robot(model)
    pm, _ = to_pinocchio(model)
    pd = pm.createData()
    for _ in range(5):
        q, qd, qdd = random_q(robot, rng), rng.normal(size=n), rng.normal(size=n)
        tau = robot.inverse_dynamics(q, qd, qdd)
        assert_close(tau, pin.rnea(pm, pd, q, qd, qdd), "τ with armature")
        assert_close(robot.inverse_dynamics(q, qd, qdd, armature=False),
                     tau - model.armature * qdd, "armature=False drops armature·q̈")


def _ext_forces_in_joint_frames(robot: Robot, q: np.ndarray, w: np.ndarray) -> list:
    """Pinocchio's fext: the wrench w = [f; μ] (base axes, moment about the end frame's origin)
    as a force on the last joint, in that joint's LOCAL frame, moment about its origin."""
    J = robot.joint_poses(q)[-1]
    Rj, pj = J[:3, :3], J[:3, 3]
    pe = robot.forward_kinematics(q)[:3, 3]
    f, mu = w[:3], w[3:]
    mu_j = mu + np.cross(pe - pj, f)
    fext = [pin.Force.Zero() for _ in range(robot.dof + 1)]
    fext[-1] = pin.Force(Rj.T @ f, Rj.T @ mu_j)
    return fext


@pytest.mark.parametrize("cid", ["itech", "std6p", "mdh7r", "std12p"])
def test_rnea_with_external_wrench(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    rng = np.random.default_rng(3)
    for q, qd, qdd, _ in states(cid):
        w = rng.uniform(-20, 20, 6)
        tau = robot.inverse_dynamics(q, qd, qdd, f_ext=w)
        assert_close(tau, robot.inverse_dynamics(q, qd, qdd) - robot.jacobian(q).T @ w,
                     f"{cid} τ = RNEA − Jᵀ f")
        fext = _ext_forces_in_joint_frames(robot, q, w)
        assert_close(tau, pin.rnea(pm, pd, q, qd, qdd, fext), f"{cid} τ vs pin.rnea(fext)")


def test_friction_option_adds_viscous_and_coulomb_torques() -> None:
    base = robot_for("std6r").model
    visc, coul = np.linspace(0.1, 0.6, 6), np.linspace(0.5, 1.0, 6)
    robot = Robot(base.with_changes(viscous=visc, coulomb=coul))
    q, qd, qdd, _ = states("std6r", count=1)[0]
    qd[2] = 0.0
    extra = robot.inverse_dynamics(q, qd, qdd, friction=True) - robot.inverse_dynamics(q, qd, qdd)
    assert_close(extra, visc * qd + coul * np.sign(qd), "friction torques")
    assert extra[2] == 0.0


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_rnea_matches_mujoco_mj_inverse(cid: str) -> None:
    robot = robot_for(cid)
    st_ = [s[:3] for s in states(cid)]
    for (q, qd, qdd), tau_mj in zip(st_, mj_inverse_torques(robot.model, st_)):
        assert_close(robot.inverse_dynamics(q, qd, qdd), tau_mj, f"{cid} τ vs mj_inverse")


def test_rnea_with_armature_matches_mujoco() -> None:
    rng = np.random.default_rng(11)
    model = random_dh_model(rng, 6, "modified_dh", prismatic=0.3, armature=True)
    robot = Robot(model)
    st_ = [(random_q(robot, rng), rng.normal(size=6), rng.normal(size=6)) for _ in range(5)]
    for (q, qd, qdd), tau_mj in zip(st_, mj_inverse_torques(model, st_)):
        assert_close(robot.inverse_dynamics(q, qd, qdd), tau_mj, "τ with armature vs MuJoCo")


def test_the_mujoco_check_can_fail() -> None:
    """The MuJoCo comparison is sensitive: a 1 % heavier last link changes the torques."""
    robot = robot_for("itech")
    m = robot.model
    heavier = m.with_changes(mass=np.r_[m.mass[:-1], 1.01 * m.mass[-1]])
    q, qd, qdd, _ = states("itech", count=1)[0]
    (tau_mj,) = mj_inverse_torques(heavier, [(q, qd, qdd)])
    with pytest.raises(AssertionError):
        assert_close(robot.inverse_dynamics(q, qd, qdd), tau_mj, "must differ")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), cid=st.sampled_from(["itech", "std7p", "mdh12r"]))
def test_rnea_is_affine_in_qdd_and_splits_into_b_c_g(seed: int, cid: str) -> None:
    """Property: τ(q, q̇, q̈) = B(q) q̈ + C(q, q̇) q̇ + g(q)."""
    robot = robot_for(cid)
    rng = np.random.default_rng(seed)
    n = robot.dof
    q, qd, qdd = random_q(robot, rng), rng.uniform(-3, 3, n), rng.uniform(-10, 10, n)
    rhs = robot.mass_matrix(q) @ qdd + robot.coriolis_matrix(q, qd) @ qd + robot.gravity_torques(q)
    assert_close(robot.inverse_dynamics(q, qd, qdd), rhs, "τ = Bq̈ + Cq̇ + g")
