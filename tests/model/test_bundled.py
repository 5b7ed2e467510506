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
    # (bundled name, URDF file, tip link, rotation base_link <- DH base)
    ("ur5", "ur_description/urdf/ur5_robot.urdf", "tool0", np.diag([-1.0, -1.0, 1.0])),
    ("panda", "panda_description/urdf/panda.urdf", "panda_link8", np.eye(3)),
]


@pytest.mark.parametrize("name,urdf,tip,R_base", CASES)
def test_bundled_arm_matches_pinocchio_urdf(name, urdf, tip, R_base):
    robot = armdyn.load_robot(name)
    pm_full = pin.buildModelFromUrdf(str(_urdf(urdf)))
    # lock every joint that is not one of ours (the panda's fingers) at zero
    ours = set(robot.joint_names)
    lock = [pm_full.getJointId(nm) for nm in pm_full.names[1:] if nm not in ours]
    pm = pin.buildReducedModel(pm_full, lock, pin.neutral(pm_full)) if lock else pm_full
    pd = pm.createData()
    fid = pm.getFrameId(tip)
    rng = np.random.default_rng(7)
    n = robot.dof
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1.0, 1.0, size=(3, n))
        if name != "panda":  # the panda's hand rides on link 7 in the URDF: see the next test
            tau_pin = pin.rnea(pm, pd, q, qd, qdd)
            tau = robot.inverse_dynamics(q, qd, qdd)
            assert np.allclose(tau, tau_pin, rtol=1e-9, atol=1e-9 * max(1, abs(tau_pin).max()))
            B = pin.crba(pm, pd, q)
            B = np.triu(B) + np.triu(B, 1).T
            assert np.allclose(robot.mass_matrix(q), B, rtol=1e-9, atol=1e-9 * abs(B).max())
        pin.framesForwardKinematics(pm, pd, q)
        p_pin = pd.oMf[fid].translation
        p_ours = R_base @ robot.forward_kinematics(q)[:3, 3]
        assert np.allclose(p_ours, p_pin, atol=1e-9), (name, p_ours, p_pin)


def test_panda_links_match_pinocchio_without_hand():
    """Panda: our 7 links against Pinocchio on the URDF with hand and fingers made massless."""
    robot = armdyn.load_robot("panda")
    pm_full = pin.buildModelFromUrdf(str(_urdf("panda_description/urdf/panda.urdf")))
    ours = set(robot.joint_names)
    lock = [pm_full.getJointId(nm) for nm in pm_full.names[1:] if nm not in ours]
    pm = pin.buildReducedModel(pm_full, lock, pin.neutral(pm_full))
    # the hand (and the locked fingers) hang on joint 7: remove their inertia from it
    j7 = pm.getJointId("panda_joint7")
    pm_ref = pin.buildModelFromUrdf(str(_urdf("panda_description/urdf/panda.urdf")))
    link7 = pm_ref.inertias[pm_ref.getJointId("panda_joint7")]
    # Pinocchio merged link7 + hand + fingers into joint 7's body; rebuild it from link7 only
    pm.inertias[j7] = link7
    pd = pm.createData()
    rng = np.random.default_rng(3)
    for _ in range(5):
        q, qd, qdd = rng.uniform(-1.0, 1.0, size=(3, 7))
        tau_pin = pin.rnea(pm, pd, q, qd, qdd)
        assert np.allclose(robot.inverse_dynamics(q, qd, qdd), tau_pin, rtol=1e-9,
                           atol=1e-9 * abs(tau_pin).max())
