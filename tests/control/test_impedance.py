"""Task-space impedance control: the steady deflection under a push is K⁻¹F, a zero push holds
the pose, the closed loop is passive (energy balance of the simulated run: stored energy never
exceeds the work the push did), the return overshoots no more than the damping ratio allows
(none at ζ = 1), the damping decouples the modes, and on the 7-joint Panda the posture term
works in the null space without moving the end effector."""

from __future__ import annotations

import math

import numpy as np
import pytest

import armdyn
from armdyn.control import CONTROLLERS, ImpedanceConfig, TaskImpedance
from armdyn.control.impedance import ratio_damping
from armdyn.dynamics.operational_space import task_inertia
from armdyn.errors import ControlError
from armdyn.kinematics.rotations import orientation_error_axis_angle
from armdyn.sim import PlantSpec, SimSettings, simulate
from armdyn.sim.wrench import ExternalWrench
from armdyn.trajectory import Hold

Q0 = np.array([-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085])


def _run(robot, q0, cfg, wrench, duration, rate=250.0):
    T0 = robot.forward_kinematics(q0)
    ctrl = TaskImpedance(robot, cfg)
    log = simulate(robot, ctrl, Hold.at(T0[:3, 3], T0[:3, :3], duration),
                   SimSettings(duration_s=duration, control_rate_hz=rate),
                   PlantSpec(friction="none", external_wrench=wrench), q0=q0)
    assert log.stable, log.reason
    return T0, log


def test_registered() -> None:
    assert CONTROLLERS["impedance"] is TaskImpedance


@pytest.mark.parametrize("force", [(0.0, 10.0, 0.0), (6.0, -4.0, 8.0)])
def test_steady_deflection_is_force_over_stiffness(force) -> None:
    robot = armdyn.load_robot("itech")
    K = np.array([400.0, 600.0, 800.0])
    cfg = ImpedanceConfig(stiffness_position=K.tolist(), stiffness_orientation=60.0)
    w = ExternalWrench(kind="push", force_n=force, start_s=0.2)
    T0, log = _run(robot, Q0, cfg, w, 2.5)
    np.testing.assert_allclose(log.position[-1] - T0[:3, 3], np.array(force) / K, rtol=2e-3,
                               atol=1e-6)


def test_zero_push_holds_the_pose() -> None:
    robot = armdyn.load_robot("itech")
    T0, log = _run(robot, Q0, ImpedanceConfig(), ExternalWrench(kind="push"), 1.0)
    assert np.abs(log.position - T0[:3, 3]).max() < 1e-9
    assert np.abs(log.qd).max() < 1e-7


def test_closed_loop_is_passive() -> None:
    robot = armdyn.load_robot("itech")
    kp, ko = 500.0, 50.0
    w = ExternalWrench(kind="push", force_n=(0.0, 10.0, 5.0), torque_nm=(0.3, 0.0, 0.0),
                       start_s=0.2, duration_s=1.0)
    # the continuous law: controller at the physics rate (a zero-order hold adds its own lag)
    T0, log = _run(robot, Q0, ImpedanceConfig(stiffness_position=kp, stiffness_orientation=ko),
                   w, 2.5, rate=1000.0)
    B = robot.mass_matrix(log.q)
    kinetic = 0.5 * np.einsum("bi,bij,bj->b", log.qd, B, log.qd)
    e = log.position - T0[:3, 3]
    theta = np.array([np.linalg.norm(orientation_error_axis_angle(T0[:3, :3], R))
                      for R in log.rotation])
    V = kinetic + 0.5 * kp * (e * e).sum(axis=1) + 0.5 * ko * theta ** 2
    power = np.einsum("bk,bki,bi->b", log.external_wrench, robot.jacobian(log.q), log.qd)
    work = np.concatenate([[0.0], np.cumsum(0.5 * (power[1:] + power[:-1])) * 1e-3])
    stored = V - V[0]
    assert work.max() > 0.2                            # the push did work (J)
    assert np.all(stored <= work + 1e-3 * work.max())  # never more energy than was put in
    dissipated = work[-1] - stored[-1]
    assert dissipated > 0.9 * work.max()               # and the damping took it out


@pytest.mark.parametrize("zeta", [1.0, 0.7, 0.4])
def test_return_overshoot_within_what_the_damping_gives(zeta: float) -> None:
    robot = armdyn.load_robot("itech")
    cfg = ImpedanceConfig(stiffness_position=500.0, stiffness_orientation=50.0,
                          damping_ratio=zeta)
    w = ExternalWrench(kind="push", force_n=(0.0, 10.0, 0.0), start_s=0.2, duration_s=2.0)
    T0, log = _run(robot, Q0, cfg, w, 4.0)
    d = (log.position - T0[:3, 3])[:, 1]
    steady = d[2000]
    after = d[log.t >= 2.2]
    overshoot = max(0.0, -after.min()) / steady
    # a second-order mode released from rest overshoots by exp(−πζ/√(1−ζ²)) (0 at ζ = 1)
    bound = 0.0 if zeta >= 1 else math.exp(-math.pi * zeta / math.sqrt(1 - zeta * zeta))
    assert overshoot <= bound + 0.005
    if zeta < 1:
        assert overshoot > 0.3 * bound                 # and it does overshoot


