"""Frame-level kinematics against Pinocchio: the pose and the Jacobian of every link frame
(and the base and end frames) in Pinocchio's three reference frames, on ITECH and the random
chains. Pinocchio gets each link frame as an OP_FRAME on its joint, placed by the model's
``link_offset``; it computes the poses and Jacobians itself (``getFrameJacobian``)."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from chains_core import CHAIN_IDS, assert_close, robot_for, states
from peers import to_pinocchio

REFS = {"local": pin.LOCAL, "world": pin.WORLD, "local_world_aligned": pin.LOCAL_WORLD_ALIGNED}


def _pin_with_link_frames(model):
    pm, fid_end = to_pinocchio(model)
    fids = [pm.getFrameId("universe")]
    for k in range(model.dof):
        L = model.link_offset[k]
        fids.append(pm.addFrame(pin.Frame(f"L{k + 1}", k + 1, 0,
                                          pin.SE3(L[:3, :3].copy(), L[:3, 3].copy()),
                                          pin.FrameType.OP_FRAME)))
    return pm, pm.createData(), fids, fid_end


@pytest.mark.parametrize("chain_id", CHAIN_IDS)
def test_frame_pose_and_jacobian_match_pinocchio(chain_id: str) -> None:
    robot = robot_for(chain_id)
    pm, pd, fids, fid_end = _pin_with_link_frames(robot.model)
    frames = list(range(robot.dof + 1)) + ["end"]
    for q, *_ in states(chain_id, count=3):
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        for frame in frames:
            fid = fid_end if frame == "end" else fids[frame]
            assert_close(robot.frame_pose(q, frame), pd.oMf[fid].homogeneous,
                         f"{chain_id} pose of frame {frame}")
            for ref, pref in REFS.items():
                J = robot.frame_jacobian(q, frame, reference=ref)
                assert_close(J, pin.getFrameJacobian(pm, pd, fid, pref),
                             f"{chain_id} {ref} Jacobian of frame {frame}")


def test_end_frame_agrees_with_the_end_frame_methods() -> None:
    robot = robot_for("itech")
    q = states("itech", count=1)[0][0]
    np.testing.assert_array_equal(robot.frame_pose(q, "end"), robot.forward_kinematics(q))
    assert_close(robot.frame_jacobian(q, "end"), robot.jacobian(q), "end Jacobian")
    names = robot.model.link_names
    np.testing.assert_array_equal(robot.frame_pose(q, names[2]), robot.frame_pose(q, 3))
    np.testing.assert_array_equal(robot.frame_pose(q, "base"), np.eye(4))


def test_frame_methods_take_a_batch() -> None:
    robot = robot_for("itech")
    Q = np.stack([s[0] for s in states("itech", count=3)])
    J = robot.frame_jacobian(Q, 4, reference="world")
    assert J.shape == (3, 6, robot.dof)
    for k in range(3):
        np.testing.assert_array_equal(J[k], robot.frame_jacobian(Q[k], 4, reference="world"))


@pytest.mark.parametrize("frame,ref", [(-1, "local"), (99, "local"), ("nope", "local"),
                                       (1.5, "local"), (True, "local"), (2, "global")])
def test_bad_frames_are_named(frame, ref) -> None:
    robot = robot_for("itech")
    with pytest.raises(ValueError, match="^(frame|reference): "):
        robot.frame_jacobian(np.zeros(robot.dof), frame, reference=ref)
