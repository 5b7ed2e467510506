"""Forward kinematics against Pinocchio on ITECH and random chains, and its invariants."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import CHAIN_IDS, assert_close, pin_for, robot_for, states  # noqa: E402


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_end_pose_matches_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, fid = pin_for(cid)
    for q, *_ in states(cid):
        pin.forwardKinematics(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        assert_close(robot.forward_kinematics(q), pd.oMf[fid].homogeneous, f"{cid} FK")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_joint_and_link_poses_match_pinocchio(cid: str) -> None:
    robot = robot_for(cid)
    pm, pd, _ = pin_for(cid)
    m = robot.model
    for q, *_ in states(cid, count=2):
        pin.forwardKinematics(pm, pd, q)
        J = robot.joint_poses(q)
        L = robot.link_poses(q)
        assert L.shape == (robot.dof + 1, 4, 4)
        np.testing.assert_array_equal(L[0], np.eye(4))
        for i in range(robot.dof):
            assert_close(J[i], pd.oMi[i + 1].homogeneous, f"{cid} joint frame {i}")
            assert_close(L[i + 1], pd.oMi[i + 1].homogeneous @ m.link_offset[i], f"{cid} link {i}")
        assert_close(L[-1] @ m.tool, robot.forward_kinematics(q), f"{cid} end = frame n @ tool")


@pytest.mark.parametrize("cid", CHAIN_IDS)
def test_pose_is_a_rigid_transform(cid: str) -> None:
    robot = robot_for(cid)
    for q, *_ in states(cid):
        T = robot.forward_kinematics(q)
        R = T[:3, :3]
        assert_close(R.T @ R, np.eye(3), "RᵀR", rtol=1e-13)
        assert abs(np.linalg.det(R) - 1.0) < 1e-13
        np.testing.assert_array_equal(T[3], [0.0, 0.0, 0.0, 1.0])


@pytest.mark.parametrize("cid", [c for c in CHAIN_IDS if c.endswith("p")])
def test_prismatic_joint_translates_end_along_its_axis(cid: str) -> None:
    robot = robot_for(cid)
    q, *_ = states(cid, count=1)[0]
    for i in np.flatnonzero(~robot.model.is_revolute):
        dq = np.zeros(robot.dof)
        dq[i] = 0.123
        T0, T1 = robot.forward_kinematics(q), robot.forward_kinematics(q + dq)
        axis = robot.joint_poses(q)[i, :3, :3] @ robot.model.axis[i]
        assert_close(T1[:3, :3], T0[:3, :3], "prismatic joint leaves the orientation")
        assert_close(T1[:3, 3] - T0[:3, 3], 0.123 * axis, "prismatic displacement")


def test_revolute_joint_rotates_end_about_its_axis() -> None:
    robot = robot_for("std7r")
    q, *_ = states("std7r", count=1)[0]
    i, angle = 3, 0.7
    Ji = robot.joint_poses(q)[i]
    dq = np.zeros(robot.dof)
    dq[i] = angle
    k = Ji[:3, :3] @ robot.model.axis[i]
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    Rk = np.eye(3) + np.sin(angle) * K + (1 - np.cos(angle)) * K @ K
    T0, T1 = robot.forward_kinematics(q), robot.forward_kinematics(q + dq)
    assert_close(T1[:3, :3], Rk @ T0[:3, :3], "rotation about joint axis")
    assert_close(T1[:3, 3], Ji[:3, 3] + Rk @ (T0[:3, 3] - Ji[:3, 3]), "position about joint axis")