def test_ratio_damping_decouples_the_modes() -> None:
    robot = armdyn.load_robot("itech")
    Lam = task_inertia(robot, Q0)
    K = np.diag([500.0, 500.0, 500.0, 50.0, 50.0, 50.0])
    D = ratio_damping(Lam, K, 0.8)
    # with Λ = Lᵀ-congruent coordinates: the modes of (Λ, K) are also modes of D with 2ζω
    w, V = np.linalg.eigh(Lam)
    Lm = (V / np.sqrt(w)) @ V.T
    omega2, U = np.linalg.eigh(Lm @ K @ Lm)
    Dm = U.T @ Lm @ D @ Lm @ U
    np.testing.assert_allclose(Dm, np.diag(2 * 0.8 * np.sqrt(omega2)), atol=1e-8 * np.abs(Dm).max())


def test_panda_nullspace_posture() -> None:
    robot = armdyn.load_robot("panda")
    q0 = np.array([0.0, -0.5, 0.0, -2.0, 0.0, 1.6, 0.8])
    posture = q0 + np.array([0.3, 0.0, -0.3, 0.0, 0.2, 0.0, 0.0])
    cfg = ImpedanceConfig(stiffness_position=600.0, stiffness_orientation=60.0,
                          nullspace_stiffness=20.0, q_posture=posture.tolist())
    f = np.array([0.0, 0.0, -12.0])
    T0, log = _run(robot, q0, cfg, ExternalWrench(kind="push", force_n=tuple(f), start_s=0.5),
                   4.0)
    # the null-space motion (before the push) does not move the end effector
    assert np.abs(log.position[:500] - T0[:3, 3]).max() < 2e-4
    moved = np.linalg.norm(log.q[499] - q0)
    assert moved > 0.05                                 # the self-motion did happen
    # under the push the end effector still yields by K⁻¹F
    np.testing.assert_allclose(log.position[-1] - T0[:3, 3], f / 600.0, rtol=5e-3, atol=2e-5)


def test_bad_options() -> None:
    robot = armdyn.load_robot("itech")
    with pytest.raises(ControlError, match="nullspace"):
        TaskImpedance(robot, ImpedanceConfig(nullspace_stiffness=10.0))
    with pytest.raises(ControlError, match="damping_ratio"):
        ImpedanceConfig(damping_ratio=0.0)
    with pytest.raises(ControlError, match="stiffness"):
        TaskImpedance(robot, ImpedanceConfig(stiffness_position=0.0))
    with pytest.raises(ControlError):
        TaskImpedance.from_options(robot, {"stiffnes": 3})


def test_desired_inertia_with_the_wrist_sensor() -> None:
    """M_d ë + D ė + K e = −F_ext: under a step push the deflection follows the critically
    damped response of the desired 6 kg, F/K (1 − (1 + ωt) e^(−ωt)), ω = √(K/M_d), not the
    arm's own task inertia; it needs the F/T sensor's external wrench (one sample old)."""
    from armdyn.sim.ft_sensor import FTSensorSettings

    robot = armdyn.load_robot("itech")
    T0 = robot.forward_kinematics(Q0)
    K, md, F = 500.0, 6.0, 10.0
    push = ExternalWrench(kind="push", force_n=(0.0, F, 0.0), start_s=0.2)

    def run(cfg):
        log = simulate(robot, TaskImpedance(robot, cfg), Hold.at(T0[:3, 3], T0[:3, :3], 1.5),
                       SimSettings(duration_s=1.5, control_rate_hz=1000.0,
                                   ft_sensor=FTSensorSettings(rate_hz=1000.0)),
                       PlantSpec(friction="none", external_wrench=push), q0=Q0)
        assert log.stable, log.reason
        return (log.position - T0[:3, 3])[:, 1], log.t

    d, t = run(ImpedanceConfig(stiffness_position=K, stiffness_orientation=50.0,
                               inertia_position=md, inertia_orientation=0.3))
    w = math.sqrt(K / md)
    s = np.maximum(t - 0.2, 0.0)
    expected = np.where(t > 0.2, F / K * (1 - (1 + w * s) * np.exp(-w * s)), 0.0)
    assert np.abs(d - expected).max() < 0.06 * F / K
    assert d[-1] == pytest.approx(F / K, rel=1e-3)
    # without the shaping the arm answers with its own Λ (lighter along y0: faster)
    d0, _ = run(ImpedanceConfig(stiffness_position=K, stiffness_orientation=50.0))
    assert np.abs(d0 - expected).max() > 3 * np.abs(d - expected).max()
    with pytest.raises(ControlError, match="both or neither"):
        TaskImpedance(robot, ImpedanceConfig(inertia_position=2.0))
