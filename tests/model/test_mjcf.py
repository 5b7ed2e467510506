"""MJCF export against MuJoCo's own algorithms: mj_inverse, mj_fullM, mj_forward (with
MuJoCo's default gravity), the end-frame site's pose in the base body and its Jacobian,
damping, and the hidden payload."""

from __future__ import annotations

import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import mujoco
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
from chains import random_dh_model  # noqa: E402

import armdyn  # noqa: E402
from armdyn.errors import ModelError  # noqa: E402
from armdyn.model.mjcf import MIN_MASS, mujoco_model, to_mjcf  # noqa: E402
from armdyn.model.model import Model  # noqa: E402
from armdyn.robot import Robot  # noqa: E402

RTOL = 1e-9
CASES = ["itech", "std3", "std6_prismatic", "mod7", "mod5_prismatic", "std12"]


def case_model(case: str) -> Model:
    if case == "itech":
        return armdyn.load_robot("itech").model
    rng = np.random.default_rng(100 + CASES.index(case))
    n = int("".join(c for c in case if c.isdigit()))
    convention = "standard_dh" if case.startswith("std") else "modified_dh"
    return random_dh_model(rng, n, convention, prismatic=0.4 if "prismatic" in case else 0.0)


def assert_close(a: np.ndarray, b: np.ndarray, what: str, rtol: float = RTOL) -> None:
    scale = max(1.0, float(np.abs(b).max()))
    np.testing.assert_allclose(a, b, rtol=rtol, atol=rtol * scale, err_msg=what)


def states(model: Model, seed: int, count: int = 4):
    """Random states with q inside the position limits (a limit in contact would add a
    constraint force to MuJoCo's inverse dynamics)."""
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(model.lower), model.lower, -np.pi)
    hi = np.where(np.isfinite(model.upper), model.upper, np.pi)
    for _ in range(count):
        q = lo + (hi - lo) * rng.uniform(0.1, 0.9, model.dof)
        qd, qdd = rng.uniform(-2.0, 2.0, (2, model.dof))
        yield q, qd, qdd


def full_mass_matrix(mm: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    """Dense mass matrix from MuJoCo (mj_fullM's signature changed in MuJoCo 4)."""
    M = np.zeros((mm.nv, mm.nv))
    try:
        mujoco.mj_fullM(mm, d, M)
    except TypeError:
        mujoco.mj_fullM(mm, M, d.qM)
    return M


def mj_inverse(mm: mujoco.MjModel, q: np.ndarray, qd: np.ndarray,
               qdd: np.ndarray) -> tuple[np.ndarray, mujoco.MjData]:
    d = mujoco.MjData(mm)
    d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
    mujoco.mj_inverse(mm, d)
    return d.qfrc_inverse.copy(), d


@pytest.mark.parametrize("world", ["gravity", "base"])
@pytest.mark.parametrize("case", CASES)
def test_mujoco_matches_our_dynamics(case: str, world: str) -> None:
    model = case_model(case)
    robot = Robot(model)
    # mj_inverse subtracts passive damping forces: no damping
    mm = mujoco_model(model, damping=False, world=world)
    sid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_SITE, model.tip_link)
    bid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_BODY, model.base_link)
    assert sid >= 0 and bid >= 0
    assert mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_SITE, "end_effector") >= 0
    if world == "gravity":
        # no gravity written: MuJoCo's own default (9.81 m/s² along −z, to its parser's last bit)
        default_gravity = mujoco.MjModel.from_xml_string("<mujoco/>").opt.gravity
        np.testing.assert_array_equal(mm.opt.gravity, default_gravity)
        np.testing.assert_allclose(mm.opt.gravity, [0.0, 0.0, -9.81], rtol=1e-12)
    else:
        np.testing.assert_allclose(mm.opt.gravity, model.base[:3, :3] @ model.gravity,
                                   atol=1e-12)
        np.testing.assert_allclose(mm.body_pos[bid], model.base[:3, 3], atol=1e-12)
    for q, qd, qdd in states(model, seed=len(case)):
        tau, d = mj_inverse(mm, q, qd, qdd)
        assert_close(tau, robot.inverse_dynamics(q, qd, qdd), "mj_inverse")
        assert_close(full_mass_matrix(mm, d), robot.mass_matrix(q), "mj_fullM")
        mujoco.mj_kinematics(mm, d)
        mujoco.mj_comPos(mm, d)
        T, B = np.eye(4), np.eye(4)
        T[:3, :3] = d.site_xmat[sid].reshape(3, 3)
        T[:3, 3] = d.site_xpos[sid]
        B[:3, :3] = d.xmat[bid].reshape(3, 3)
        B[:3, 3] = d.xpos[bid]
        assert_close(np.linalg.solve(B, T), robot.forward_kinematics(q), "end site in base")
        jacp, jacr = np.zeros((3, mm.nv)), np.zeros((3, mm.nv))
        mujoco.mj_jacSite(mm, d, jacp, jacr, sid)
        R6 = np.kron(np.eye(2), B[:3, :3])
        assert_close(np.vstack([jacp, jacr]), R6 @ robot.jacobian(q), "mj_jacSite")
        # forward dynamics: MuJoCo's qacc for our torques
        d2 = mujoco.MjData(mm)
        d2.qpos[:], d2.qvel[:], d2.qfrc_applied[:] = q, qd, robot.inverse_dynamics(q, qd, qdd)
        mujoco.mj_forward(mm, d2)
        assert_close(d2.qacc, qdd, "mj_forward qacc", rtol=1e-7)


