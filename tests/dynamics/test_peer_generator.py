"""The core against Pinocchio on the model team's random chains (tests/model/chains.py),
which add what tests/chains_core.py leaves out: armature on every joint, position limits on
some joints, friction, a base transform. A second generator guards against blind spots of one."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "model"))
from chains_core import assert_close, random_q  # noqa: E402
from peers import to_pinocchio  # noqa: E402

chains = pytest.importorskip("chains")

from armdyn.robot import Robot  # noqa: E402

LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED
CASES = [(n, conv, pr) for conv in ("standard_dh", "modified_dh") for n in (2, 3, 6, 7, 12)
         for pr in (0.0, 0.3)]


@pytest.mark.parametrize("n,conv,prismatic", CASES)
def test_core_matches_pinocchio_on_the_model_teams_chains(n: int, conv: str,
                                                          prismatic: float) -> None:
    rng = np.random.default_rng(100 * n + len(conv) + int(10 * prismatic))
    model = chains.random_dh_model(rng, n, conv, prismatic=prismatic, gravity=True)
    robot = Robot(model)
    pm, fid = to_pinocchio(model)
    pd = pm.createData()
    for _ in range(3):
        q, qd, qdd, tau = random_q(robot, rng), rng.uniform(-2, 2, n), rng.uniform(-5, 5, n), \
            rng.uniform(-10, 10, n)
        pin.forwardKinematics(pm, pd, q, qd, np.zeros(n))
        pin.updateFramePlacements(pm, pd)
        assert_close(robot.forward_kinematics(q), pd.oMf[fid].homogeneous, "FK")
        jd = np.r_[pin.getFrameClassicalAcceleration(pm, pd, fid, LWA).linear,
                   pin.getFrameAcceleration(pm, pd, fid, LWA).angular]
        assert_close(robot.jacobian_dot_qdot(q, qd), jd, "J̇q̇")
        assert_close(robot.jacobian(q), pin.computeFrameJacobian(pm, pd, q, fid, LWA), "J")
        assert_close(robot.inverse_dynamics(q, qd, qdd), pin.rnea(pm, pd, q, qd, qdd), "τ")
        B = pin.crba(pm, pd, q)
        assert_close(robot.mass_matrix(q), np.triu(B) + np.triu(B, 1).T, "B")
        assert_close(robot.coriolis_matrix(q, qd), pin.computeCoriolisMatrix(pm, pd, q, qd), "C")
        assert_close(robot.gravity_torques(q), pin.computeGeneralizedGravity(pm, pd, q), "g")
        assert_close(robot.forward_dynamics(q, qd, tau), pin.aba(pm, pd, q, qd, tau), "q̈")
