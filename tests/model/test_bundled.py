"""The bundled robots: each loads, states its sources, and the UR5 and Panda files (DH tables
+ inertial data) agree with Pinocchio loading the makers' URDFs (example-robot-data)."""

from __future__ import annotations

import importlib.metadata
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

import armdyn
from armdyn.model.loader import bundled_robot_path


def _urdf(name: str) -> Path:
    dist = importlib.metadata.distribution("example-robot-data")
    for f in dist.files or []:
        if str(f).endswith(name):
            return Path(str(dist.locate_file(f)))
    pytest.skip(f"{name} not shipped by example-robot-data")


def test_bundled_names_and_sources():
    names = armdyn.bundled_robots()
    assert {"itech", "ur5", "panda"} <= set(names)
    for name in names:
        robot = armdyn.load_robot(name)
        assert robot.model.source, f"{name}: no source stated"
        assert "source" in bundled_robot_path(name).read_text()


CASES = [
    # (bundled name, URDF file, tip link, rotation URDF root <- DH base)
    ("ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", np.diag([-1.0, -1.0, 1.0])),
    ("panda", "panda_description/urdf/panda.urdf", "panda_link8", np.eye(3)),
]


def _close(a: np.ndarray, b: np.ndarray, what: str) -> None:
    np.testing.assert_allclose(a, b, rtol=1e-9, atol=1e-9 * max(1.0, float(np.abs(b).max())),
                               err_msg=what)


@pytest.mark.parametrize("name,urdf,tip,R_base", CASES)
def test_bundled_arm_matches_pinocchio_urdf(name, urdf, tip, R_base):
    """The DH files against Pinocchio's reduced model of the makers' unmodified URDF: every
    joint that is not one of ours (the Panda's fingers) locked at 0, which Pinocchio merges
    with the hand into link 7 — the bundled Panda carries its hand and closed fingers."""
    robot = armdyn.load_robot(name)
    pm_full = pin.buildModelFromUrdf(str(_urdf(urdf)))
    ours = set(robot.joint_names)
    lock = [pm_full.getJointId(nm) for nm in pm_full.names[1:] if nm not in ours]
    assert (name == "panda") == bool(lock)
    q_ref = pin.neutral(pm_full)  # the finger joints' 0 is inside their limits [0, 0.04]
    pm = pin.buildReducedModel(pm_full, lock, q_ref) if lock else pm_full
    pd = pm.createData()
    fid = pm.getFrameId(tip)
    rng = np.random.default_rng(7)
    n = robot.dof
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1.0, 1.0, size=(3, n))
        tau_pin = pin.rnea(pm, pd, q, qd, qdd).copy()
        _close(robot.inverse_dynamics(q, qd, qdd), tau_pin, f"{name}: rnea")
        B = pin.crba(pm, pd, q)
        _close(robot.mass_matrix(q), np.triu(B) + np.triu(B, 1).T, f"{name}: crba")
        _close(robot.gravity_torques(q), pin.computeGeneralizedGravity(pm, pd, q),
               f"{name}: gravity")
        _close(robot.forward_dynamics(q, qd, tau_pin), pin.aba(pm, pd, q, qd, tau_pin),
               f"{name}: aba")
        pin.framesForwardKinematics(pm, pd, q)
        T_pin = pd.oMf[fid].homogeneous
        T = robot.forward_kinematics(q)
        _close(R_base @ T[:3, 3], T_pin[:3, 3], f"{name}: end position")
        _close(R_base @ T[:3, :3], T_pin[:3, :3], f"{name}: end orientation")


def test_bundled_names_match_the_urdf_frames():
    assert (armdyn.load_robot("ur5").model.base_link,
            armdyn.load_robot("ur5").model.tip_link) == ("base", "tool0")
    assert (armdyn.load_robot("panda").model.base_link,
            armdyn.load_robot("panda").model.tip_link) == ("panda_link0", "panda_link8")
    itech = armdyn.load_robot("itech").model
    assert (itech.base_link, itech.tip_link) == ("base_link", "tool")
