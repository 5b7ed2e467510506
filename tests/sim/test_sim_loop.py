"""The control loop: zero-order hold, delay, jitter, sensors, saturation, limits, divergence."""

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import settings as hsettings
from hypothesis import strategies as st
from _sim_helpers import (Q0, ComputedTorqueJoint, ConstantTorque, HoldJoint, HoldPose,
                          Recorder, SineJoint, ZeroTorque)

from armdyn.errors import ScenarioError
from armdyn.sim import PlantSpec, SimLog, SimSettings, simulate
from armdyn.sim.sensors import encoder_resolution

NO_LIMITS = dict(max_position_error_m=10.0, max_joint_velocity_factor=100.0)


def _tick_of(log, scale=1e-3):
    """Index of the tick whose Recorder command is applied at each step."""
    return np.rint(log.tau[:, 0] / scale).astype(int) - 1


# ----------------------------------------------------------------------- timing
def test_zero_order_hold_and_controller_sees_tick_state(itech_no_gravity):
    rec = Recorder(6)
    s = SimSettings(duration_s=0.1, **NO_LIMITS)
    log = simulate(itech_no_gravity, rec, SineJoint(Q0, [0.1] * 6, 3.0), s)
    assert log.stable
    N = 100
    assert log.t.size == N + 1 and log.t[-1] == pytest.approx(0.1)
    np.testing.assert_array_equal(log.control_times, np.arange(25) * 0.004)
    # torque of tick k acts on steps 4k .. 4k+3 (and is held at the end)
    np.testing.assert_array_equal(_tick_of(log)[:N], np.arange(N) // 4)
    # the controller got the true state at its tick (no sensor effects) and the reference then
    for k in range(25):
        np.testing.assert_array_equal(rec.q[k], log.q[4 * k])
        np.testing.assert_array_equal(rec.qd[k], log.qd[4 * k])
        assert rec.refs[k].t == pytest.approx(4 * k * 1e-3)
    np.testing.assert_array_equal(log.q_measured, np.array(rec.q))
    # the log's reference is sampled at every physics step
    np.testing.assert_allclose(log.q_ref[7], SineJoint(Q0, [0.1] * 6, 3.0).sample(0.007).q)


@pytest.mark.parametrize("delay,steps", [(0.004, 4), (0.006, 6), (0.0101, 10)])
def test_delay_shifts_the_command_by_whole_physics_steps(itech_no_gravity, delay, steps):
    s = SimSettings(duration_s=0.1, delay_s=delay, **NO_LIMITS)
    log = simulate(itech_no_gravity, Recorder(6), HoldJoint(Q0), s)
    idx = _tick_of(log)[:100]
    i = np.arange(100)
    expect = np.where(i >= steps, (i - steps) // 4, 0)   # first command held before arrival
    np.testing.assert_array_equal(idx, expect)
    np.testing.assert_allclose(log.tick_latency, steps * 1e-3)


def test_zero_initial_torque_before_the_first_command(itech_no_gravity):
    s = SimSettings(duration_s=0.05, delay_s=0.004, initial_torque="zero", **NO_LIMITS)
    log = simulate(itech_no_gravity, Recorder(6), HoldJoint(Q0), s)
    np.testing.assert_array_equal(log.tau[:4], 0.0)
    assert log.tau[4, 0] == pytest.approx(1e-3)


def test_delay_changes_the_closed_loop(itech):
    c = ComputedTorqueJoint(itech, 400.0, 40.0)
    ref = SineJoint(Q0, [0.2] * 6, 4.0)
    base = simulate(itech, c, ref, SimSettings(duration_s=1.0))
    late = simulate(itech, c, ref, SimSettings(duration_s=1.0, delay_s=0.004))
    assert base.stable and late.stable
    # steady tracking (after the start transient): the latency costs accuracy
    assert late.position_error[500:].mean() > 1.5 * base.position_error[500:].mean()


def test_jitter_latencies_and_newest_command_wins(itech_no_gravity):
    s = SimSettings(duration_s=0.5, delay_s=0.002, jitter_s=0.004, seed=3, **NO_LIMITS)
    log = simulate(itech_no_gravity, Recorder(6), HoldJoint(Q0), s)
    lat_steps = np.rint(log.tick_latency / 1e-3)
    np.testing.assert_allclose(log.tick_latency, lat_steps * 1e-3)
    assert lat_steps.min() >= 2 and np.unique(lat_steps).size > 3
    idx = _tick_of(log)
    assert np.all(np.diff(idx) >= 0)          # an overtaken (older) command never comes back
    # at every step the applied command is the newest one that has arrived
    arrive = np.arange(log.control_times.size) * 4 + lat_steps.astype(int)
    for i in range(4, 400):
        newest = np.flatnonzero(arrive <= i)
        assert idx[i] == (newest.max() if newest.size else 0)


def test_control_rate_sets_the_tick_spacing(itech_no_gravity):
    s = SimSettings(duration_s=0.2, control_rate_hz=50.0, **NO_LIMITS)
    log = simulate(itech_no_gravity, Recorder(6), HoldJoint(Q0), s)
    np.testing.assert_allclose(np.diff(log.control_times), 0.02)
    np.testing.assert_array_equal(_tick_of(log)[:200], np.arange(200) // 20)


# ----------------------------------------------------------------------- sensors
def test_encoder_quantisation(itech):
    rec = Recorder(6, scale=0.0)
    s = SimSettings(duration_s=0.2, encoder_counts_per_motor_turn=1024, **NO_LIMITS)
    log = simulate(itech, rec, HoldJoint(Q0), s)
    res = encoder_resolution(itech.model, 1024)
    np.testing.assert_allclose(res, 2 * math.pi / (1024 * 140))
    qm = np.array(rec.q)
    counts = qm / res
    np.testing.assert_allclose(counts, np.rint(counts), atol=1e-6)
    err = log.q[::4][: len(qm)] - qm
    assert np.all(err >= -1e-15) and np.all(err < res)
    assert np.abs(err).max() > 0.1 * res.min()          # really quantised


def test_velocity_from_difference(itech):
    rec = Recorder(6, scale=0.0)
    s = SimSettings(duration_s=0.2, velocity_from="difference", **NO_LIMITS)
    simulate(itech, rec, HoldJoint(Q0), s)
    q, qd = np.array(rec.q), np.array(rec.qd)
    np.testing.assert_allclose(qd[1:], np.diff(q, axis=0) / 0.004, rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(qd[0], 0.0)  # first tick: the true (rest) velocity


def test_measurement_noise_statistics(itech):
    rec = Recorder(6, scale=0.0)
    s = SimSettings(duration_s=2.0, position_noise_std=1e-3, velocity_noise_std=1e-2,
                    **NO_LIMITS)
    log = simulate(itech, rec, HoldJoint(Q0), s)
    dq = np.array(rec.q) - log.q[::4][: len(rec.q)]
    dqd = np.array(rec.qd) - log.qd[::4][: len(rec.qd)]
    assert np.std(dq) == pytest.approx(1e-3, rel=0.1)
    assert np.std(dqd) == pytest.approx(1e-2, rel=0.1)
    assert abs(np.mean(dq)) < 2e-4


def test_same_seed_same_run_bit_for_bit(itech):
    c = ComputedTorqueJoint(itech, 400.0, 40.0)
    ref = SineJoint(Q0, [0.2] * 6, 4.0)
    s = SimSettings(duration_s=0.5, jitter_s=0.002, position_noise_std=1e-4,
                    velocity_noise_std=1e-3, encoder_counts_per_motor_turn=1024, seed=7)
    a = simulate(itech, c, ref, s)
    b = simulate(itech, c, ref, s)
    assert a.equals(b)
    other = simulate(itech, c, ref, SimSettings(**{**s.to_dict(), "seed": 8}))
    assert not np.array_equal(a.q, other.q)


# ----------------------------------------------------------------------- actuators
def test_saturation_at_effort_limits(itech):
    cmd = np.array([100.0, -100.0, 50.0, -50.0, 0.0, 0.0])
    s = SimSettings(duration_s=0.01, **NO_LIMITS)
    log = simulate(itech, ConstantTorque(cmd), HoldJoint(Q0), s)
    assert log.stable and log.t.size == 11
    lim = itech.model.effort_limit
    np.testing.assert_array_equal(log.tau, np.broadcast_to(np.clip(cmd, -lim, lim), log.tau.shape))
    np.testing.assert_array_equal(log.tau_command, np.broadcast_to(cmd, log.tau.shape))
    free = simulate(itech, ConstantTorque(cmd), HoldJoint(Q0),
                    SimSettings(duration_s=0.01, saturate=False, **NO_LIMITS))
    np.testing.assert_array_equal(free.tau[0], cmd)
    assert not np.allclose(free.q[-1], log.q[-1])


def test_joint_limits_stop_the_joint(itech_no_gravity):
    q0 = Q0.copy()
    q0[1] = 1.9
    qd0 = np.zeros(6)
    qd0[1] = 2.0
    up = itech_no_gravity.model.upper[1]
    s = SimSettings(duration_s=0.5, **NO_LIMITS)
    log = simulate(itech_no_gravity, ZeroTorque(6), HoldJoint(q0), s, PlantSpec(), q0=q0, qd0=qd0)
    assert log.q[:, 1].max() == up
    hit = int(np.argmax(log.q[:, 1] == up))
    assert log.qd[hit, 1] <= 0.0
    free = simulate(itech_no_gravity, ZeroTorque(6), HoldJoint(q0),
                    SimSettings(duration_s=0.5, joint_limits=False, **NO_LIMITS), q0=q0, qd0=qd0)
    assert free.q[:, 1].max() > up + 0.05


def test_start_outside_limits_is_refused(itech):
    q0 = Q0.copy()
    q0[2] = 3.0
    with pytest.raises(ScenarioError, match="joint3"):
        simulate(itech, ZeroTorque(6), HoldJoint(q0), SimSettings(duration_s=0.1), q0=q0)


# ----------------------------------------------------------------------- divergence
def _assert_clean(log, duration):
    assert not log.stable and log.reason
    assert log.t[-1] < duration
    for name in ("q", "qd", "tau", "tau_command", "position", "linear_velocity",
                 "linear_acceleration", "position_ref"):
        assert np.isfinite(getattr(log, name)).all(), name
    assert log.t.size == log.q.shape[0] == log.position.shape[0]


def test_high_gain_at_low_rate_is_unstable(itech):
    c = ComputedTorqueJoint(itech, 2.0e4, 300.0)
    s = SimSettings(duration_s=3.0, control_rate_hz=50.0)
    log = simulate(itech, c, SineJoint(Q0, [0.2] * 6, 2.0), s)
    _assert_clean(log, 3.0)
    ok = simulate(itech, ComputedTorqueJoint(itech, 100.0, 20.0), SineJoint(Q0, [0.2] * 6, 2.0), s)
    assert ok.stable, ok.reason


class _NaNAfter(ZeroTorque):
    def torques(self, t, q, qd, reference):
        return np.full(6, np.nan) if t >= 0.1 else np.zeros(6)


class _Raises(ZeroTorque):
    def torques(self, t, q, qd, reference):
        if t >= 0.05:
            raise np.linalg.LinAlgError("singular matrix")
        return np.zeros(6)


def test_non_finite_command_stops_the_run(itech):
    log = simulate(itech, _NaNAfter(6), HoldJoint(Q0), SimSettings(duration_s=1.0, **NO_LIMITS))
    _assert_clean(log, 1.0)
    assert "non-finite torque" in log.reason
    assert log.t[-1] == pytest.approx(0.1)


def test_controller_failure_is_reported(itech):
    log = simulate(itech, _Raises(6), HoldJoint(Q0), SimSettings(duration_s=1.0, **NO_LIMITS))
    _assert_clean(log, 1.0)
    assert "LinAlgError" in log.reason


def test_torque_bound(itech):
    log = simulate(itech, ConstantTorque([2000.0] + [0.0] * 5), HoldJoint(Q0),
                   SimSettings(duration_s=1.0))
    assert not log.stable and "torque" in log.reason
    assert log.t.size == 1


def test_position_error_bound_at_physics_rate(itech):
    s = SimSettings(duration_s=2.0, max_position_error_m=0.01)
    log = simulate(itech, ZeroTorque(6), HoldJoint(Q0), s)   # the arm falls under gravity
    _assert_clean(log, 2.0)
    assert log.reason.startswith("position error")
    e = log.position_error
    assert e[-1] > 0.01 and np.all(e[:-1] <= 0.01)


def test_velocity_bound(itech_no_gravity):
    qd0 = np.zeros(6)
    qd0[5] = 8.0
    s = SimSettings(duration_s=1.0, max_position_error_m=10.0, max_joint_velocity_factor=2.0)
    log = simulate(itech_no_gravity, ConstantTorque([0, 0, 0, 0, 0, 5.0]), HoldJoint(Q0), s,
                   q0=Q0, qd0=qd0)
    assert not log.stable and "qd6" in log.reason
    assert np.abs(log.qd[:, 5]).max() <= 2.0 * itech_no_gravity.model.velocity_limit[5]


# ----------------------------------------------------------------------- misc
def test_task_reference_needs_q0(itech):
    with pytest.raises(ScenarioError, match="q0"):
        simulate(itech, ZeroTorque(6), HoldPose(itech.forward_kinematics(Q0)),
                 SimSettings(duration_s=0.1))


def test_task_reference_log(itech):
    T0 = itech.forward_kinematics(Q0)
    log = simulate(itech, ZeroTorque(6), HoldPose(T0), SimSettings(duration_s=0.05), q0=Q0)
    np.testing.assert_allclose(log.position_ref, np.broadcast_to(T0[:3, 3], (51, 3)))
    np.testing.assert_allclose(log.position[0], T0[:3, 3])
    np.testing.assert_allclose(log.rotation[0], T0[:3, :3])
    assert log.q_ref.shape == (0, 6)
    # logged acceleration is J q̈ + J̇ q̇ of the actual motion (compare with differences)
    a_fd = np.gradient(log.linear_velocity, 1e-3, axis=0)
    np.testing.assert_allclose(log.linear_acceleration[5:-5], a_fd[5:-5], atol=2e-3)


def test_progress_is_reported(itech):
    seen = []
    simulate(itech, ZeroTorque(6), HoldJoint(Q0), SimSettings(duration_s=1.0, **NO_LIMITS),
             progress=seen.append)
    assert seen[-1] == 1.0
    assert np.all(np.diff(seen) >= 0) and np.diff([0.0, *seen]).max() <= 0.05 + 1e-12


def test_log_save_load_round_trip(itech, tmp_path):
    s = SimSettings(duration_s=0.2, jitter_s=0.001, encoder_counts_per_motor_turn=1024)
    p = PlantSpec(payload_kg=1.0, payload_schedule=((0.05, 0.1),), friction="none")
    log = simulate(itech, ComputedTorqueJoint(itech, 100.0, 20.0), HoldJoint(Q0), s, p)
    log.save(tmp_path / "run.npz")
    back = SimLog.load(tmp_path / "run.npz")
    assert back.equals(log)
    assert back.settings == s and back.plant == p and back.info == log.info
    log.save_csv(tmp_path / "run.csv")
    lines = (tmp_path / "run.csv").read_text().splitlines()
    assert len(lines) == log.t.size + 1
    assert lines[0].startswith("t_s,q1_rad")
    with pytest.raises(ValueError, match="SimLog"):
        np.savez(tmp_path / "other.npz", x=np.zeros(3))
        SimLog.load(tmp_path / "other.npz")


# ----------------------------------------------------------------------- property


@hsettings(max_examples=25, deadline=None)
@given(rate=st.sampled_from([1000.0, 500.0, 250.0, 100.0, 50.0]),
       delay_steps=st.integers(0, 30), jitter=st.sampled_from([0.0, 0.003]),
       seed=st.integers(0, 2**16))
def test_applied_command_is_the_newest_arrived(itech_no_gravity, rate, delay_steps, jitter, seed):
    s = SimSettings(duration_s=0.12, control_rate_hz=rate, delay_s=delay_steps * 1e-3,
                    jitter_s=jitter, seed=seed, **NO_LIMITS)
    log = simulate(itech_no_gravity, Recorder(6), HoldJoint(Q0), s)
    m = s.steps_per_tick
    arrive = np.arange(log.control_times.size) * m + np.rint(log.tick_latency / 1e-3).astype(int)
    idx = _tick_of(log)
    for i in range(log.t.size - 1):
        newest = np.flatnonzero(arrive <= i)
        assert idx[i] == (newest.max() if newest.size else 0)


class _SineMany(SineJoint):
    """The same reference with a vectorised sampler."""

    def sample_many(self, times):
        from armdyn.trajectory.sampling import JointSamples

        t = np.asarray(times)[:, None]
        w = self.omega
        return JointSamples(t=t[:, 0], q=self.q0 + self.amp * np.sin(w * t),
                            qd=self.amp * w * np.cos(w * t),
                            qdd=-self.amp * w * w * np.sin(w * t))


def test_vectorised_reference_sampling_gives_the_same_log(itech):
    c = ComputedTorqueJoint(itech, 400.0, 40.0)
    s = SimSettings(duration_s=0.3)
    a = simulate(itech, c, SineJoint(Q0, [0.2] * 6, 3.0), s)
    b = simulate(itech, c, _SineMany(Q0, [0.2] * 6, 3.0), s)
    np.testing.assert_array_equal(a.q, b.q)
    np.testing.assert_allclose(b.position_ref, a.position_ref, atol=1e-14)
    np.testing.assert_allclose(b.q_ref, a.q_ref, atol=1e-14)


def test_controller_error_after_the_first_tick_is_an_unstable_result():
    """A ControlError raised mid-run (e.g. an Euler singularity reached by the measured state)
    ends the run as unstable; the same error on the first tick is a configuration error."""
    import armdyn
    from armdyn.errors import ControlError
    from armdyn.trajectory.base import JointSample

    robot = armdyn.load_robot("itech")
    n = robot.dof

    class FailsAt:
        dof = n
        last = None

        def __init__(self, k_fail: int) -> None:
            self.k_fail = k_fail
            self.calls = 0

        def reset(self) -> None:
            self.calls = 0

        def torques(self, t, q, qd, reference):
            self.calls += 1
            if self.calls > self.k_fail:
                raise ControlError("T(φ) is singular")
            return robot.gravity_torques(q)

    class Rest:
        duration = 1.0

        def sample(self, t):
            z = np.zeros(n)
            return JointSample(t, z.copy(), z.copy(), z.copy())

    log = simulate(robot, FailsAt(10), Rest(), SimSettings(duration_s=0.5))
    assert not log.stable
    assert "ControlError" in log.reason
    assert log.t[-1] < 0.5
    with pytest.raises(ControlError):
        simulate(robot, FailsAt(0), Rest(), SimSettings(duration_s=0.5))
