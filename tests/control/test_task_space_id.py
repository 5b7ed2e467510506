"""Task-space inverse dynamics: on the exact model the closed-loop error obeys the linear ODE
ë + K_D ė + K_P e = 0 (checked against the ODE's exact solution), and the torque is the inverse
dynamics of the reference when the arm is on it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from armdyn.control import Controller, TaskSpaceIDConfig, TaskSpaceInverseDynamics
from armdyn.kinematics.rotations import (euler_rate_matrix, geodesic_angle,
                                         orientation_error_quaternion, rotation_to_euler)
from control_testing import (chain3, chain7, closed_loop, itech, linear_error, sine_joints,
                             static_task, task_of, task_reference, wrap)

Q_ITECH = np.array([0.3, 0.5, -0.4, 1.0, 0.6, -0.3])
THESIS = dict(kp_position=900.0, kd_position=50.0, kp_orientation=1200.0, kd_orientation=75.0)


def task_errors(robot, ref_fn, ts, Q, QD, seq="ZYZ", euler=True):
    """(N, 6) errors and (N, 6) error rates: [p_d − p; φ_d − φ] (or the quaternion error)."""
    E = np.empty((ts.shape[0], 6))
    ED = np.empty((ts.shape[0], 6))
    for k, t in enumerate(ts):
        ref = ref_fn(t)
        T = robot.forward_kinematics(Q[k])
        v = robot.jacobian(Q[k]) @ QD[k]
        E[k, :3] = ref.position - T[:3, 3]
        ED[k, :3] = ref.linear_velocity - v[:3]
        if euler:
            phi = rotation_to_euler(T[:3, :3], seq)
            phi_d = rotation_to_euler(ref.rotation, seq)
            E[k, 3:] = wrap(phi_d - phi)
            ED[k, 3:] = (np.linalg.solve(euler_rate_matrix(phi_d, seq), ref.angular_velocity)
                         - np.linalg.solve(euler_rate_matrix(phi, seq), v[3:]))
        else:
            E[k, 3:] = orientation_error_quaternion(ref.rotation, T[:3, :3])
            ED[k, 3:] = ref.angular_velocity - v[3:]
    return E, ED


def _diag3(k):
    k = np.asarray(k, dtype=float)
    return np.diag(k) if k.ndim == 2 else np.broadcast_to(k, 3)


def gains(cfg):
    kpo = cfg.kp_position if cfg.kp_orientation is None else cfg.kp_orientation
    kdo = cfg.kd_position if cfg.kd_orientation is None else cfg.kd_orientation
    kp = np.r_[_diag3(cfg.kp_position), _diag3(kpo)]
    kd = np.r_[_diag3(cfg.kd_position), _diag3(kdo)]
    return kp, kd


def run_and_compare(robot, cfg, joints, dq0, dqd0, *, T=0.3, dt=1e-3, euler=True, cols=slice(0, 6),
                    controller=None):
    ref_fn = task_reference(robot, joints)
    ctrl = controller or TaskSpaceInverseDynamics(robot, cfg)
    j0 = joints(0.0)
    ts, Q, QD = closed_loop(robot, ctrl, ref_fn, j0.q + dq0, j0.qd + dqd0, dt, int(round(T / dt)))
    E, ED = task_errors(robot, ref_fn, ts, Q, QD, seq=cfg.euler_sequence, euler=euler)
    kp, kd = gains(cfg)
    expected = linear_error(ts, E[0, cols], ED[0, cols], kp[cols], kd[cols])
    return ts, E[:, cols], expected, Q


@pytest.mark.parametrize("fused", [True, False])
@pytest.mark.parametrize("inverse", ["inverse", "pinv", "dls"])
def test_itech_closed_loop_error_obeys_linear_ode(inverse, fused):
    robot = itech()
    cfg = TaskSpaceIDConfig(**THESIS, inverse=inverse, orientation_error="euler",
                            euler_sequence="ZYZ", saturate=False, fused=fused)
    joints = sine_joints(Q_ITECH, 0.2, seed=1)
    rng = np.random.default_rng(2)
    ts, E, expected, _ = run_and_compare(robot, cfg, joints, rng.uniform(-0.05, 0.05, 6),
                                         rng.uniform(-0.3, 0.3, 6))
    assert np.abs(E[0]).max() > 5e-3                   # a real initial error to decay
    assert np.abs(E[-1]).max() < 0.2 * np.abs(E[0]).max()
    np.testing.assert_allclose(E, expected, atol=2e-6)


def test_euler_error_dynamics_with_other_sequence_and_diagonal_gains():
    robot = itech()
    cfg = TaskSpaceIDConfig(kp_position=[400.0, 900.0, 1600.0], kd_position=[40.0, 60.0, 80.0],
                            kp_orientation=np.diag([500.0, 800.0, 1200.0]),
                            kd_orientation=[45.0, 56.0, 70.0], inverse="inverse",
                            orientation_error="euler", euler_sequence="XYZ", saturate=False)
    joints = sine_joints(np.array([0.2, -0.6, 0.5, 0.8, -0.7, 0.4]), 0.15, seed=3)
    phi = rotation_to_euler(robot.forward_kinematics(joints(0.0).q)[:3, :3], "XYZ")
    assert abs(math.cos(phi[1])) > 0.2                 # away from the XYZ singularity
    rng = np.random.default_rng(4)
    ts, E, expected, _ = run_and_compare(robot, cfg, joints, rng.uniform(-0.04, 0.04, 6),
                                         rng.uniform(-0.2, 0.2, 6))
    kp, kd = gains(cfg)
    assert kp.tolist() == [400, 900, 1600, 500, 800, 1200]
    np.testing.assert_allclose(E, expected, atol=2e-6)


@pytest.mark.parametrize("kind", ["quaternion", "axis_angle"])
def test_quaternion_and_axis_angle_errors(kind):
    """Position error obeys the ODE exactly; the orientation error converges."""
    robot = itech()
    cfg = TaskSpaceIDConfig(**THESIS, inverse="pinv", orientation_error=kind, saturate=False)
    joints = sine_joints(Q_ITECH, 0.2, seed=5)
    rng = np.random.default_rng(6)
    ref_fn = task_reference(robot, joints)
    ts, E, expected, Q = run_and_compare(robot, cfg, joints, rng.uniform(-0.1, 0.1, 6),
                                         rng.uniform(-0.3, 0.3, 6), T=0.5, euler=False,
                                         cols=slice(0, 3))
    np.testing.assert_allclose(E, expected, atol=2e-6)
    ang = [geodesic_angle(ref_fn(t).rotation, robot.forward_kinematics(q)[:3, :3])
           for t, q in zip(ts, Q)]
    assert ang[0] > 0.02
    assert ang[-1] < 0.03 * ang[0]


@pytest.mark.parametrize("kind", ["euler", "quaternion", "axis_angle"])
@pytest.mark.parametrize("inverse", ["inverse", "pinv", "dls"])
def test_commanded_task_acceleration_is_realised(kind, inverse):
    """On the exact model the end frame's acceleration J q̈ + J̇ q̇ (q̈ from forward dynamics)
    equals the resolved acceleration a, and a matches its formula."""
    robot = itech()
    cfg = TaskSpaceIDConfig(**THESIS, inverse=inverse, orientation_error=kind, saturate=False)
    ctrl = TaskSpaceInverseDynamics(robot, cfg)
    rng = np.random.default_rng(7)
    joints = sine_joints(Q_ITECH, 0.2, seed=8)
    for k in range(5):
        ref = task_of(robot, joints(0.1 * k))
        q = joints(0.1 * k).q + rng.uniform(-0.05, 0.05, 6)
        qd = rng.uniform(-0.5, 0.5, 6)
        tau = ctrl.torques(0.1 * k, q, qd, ref)
        qdd = robot.forward_dynamics(q, qd, tau)
        acc = robot.jacobian(q) @ qdd + robot.jacobian_dot_qdot(q, qd)
        info = ctrl.last
        np.testing.assert_allclose(acc, info.task_acceleration, atol=1e-8, rtol=1e-8)
        T = robot.forward_kinematics(q)
        v = robot.jacobian(q) @ qd
        e_p = ref.position - T[:3, 3]
        np.testing.assert_allclose(info.position_error, e_p, atol=1e-14)
        np.testing.assert_allclose(
            info.task_acceleration[:3],
            ref.linear_acceleration + 50.0 * (ref.linear_velocity - v[:3]) + 900.0 * e_p,
            atol=1e-10)
        if kind != "euler":
            w_err = ref.angular_velocity - v[3:]
            np.testing.assert_allclose(
                info.task_acceleration[3:],
                ref.angular_acceleration + 75.0 * w_err + 1200.0 * info.orientation_error,
                atol=1e-9)
        # τ = B y + N with the model's own B and N
        y = info.commanded_acceleration
        np.testing.assert_allclose(
            info.tau_command, robot.mass_matrix(q) @ y + robot.nonlinear_effects(q, qd),
            atol=1e-10)


@pytest.mark.parametrize("kind", ["euler", "quaternion", "axis_angle"])
def test_on_the_reference_torque_is_inverse_dynamics_of_the_motion(kind):
    robot = itech()
    ctrl = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**THESIS, orientation_error=kind,
                                                             inverse="inverse", saturate=False))
    joints = sine_joints(Q_ITECH, 0.2, seed=9)
    for t in (0.0, 0.37, 1.1):
        js = joints(t)
        tau = ctrl.torques(t, js.q, js.qd, task_of(robot, js))
        np.testing.assert_allclose(tau, robot.inverse_dynamics(js.q, js.qd, js.qdd),
                                   atol=1e-8)
        np.testing.assert_allclose(ctrl.last.position_error, 0.0, atol=1e-12)
        np.testing.assert_allclose(ctrl.last.orientation_error, 0.0, atol=1e-7)


def test_redundant_arm_pinv_with_posture_term():
    """7 joints, 6 task directions: the task error still obeys the ODE with a null-space
    posture term on, and the posture term acts in the null space only."""
    robot = chain7()
    q_post = np.array([0.0, -0.6, -0.5, -1.2, 0.3, 0.8, 0.0])
    cfg = TaskSpaceIDConfig(**THESIS, inverse="pinv", orientation_error="euler",
                            euler_sequence="ZYZ", saturate=False, nullspace_gain=25.0,
                            q_posture=q_post)
    q0 = np.array([0.27, -0.46, -0.92, -0.97, 0.63, 0.83, 0.21])
    phi = rotation_to_euler(robot.forward_kinematics(q0)[:3, :3], "ZYZ")
    assert 0.3 < phi[1] < math.pi - 0.3
    joints = sine_joints(q0, 0.15, seed=10)
    rng = np.random.default_rng(11)
    ts, E, expected, Q = run_and_compare(robot, cfg, joints, rng.uniform(-0.05, 0.05, 7),
                                         rng.uniform(-0.2, 0.2, 7))
    np.testing.assert_allclose(E, expected, atol=2e-6)
    # one tick: y = J⁺ b + (I − J⁺J) z, and J y = b
    ctrl = TaskSpaceInverseDynamics(robot, cfg)
    q, qd = Q[50], rng.uniform(-0.3, 0.3, 7)
    ref = task_of(robot, joints(0.05))
    ctrl.torques(0.05, q, qd, ref)
    J = robot.jacobian(q)
    b = ctrl.last.task_acceleration - robot.jacobian_dot_qdot(q, qd)
    y = ctrl.last.commanded_acceleration
    np.testing.assert_allclose(J @ y, b, atol=1e-9)
    z = 25.0 * (q_post - q) - 10.0 * qd
    Jp = np.linalg.pinv(J)
    np.testing.assert_allclose(y, Jp @ b + (np.eye(7) - Jp @ J) @ z, atol=1e-9)


def test_redundant_posture_reduces_null_space_drift():
    """Holding a pose, the posture term moves the arm towards q_posture along the self-motion,
    while without it the self-motion is left alone."""
    robot = chain7()
    q0 = np.array([0.27, -0.46, -0.92, -0.97, 0.63, 0.83, 0.21])
    q_post = q0 + np.array([0.3, 0.0, -0.3, 0.0, 0.2, 0.0, 0.1])
    ref = static_task(robot, q0)
    base = dict(**THESIS, inverse="pinv", orientation_error="quaternion", saturate=False)
    with_post = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(
        **base, nullspace_gain=20.0, q_posture=q_post))
    without = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**base))
    z = np.zeros(7)
    _, Qa, _ = closed_loop(robot, with_post, lambda t: ref, q0, z, 2e-3, 1000)
    _, Qb, _ = closed_loop(robot, without, lambda t: ref, q0, z, 2e-3, 50)
    np.testing.assert_allclose(Qb[-1], q0, atol=1e-9)       # at rest on target: nothing moves

    def null_part(q):  # the part of q_posture − q the task leaves free: (I − J⁺J)(q_p − q)
        J = robot.jacobian(q)
        return np.linalg.norm((np.eye(7) - np.linalg.pinv(J) @ J) @ (q_post - q))

    assert null_part(q0) > 0.05
    assert null_part(Qa[-1]) < 0.02 * null_part(q0)    # the posture settles along self-motion
    T = robot.forward_kinematics(Qa[-1])
    np.testing.assert_allclose(T[:3, 3], ref.position, atol=1e-6)   # the task still held
    assert geodesic_angle(T[:3, :3], ref.rotation) < 1e-6


def test_underactuated_arm_with_position_mask():
    """3 joints controlling the 3 position directions with the exact inverse."""
    robot = chain3()
    cfg = TaskSpaceIDConfig(kp_position=400.0, kd_position=40.0, inverse="inverse",
                            task_mask=[True, True, True, False, False, False], saturate=False)
    joints = sine_joints(np.array([0.4, 0.5, -1.1]), 0.2, seed=12)
    rng = np.random.default_rng(13)
    ts, E, expected, _ = run_and_compare(robot, cfg, joints, rng.uniform(-0.05, 0.05, 3),
                                         rng.uniform(-0.2, 0.2, 3), cols=slice(0, 3))
    assert np.abs(E[0]).max() > 5e-3
    np.testing.assert_allclose(E, expected, atol=2e-6)


def test_underactuated_arm_least_squares_without_mask_runs():
    robot = chain3()
    ctrl = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(inverse="dls"))
    q = np.array([0.4, 0.5, -1.1])
    tau = ctrl.torques(0.0, q, np.zeros(3), static_task(robot, q + 0.1))
    assert tau.shape == (3,) and np.isfinite(tau).all()
    assert ctrl.last.task_acceleration.shape == (6,)


def test_dls_bounds_commands_at_a_singularity():
    """At a stretched-out (singular) ITECH pose pinv asks for huge accelerations, DLS does not."""
    robot = itech()
    q = np.array([0.3, 0.0, 0.0, 0.0, 1e-6, 0.0])       # elbow straight and wrist aligned
    ref = static_task(robot, np.array([0.35, 0.05, 0.05, 0.0, 0.1, 0.0]))
    ys = {}
    for inv in ("pinv", "dls"):
        c = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(inverse=inv,
                                                              orientation_error="quaternion"))
        c.torques(0.0, q, np.zeros(6), ref)
        ys[inv] = np.linalg.norm(c.last.commanded_acceleration)
        sigma = c.last.extra["sigma_min"]
    assert sigma < 1e-3
    assert c.last.extra["damping"] > 0.0
    assert ys["dls"] < 1e-2 * ys["pinv"]


def test_believed_model_differs_from_plant():
    """A controller that ignores the plant's payload no longer cancels the dynamics: holding a
    pose it settles with a steady-state error, the one physics predicts; with the payload in
    its model it has none."""
    robot = itech()
    plant = robot.with_model(robot.model.with_payload(0.2))
    ref = static_task(robot, Q_ITECH)
    cfg = TaskSpaceIDConfig(**THESIS, orientation_error="quaternion", saturate=False)
    nominal = TaskSpaceInverseDynamics(plant, cfg, model=robot.model)
    aware = TaskSpaceInverseDynamics(plant, cfg)
    assert nominal.robot.model is robot.model
    z = np.zeros(6)
    _, Qn, QDn = closed_loop(plant, nominal, lambda t: ref, Q_ITECH, z, 2e-3, 750)
    _, Qa, _ = closed_loop(plant, aware, lambda t: ref, Q_ITECH, z, 2e-3, 50)
    err_n = np.linalg.norm(plant.forward_kinematics(Qn[-1])[:3, 3] - ref.position)
    err_a = np.linalg.norm(plant.forward_kinematics(Qa[-1])[:3, 3] - ref.position)
    assert err_a < 1e-9
    assert err_n > 1e-3
    assert np.abs(QDn[-1]).max() < 1e-4                # settled
    # At rest, B_m y + g_m = g_p with y = J⁻¹ a and a = K e: so a = J B_m⁻¹ (g_p − g_m).
    q = Qn[-1]
    predicted = robot.jacobian(q) @ np.linalg.solve(
        robot.mass_matrix(q), plant.gravity_torques(q) - robot.gravity_torques(q))
    np.testing.assert_allclose(nominal.last.task_acceleration, predicted, rtol=1e-3, atol=1e-3)


def test_protocol_and_last_tick():
    robot = itech()
    ctrl = TaskSpaceInverseDynamics(robot)
    assert isinstance(ctrl, Controller)
    assert ctrl.dof == 6 and ctrl.last is None
    ctrl.torques(0.5, Q_ITECH, np.zeros(6), static_task(robot, Q_ITECH + 0.05))
    info = ctrl.last
    assert info.t == 0.5
    for name, shape in (("tau", (6,)), ("tau_command", (6,)), ("saturated", (6,)),
                        ("position_error", (3,)), ("orientation_error", (3,)),
                        ("commanded_acceleration", (6,)), ("task_acceleration", (6,)),
                        ("task_velocity_error", (6,))):
        assert getattr(info, name).shape == shape, name
    assert info.joint_error is None
    first = info.tau.copy()
    ctrl.torques(0.6, Q_ITECH, np.zeros(6), static_task(robot, Q_ITECH))
    np.testing.assert_array_equal(info.tau, first)    # an older TickInfo is not overwritten
    ctrl.reset()
    assert ctrl.last is None


@pytest.mark.parametrize("kind", ["euler", "quaternion", "axis_angle"])
@pytest.mark.parametrize("inverse", ["inverse", "pinv", "dls"])
@pytest.mark.parametrize("saturate", [True, False])
def test_fused_tick_equals_the_composed_law(kind, inverse, saturate):
    robot = itech()
    base = dict(**THESIS, orientation_error=kind, inverse=inverse, saturate=saturate,
                dls_epsilon=0.1, dls_lambda_max=0.05)      # DLS damping active at some states
    fast = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**base))
    slow = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**base, fused=False))
    assert fast.fused and not slow.fused
    rng = np.random.default_rng(20)
    joints = sine_joints(Q_ITECH, 0.3, seed=21)
    for k in range(8):
        js = joints(0.13 * k)
        q = js.q + rng.uniform(-0.2, 0.2, 6)
        qd = rng.uniform(-1.0, 1.0, 6)
        ref = task_of(robot, js)
        tf = fast.torques(0.1, q, qd, ref)
        ts = slow.torques(0.1, q, qd, ref)
        np.testing.assert_allclose(tf, ts, rtol=1e-9, atol=1e-9)
        a, b = fast.last, slow.last
        for name in ("tau_command", "position_error", "orientation_error",
                     "commanded_acceleration", "task_acceleration", "task_velocity_error"):
            np.testing.assert_allclose(getattr(a, name), getattr(b, name), rtol=1e-9,
                                       atol=1e-9, err_msg=name)
        np.testing.assert_array_equal(a.saturated, b.saturated)
        if inverse == "dls":
            assert a.extra["damping"] == pytest.approx(b.extra["damping"], abs=1e-12)


def test_fused_path_applies_where_it_can_and_falls_back_cleanly():
    robot = itech()
    assert TaskSpaceInverseDynamics(robot).fused
    assert not TaskSpaceInverseDynamics(chain3(), TaskSpaceIDConfig(inverse="pinv")).fused
    # the null-space posture term is part of the fused tick
    assert TaskSpaceInverseDynamics(chain7(), TaskSpaceIDConfig(nullspace_gain=1.0)).fused
    assert TaskSpaceInverseDynamics(chain7(), TaskSpaceIDConfig(inverse="dls")).fused
    ctrl = TaskSpaceInverseDynamics(robot)
    ref = static_task(robot, Q_ITECH + 0.05)
    tau = ctrl.torques(0.0, Q_ITECH, np.zeros(6), ref)
    assert ctrl.last.extra["fused"]
    tau_list = ctrl.torques(0.0, Q_ITECH.tolist(), [0.0] * 6, ref)   # lists: composed path
    assert not ctrl.last.extra["fused"]
    np.testing.assert_allclose(tau_list, tau, atol=1e-9)
    bad = Q_ITECH.copy()
    bad[2] = np.nan
    with pytest.raises(ValueError, match="q: contains NaN"):
        ctrl.torques(0.0, bad, np.zeros(6), ref)


@pytest.mark.parametrize("inverse", ["pinv", "dls", "auto"])
def test_fused_tick_with_a_posture_term_equals_the_composed_law(inverse):
    """y = J⁺b + (I − J⁺J) z composed, z + J⁺(b − J z) fused: the same to rounding, with the
    DLS damping active at some states."""
    robot = chain7()
    rng = np.random.default_rng(5)
    q_post = rng.uniform(-0.5, 0.5, 7)
    base = dict(inverse=inverse, nullspace_gain=[10.0, 20, 30, 40, 50, 60, 70],
                nullspace_damping=4.0, q_posture=q_post, dls_epsilon=0.5, dls_lambda_max=0.1)
    fast = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**base))
    slow = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**base, fused=False))
    assert fast.fused and not slow.fused
    joints = sine_joints(q_post, 0.3, seed=6)
    for k in range(8):
        js = joints(0.11 * k)
        q = js.q + rng.uniform(-0.3, 0.3, 7)
        qd = rng.uniform(-1.0, 1.0, 7)
        ref = task_of(robot, js)
        tf = fast.torques(0.1, q, qd, ref)
        ts = slow.torques(0.1, q, qd, ref)
        assert fast.last.extra["fused"] and not slow.last.extra["fused"]
        np.testing.assert_allclose(tf, ts, rtol=1e-9, atol=1e-9)
        np.testing.assert_allclose(fast.last.commanded_acceleration,
                                   slow.last.commanded_acceleration, rtol=1e-9, atol=1e-9)
    # the posture term acts: without it the command differs
    plain = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(inverse=inverse))
    assert np.max(np.abs(plain.torques(0.1, q, qd, ref) - tf)) > 1e-3


FIELDS = ("tau", "tau_command", "position_error", "orientation_error",
          "commanded_acceleration", "task_acceleration", "task_velocity_error")


def _fused_vs_composed_error(robot, options, states):
    """Largest |fused − composed| over ``states``, each field relative to max(1, its size)."""
    fast = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**options))
    slow = TaskSpaceInverseDynamics(robot, TaskSpaceIDConfig(**options, fused=False))
    assert fast.fused and not slow.fused
    worst = 0.0
    for q, qd, ref in states:
        fast.torques(0.1, q, qd, ref)
        slow.torques(0.1, q, qd, ref)
        a, b = fast.last, slow.last
        for name in FIELDS:
            x, y = getattr(a, name), getattr(b, name)
            worst = max(worst, float(np.max(np.abs(x - y))) / max(1.0, float(np.max(np.abs(y)))))
        np.testing.assert_array_equal(a.saturated, b.saturated)
    return worst


def _option_sets():
    for kind in ("euler", "quaternion", "axis_angle"):
        for seq in (("ZYZ", "XYZ", "ZYX") if kind == "euler" else ("ZYZ",)):
            for inverse in ("inverse", "pinv", "dls"):
                for rcond in ((1e-10, 0.3) if inverse == "pinv" else (1e-10,)):
                    for saturate in (True, False):
                        yield dict(**THESIS, orientation_error=kind, euler_sequence=seq,
                                   inverse=inverse, pinv_rcond=rcond, saturate=saturate,
                                   dls_epsilon=0.1, dls_lambda_max=0.05)


def test_fused_and_composed_paths_agree_for_every_option():
    """Every option of TaskSpaceIDConfig that the fused tick takes (orientation error, Euler
    sequence, inverse, pinv_rcond including a cut-off that drops singular values, DLS
    damping active at some states, saturation): both paths to 1e-12."""
    robot = itech()
    rng = np.random.default_rng(20)
    joints = sine_joints(Q_ITECH, 0.3, seed=21)
    states = []
    for k in range(6):
        js = joints(0.13 * k)
        states.append((js.q + rng.uniform(-0.2, 0.2, 6), rng.uniform(-1.0, 1.0, 6),
                       task_of(robot, js)))
    report = {}
    for options in _option_sets():
        key = (options["orientation_error"], options["euler_sequence"], options["inverse"],
               options["pinv_rcond"], options["saturate"])
        report[key] = _fused_vs_composed_error(robot, options, states)
    bad = {k: v for k, v in report.items() if not v <= 1e-12}
    assert not bad, bad