def compiled_inertia(mm: mujoco.MjModel, bid: int) -> np.ndarray:
    """A body's inertia about its CoM in the body frame as MuJoCo compiled it [kg·m²]."""
    R = np.zeros(9)
    mujoco.mju_quat2Mat(R, mm.body_iquat[bid])
    R = R.reshape(3, 3)
    return R @ np.diag(mm.body_inertia[bid]) @ R.T


@pytest.mark.parametrize("case", CASES)
def test_inertia_is_exported_in_principal_axes(case: str) -> None:
    """The export writes each link's principal moments and axes (diaginertia + quat), so MuJoCo
    has nothing to diagonalise: its ``fullinertia`` solver is version-dependent (MuJoCo 3.1.0
    rebuilds the inertia only to 1e-6 of it, joint torques to 3e-7 relative)."""
    model = case_model(case)
    mm = mujoco_model(model, damping=False)
    inertials = ET.fromstring(to_mjcf(model)).iter("inertial")
    assert not [e for e in inertials if "fullinertia" in e.attrib]
    for i, name in enumerate(model.link_names):
        bid = mujoco.mj_name2id(mm, mujoco.mjtObj.mjOBJ_BODY, name)
        I = model.inertia[i]
        np.testing.assert_allclose(compiled_inertia(mm, bid), I, rtol=0,
                                   atol=1e-14 * np.abs(I).max(), err_msg=name)


