"""Chains at and beyond the one-state kernels' stack frame, against Pinocchio.

The one-state kernels keep their work arrays on the stack for up to STACK_JOINTS joints
(:mod:`armdyn._stack`); a longer chain goes through the batched kernels. Both sides of that
line must give Pinocchio's answers, through the fast path (arrays as given) and the checked
path (lists), with and without ``out=``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import assert_close, random_dh_model, random_q  # noqa: E402
from peers import to_pinocchio  # noqa: E402

from armdyn._stack import STACK_JOINTS
from armdyn.robot import Robot

SIZES = (STACK_JOINTS, STACK_JOINTS + 1)


def _case(n: int):
    rng = np.random.default_rng(700 + n)
    model = random_dh_model(rng, n, "modified_dh", prismatic=0.2, armature=True)
    robot = Robot(model)
    pm, fid = to_pinocchio(model)
    q = random_q(robot, rng)
    qd, qdd = rng.uniform(-1, 1, size=(2, n))
    return robot, pm, pm.createData(), fid, q, qd, qdd


@pytest.mark.parametrize("n", SIZES)
def test_dynamics_of_a_long_chain_match_pinocchio(n: int) -> None:
    robot, pm, pd, _, q, qd, qdd = _case(n)
    B = pin.crba(pm, pd, q)
    B = np.triu(B) + np.triu(B, 1).T
    tau = pin.rnea(pm, pd, q, qd, qdd)
    cases = {
        "mass_matrix": (lambda *a, **k: robot.mass_matrix(*a, **k), (q,), B),
        "inverse_dynamics": (lambda *a, **k: robot.inverse_dynamics(*a, **k), (q, qd, qdd), tau),
        "gravity_torques": (lambda *a, **k: robot.gravity_torques(*a, **k), (q,),
                            pin.computeGeneralizedGravity(pm, pd, q)),
        "nonlinear_effects": (lambda *a, **k: robot.nonlinear_effects(*a, **k), (q, qd),
                              pin.nonLinearEffects(pm, pd, q, qd)),
        "forward_dynamics": (lambda *a, **k: robot.forward_dynamics(*a, **k), (q, qd, tau), qdd),
        "coriolis_matrix": (lambda *a, **k: robot.coriolis_matrix(*a, **k), (q, qd),
                            pin.computeCoriolisMatrix(pm, pd, q, qd)),
    }
    for name, (fn, args, expected) in cases.items():
        # forward_dynamics meets q̈ to ~1e-11 here (B's condition number ~1e5)
        assert_close(fn(*args), expected, f"n={n} {name}")
        assert_close(fn(*[a.tolist() for a in args]), expected, f"n={n} {name} (lists)")
        out = np.empty_like(expected)
        assert fn(*args, out=out) is out
        assert_close(out, expected, f"n={n} {name} (out=)")


@pytest.mark.parametrize("n", SIZES)
def test_kinematics_of_a_long_chain_match_pinocchio(n: int) -> None:
    robot, pm, pd, fid, q, qd, _ = _case(n)
    pin.forwardKinematics(pm, pd, q, qd, np.zeros(n))
    pin.updateFramePlacements(pm, pd)
    assert_close(robot.forward_kinematics(q), pd.oMf[fid].homogeneous, f"n={n} FK")
    assert_close(robot.jacobian(q),
                 pin.computeFrameJacobian(pm, pd, q, fid, pin.LOCAL_WORLD_ALIGNED),
                 f"n={n} J")
    pin.forwardKinematics(pm, pd, q, qd, np.zeros(n))
    acc = pin.getFrameClassicalAcceleration(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
    assert_close(robot.jacobian_dot_qdot(q, qd), acc.vector, f"n={n} J̇q̇")


def test_a_long_chain_still_names_a_bad_input() -> None:
    robot, *_ = _case(STACK_JOINTS + 1)
    q = np.zeros(STACK_JOINTS + 1)
    q[3] = np.nan
    with pytest.raises(ValueError, match="q"):
        robot.mass_matrix(q)
    with pytest.raises(ValueError, match="q"):
        robot.inverse_dynamics(q[:-1], q, q)
