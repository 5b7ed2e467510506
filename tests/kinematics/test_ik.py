"""Position inverse kinematics: round trips, limits, and failures that say why."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from chains_core import random_q, robot_for  # noqa: E402

from armdyn.errors import IKError
from armdyn.kinematics.ik import IKResult, max_reach, solve_ik
from armdyn.kinematics.rotations import geodesic_angle
from armdyn.robot import Robot


def _check_solution(robot: Robot, res: IKResult, T: np.ndarray,
                    position_only: bool = False) -> None:
    assert res.success, res.message
    Tq = robot.forward_kinematics(res.q)
    assert np.linalg.norm(Tq[:3, 3] - T[:3, 3]) <= 1e-6
    assert res.position_error_m == pytest.approx(np.linalg.norm(Tq[:3, 3] - T[:3, 3]), abs=1e-12)
    if not position_only:
        assert geodesic_angle(Tq[:3, :3], T[:3, :3]) <= 1e-6
    m = robot.model
    assert (res.q >= m.lower).all() and (res.q <= m.upper).all()
    assert "converged" in res.message


@pytest.mark.parametrize("cid", ["itech", "std7r", "mdh6p"])
def test_round_trip_of_reachable_poses(cid: str) -> None:
    robot = robot_for(cid)
    rng = np.random.default_rng(21)
    for _ in range(20 if cid == "itech" else 6):
        q_star = random_q(robot, rng)
        T = robot.forward_kinematics(q_star)
        _check_solution(robot, solve_ik(robot, T, seed=1), T)


def test_round_trip_from_a_nearby_start_takes_few_iterations() -> None:
    robot = robot_for("itech")
    q_star = np.array([0.3, 0.5, -0.4, 0.9, 0.6, 0.2])
    T = robot.forward_kinematics(q_star)
    res = solve_ik(robot, T, q_star + 0.05)
    _check_solution(robot, res, T)
    assert res.iterations < 30 and res.attempts == 1


def test_position_only() -> None:
    robot = robot_for("itech")
    T = robot.forward_kinematics(np.array([0.2, -0.6, 0.3, 1.0, -0.5, 0.4]))
    T_off = T.copy()
    T_off[:3, :3] = np.eye(3)  # an orientation we do not ask for
    res = solve_ik(robot, T_off, position_only=True)
    _check_solution(robot, res, T_off, position_only=True)


def test_limits_are_respected_on_the_way_and_at_the_end() -> None:
    robot = robot_for("itech")
    m = robot.model
    tight = Robot(m.with_changes(lower=np.full(6, -0.8), upper=np.full(6, 0.8)))
    rng = np.random.default_rng(3)
    for _ in range(4):
        q_star = rng.uniform(-0.7, 0.7, 6)
        T = tight.forward_kinematics(q_star)
        res = solve_ik(tight, T, np.full(6, 0.79), seed=2)
        _check_solution(tight, res, T)


def test_target_only_reachable_outside_the_limits_fails_with_limits_message() -> None:
    robot = robot_for("itech")
    tight = Robot(robot.model.with_changes(lower=np.full(6, -0.3), upper=np.full(6, 0.3)))
    T = robot.forward_kinematics(np.array([0.0, 1.2, 0.0, 0.0, 0.0, 0.0]))
    res = solve_ik(tight, T, restarts=3)
    assert not res.success
    assert "limits" in res.message and "joint2" in res.message, res.message
    assert (np.abs(res.q) <= 0.3).all()
    free = solve_ik(tight, T, respect_limits=False)
    assert free.success, free.message


def test_unreachable_target_reports_failure() -> None:
    robot = robot_for("itech")
    T = np.eye(4)
    T[:3, 3] = [2.0, 0.0, 0.0]
    res = solve_ik(robot, T)
    assert not res.success
    assert "unreachable" in res.message and "2 m" in res.message, res.message
    assert res.position_error_m > 1.0
    with pytest.raises(IKError, match="unreachable"):
        solve_ik(robot, T, raise_on_failure=True)
    assert max_reach(robot) == pytest.approx(0.16496 + 0.219 + 0.213 + 0.21718)


def test_unreachable_within_the_reach_bound_is_detected_by_the_solver() -> None:
    """0.5 m below the base along −z_0 is inside the crude reach bound (0.81 m from the base
    origin) but 0.66496 m from the shoulder (at z = 0.16496), which the 0.649 m arm cannot span."""
    robot = robot_for("itech")
    T = np.eye(4)
    T[:3, 3] = [0.0, 0.0, -0.5]
    for position_only in (True, False):
        res = solve_ik(robot, T, restarts=3, position_only=position_only)
        assert not res.success
        assert res.message.startswith("unreachable"), res.message
        assert res.position_error_m >= 0.66496 - 0.64918 - 1e-6  # at least the geometric gap


def test_max_iterations_is_reported() -> None:
    robot = robot_for("itech")
    T = robot.forward_kinematics(np.array([0.3, 0.5, -0.4, 0.9, 0.6, 0.2]))
    res = solve_ik(robot, T, max_iterations=2, restarts=0)
    assert not res.success and res.iterations == 2
    assert res.message.startswith("max iterations"), res.message


def test_restarts_are_reproducible() -> None:
    robot = robot_for("std7r")
    q_star = random_q(robot, np.random.default_rng(5))
    T = robot.forward_kinematics(q_star)
    a = solve_ik(robot, T, seed=4, max_iterations=15)
    b = solve_ik(robot, T, seed=4, max_iterations=15)
    np.testing.assert_array_equal(a.q, b.q)
    assert a.iterations == b.iterations and a.attempts == b.attempts


def test_bad_arguments_are_named() -> None:
    robot = robot_for("itech")
    T = robot.forward_kinematics(np.zeros(6))
    with pytest.raises(ValueError, match="T_target"):
        solve_ik(robot, np.eye(3))
    bad = T.copy()
    bad[:3, :3] *= 2
    with pytest.raises(ValueError, match="T_target"):
        solve_ik(robot, bad)
    with pytest.raises(ValueError, match="q0"):
        solve_ik(robot, T, np.zeros(5))
    with pytest.raises(ValueError, match="max_iterations"):
        solve_ik(robot, T, max_iterations=0)
    with pytest.raises(ValueError, match="tol_position"):
        solve_ik(robot, T, tol_position=-1.0)


# ------------------------------------------------------ full-turn joints: nearest the seed
def _ur5() -> Robot:
    import armdyn

    return armdyn.load_robot("ur5")


def test_ur5_full_turn_joints_stay_near_the_seed() -> None:
    """Issue 9.6: UR5 (joints 1-6 range ±2π) with q1 = 0.1 seeded at q + 0.2 gave q1 = −6.18."""
    robot = _ur5()
    m = robot.model
    assert np.all(m.upper - m.lower >= 2 * np.pi)
    q = np.array([0.1, -1.2, 1.4, -0.8, 0.15, -0.05])
    T = robot.forward_kinematics(q)
    res = solve_ik(robot, T, q + 0.2)
    _check_solution(robot, res, T)
    np.testing.assert_allclose(res.q, q, atol=1e-5)
    # seeds a whole turn away get the solution a whole turn away (still within ±2π)
    for k in (0, 4, 5):
        seed = q + 0.2
        seed[k] -= 2 * np.pi
        res = solve_ik(robot, T, seed)
        _check_solution(robot, res, T)
        expected = q.copy()
        if m.lower[k] <= seed[k] - 0.2:  # joint 6: −0.05 − 2π is beyond −2π
            expected[k] = seed[k] - 0.2
        np.testing.assert_allclose(res.q, expected, atol=1e-5)


def test_continuous_joints_return_the_equivalent_nearest_the_seed() -> None:
    robot = _ur5()
    m = robot.model
    free = robot.with_model(m.with_changes(lower=np.full(6, -np.inf), upper=np.full(6, np.inf)))
    q = np.array([3.0, -1.2, 1.4, -0.8, 3.05, -3.1])
    T = free.forward_kinematics(q)
    seed = q + 0.2
    seed[[0, 4, 5]] += [2 * np.pi, 4 * np.pi, -2 * np.pi]   # several turns away, unbounded
    res = solve_ik(free, T, seed)
    _check_solution(free, res, T)
    expected = q.copy()
    expected[[0, 4, 5]] += [2 * np.pi, 4 * np.pi, -2 * np.pi]
    np.testing.assert_allclose(res.q, expected, atol=1e-5)
    assert np.all(np.abs(res.q - seed) <= np.pi)


def test_restarted_solution_is_still_reported_nearest_the_seed() -> None:
    robot = _ur5()
    q = np.array([-2.5, -1.0, 1.2, -1.5, 0.4, 2.9])
    T = robot.forward_kinematics(q)
    seed = np.array([2.0, -2.0, -1.0, 1.0, -2.0, -2.0])
    res = solve_ik(robot, T, seed, restarts=30, seed=1)
    _check_solution(robot, res, T)
    for i in range(6):  # no whole-turn equivalent within the limits is nearer the seed
        for shift in (-2 * np.pi, 2 * np.pi):
            other = res.q[i] + shift
            if robot.model.lower[i] <= other <= robot.model.upper[i]:
                assert abs(other - seed[i]) >= abs(res.q[i] - seed[i])