@pytest.mark.parametrize("case", ["itech", "std6_prismatic"])
def test_damping_armature_and_gravity_switches(case: str) -> None:
    model = case_model(case)
    model = model.with_changes(viscous=np.linspace(0.5, 2.0, model.dof))
    robot = Robot(model)
    mm = mujoco_model(model.with_changes(coulomb=np.zeros(model.dof)))
    # values pass through MuJoCo's XML parser: equal to the last few bits, not bit for bit
    np.testing.assert_allclose(mm.dof_damping, model.viscous, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(mm.dof_armature, model.armature, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(mujoco_model(model).dof_frictionloss, model.coulomb, rtol=1e-12,
                               atol=1e-15)
    bare = mujoco_model(model, armature=False, damping=False, gravity=False)
    assert not bare.dof_damping.any() and not bare.dof_armature.any()
    assert not bare.dof_frictionloss.any() and not bare.opt.gravity.any()
    for q, qd, qdd in states(model, seed=7, count=3):
        tau, _ = mj_inverse(mm, q, qd, qdd)  # passive damping −D q̇ is subtracted
        assert_close(tau, robot.inverse_dynamics(q, qd, qdd) + model.viscous * qd, "damped")
        tau0, _ = mj_inverse(bare, q, qd, qdd)
        assert_close(tau0, robot.inverse_dynamics(q, qd, qdd, gravity=False, armature=False),
                     "no gravity, no armature")


@pytest.mark.parametrize("case", ["itech", "mod7"])
def test_hidden_payload(case: str) -> None:
    model = case_model(case)
    mass, com = 2.0, np.array([0.01, -0.02, 0.05])
    plain = mujoco_model(model, damping=False)
    loaded = mujoco_model(model, damping=False, payload_mass=mass, payload_com=com)
    assert mujoco.mj_name2id(loaded, mujoco.mjtObj.mjOBJ_BODY, "payload") >= 0
    assert mujoco.mj_name2id(plain, mujoco.mjtObj.mjOBJ_BODY, "payload") == -1
    assert loaded.nq == plain.nq == model.dof
    robot, carrying = Robot(model), Robot(model).with_model(model.with_payload(mass, com))
    for q, qd, qdd in states(model, seed=3, count=3):
        tau_plain, _ = mj_inverse(plain, q, qd, qdd)
        tau_loaded, _ = mj_inverse(loaded, q, qd, qdd)
        ours = robot.inverse_dynamics(q, qd, qdd)
        theirs = carrying.inverse_dynamics(q, qd, qdd)
        assert np.abs(theirs - ours).max() > 1e-2  # the payload matters ...
        assert_close(tau_loaded - tau_plain, theirs - ours, "payload effect")  # ... exactly so


def test_options_and_structure() -> None:
    model = case_model("itech")
    mm = mujoco_model(model, timestep=0.002, integrator="implicitfast")
    assert mm.opt.timestep == 0.002
    assert mm.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    assert mm.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    assert mm.nu == model.dof and not mm.actuator_ctrllimited.any()
    np.testing.assert_array_equal(mm.actuator_gear[:, 0], 1.0)
    assert [mm.joint(i).name for i in range(mm.njnt)] == list(model.joint_names)
    np.testing.assert_allclose(mm.jnt_range, np.c_[model.lower, model.upper])
    np.testing.assert_allclose(mm.body_mass[2:], model.mass, rtol=1e-12)  # world, base, links
    assert mm.ngeom > 0 and mujoco_model(model, geometry=False).ngeom == 0
    assert mujoco_model(model, integrator="RK4").opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    continuous = model.with_changes(lower=np.full(6, -np.inf), upper=np.full(6, np.inf))
    assert not mujoco_model(continuous).jnt_limited.any()


def test_massless_link_gets_a_tiny_mass() -> None:
    model = case_model("std3")
    model = model.with_changes(mass=np.array([2.0, 0.0, 1.5]),
                               inertia=np.stack([model.inertia[0], np.zeros((3, 3)),
                                                 np.diag([0.0, 1e-3, 1e-3])]))
    mm = mujoco_model(model, damping=False)
    assert mm.body_mass[3] == MIN_MASS and mm.body_mass[2] == 2.0 and mm.body_mass[4] == 1.5
    robot = Robot(model)
    for q, qd, qdd in states(model, seed=1, count=2):
        tau, _ = mj_inverse(mm, q, qd, qdd)
        np.testing.assert_allclose(tau, robot.inverse_dynamics(q, qd, qdd), rtol=0, atol=1e-7)


def test_bad_options() -> None:
    model = case_model("std3")
    with pytest.raises(ValueError, match="integrator"):
        to_mjcf(model, integrator="leapfrog")
    with pytest.raises(ValueError, match="timestep"):
        to_mjcf(model, timestep=0.0)
    with pytest.raises(ValueError, match="payload_mass"):
        to_mjcf(model, payload_mass=-1.0)
    with pytest.raises(ValueError, match="payload_com"):
        to_mjcf(model, payload_mass=1.0, payload_com=[0.0, 1.0])
    assert issubclass(ModelError, ValueError)
