"""The wrist F/T sensor: armdyn's transmitted wrench against MuJoCo's own force and torque
sensors on the end-effector site (an independent computation: MuJoCo's RNE of the body
subtree), and the sensor in the loop (samples = mean of the true wrench over a period, noise
statistics, both backends, the external wrench taken out)."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import armdyn
from armdyn.dynamics.regressor import end_frame_parameters
from armdyn.model.mjcf import to_mjcf
from armdyn.sim import PlantSpec, SimSettings, simulate
from armdyn.sim.ft_sensor import FTSensorSettings, transmitted_wrench
from armdyn.sim.wrench import ExternalWrench
from armdyn.control import ComputedTorque, ComputedTorqueConfig
from armdyn.errors import ScenarioError
from armdyn.trajectory.joint import JointSegment

Q0 = np.array([-2.382643, 0.178019, -0.252621, -1.871798, 0.218550, -1.957085])


def _mujoco_with_sensors(model, mass, com):
    root = ET.fromstring(to_mjcf(model, payload_mass=mass, payload_com=com, geometry=False))
    sens = ET.SubElement(root, "sensor")
    ET.SubElement(sens, "force", site="end_effector")
    ET.SubElement(sens, "torque", site="end_effector")
    return mujoco.MjModel.from_xml_string(ET.tostring(root, encoding="unicode"))


@pytest.mark.parametrize("name,mass", [("itech", 1.5), ("itech", 0.0), ("panda", 2.0)])
def test_transmitted_wrench_matches_mujoco_sensor(name: str, mass: float) -> None:
    robot = armdyn.load_robot(name)
    com = np.array([0.02, -0.01, 0.05])
    m = _mujoco_with_sensors(robot.model, mass, com)
    d = mujoco.MjData(m)
    loaded = robot.with_model(robot.model.with_payload(mass, com)) if mass else robot
    pi = end_frame_parameters(loaded.model)
    rng = np.random.default_rng(0)
    n = robot.dof
    for _ in range(5):
        q, qd, tau = rng.uniform(-1, 1, n), rng.uniform(-1.5, 1.5, n), rng.uniform(-5, 5, n)
        d.qpos[:], d.qvel[:], d.ctrl[:] = q, qd, tau
        mujoco.mj_forward(m, d)
        w = transmitted_wrench(loaded, pi, q[None], qd[None], d.qacc.copy()[None])[0]
        scale = max(1.0, np.abs(d.sensordata).max())
        assert np.abs(w - d.sensordata).max() <= 1e-8 * scale


def _run(backend: str, ft: FTSensorSettings, wrench: ExternalWrench | None = None,
         payload: float = 1.0, seed: int = 0):
    robot = armdyn.load_robot("itech")
    # the controller knows the payload: the arm comes to rest at the reference's end
    ctrl = ComputedTorque(robot, ComputedTorqueConfig(kp=400.0, kd=40.0),
                          model=robot.model.with_payload(payload) if payload else None)
    ref = JointSegment(Q0, Q0 + 0.2, "quintic", 0.3)
    return robot, simulate(robot, ctrl, ref, SimSettings(duration_s=1.5, ft_sensor=ft, seed=seed),
                           PlantSpec(friction="none", payload_kg=payload, external_wrench=wrench),
                           backend=backend, q0=Q0)


def test_samples_are_period_means_and_backends_agree() -> None:
    ft = FTSensorSettings(rate_hz=250.0)
    _, a = _run("builtin", ft)
    _, b = _run("mujoco", ft)
    assert a.sensed_wrench.shape == (a.t.size, 6) and a.ft_wrench.shape[1] == 6
    np.testing.assert_allclose(a.ft_times, np.arange(1, a.ft_times.size + 1) * 0.004)
    for k in (0, 10, 100):
        i = int(round(a.ft_times[k] * 1000))
        np.testing.assert_allclose(a.ft_wrench[k], a.sensed_wrench[i - 4:i].mean(axis=0),
                                   rtol=0, atol=1e-12)
    # the same run on MuJoCo: the same wrench to the backends' agreement
    assert np.abs(a.ft_wrench - b.ft_wrench).max() <= 1e-6 * np.abs(a.ft_wrench).max()
    # at rest under gravity (PD on a constant reference, after it settles) the sensor reads
    # the weight of the last link and the payload: |f| = (m6 + 1 kg) g
    robot = armdyn.load_robot("itech")
    weight = (robot.model.mass[-1] + 1.0) * 9.81
    assert np.linalg.norm(a.ft_wrench[-1, :3]) == pytest.approx(weight, rel=2e-3)


def test_noise_statistics_and_seed() -> None:
    clean = _run("builtin", FTSensorSettings(rate_hz=500.0))[1]
    noisy = _run("builtin", FTSensorSettings(rate_hz=500.0, force_noise_std=0.5,
                                             torque_noise_std=0.02))[1]
    again = _run("builtin", FTSensorSettings(rate_hz=500.0, force_noise_std=0.5,
                                             torque_noise_std=0.02))[1]
    np.testing.assert_array_equal(noisy.ft_wrench, again.ft_wrench)
    # the noise does not touch the motion
    np.testing.assert_array_equal(noisy.q, clean.q)
    e = noisy.ft_wrench - clean.ft_wrench
    assert e[:, :3].std() == pytest.approx(0.5, rel=0.1)
    assert e[:, 3:].std() == pytest.approx(0.02, rel=0.1)
    assert abs(e[:, :3].mean()) < 0.1


def test_external_wrench_is_seen_by_the_sensor() -> None:
    push = ExternalWrench(kind="push", force_n=(0.0, 8.0, 0.0), start_s=0.0)
    robot, log = _run("builtin", FTSensorSettings(), wrench=push, payload=0.0)
    _, free = _run("builtin", FTSensorSettings(), payload=0.0)
    # at the end both are at rest: in the base frame the force readings differ by the push
    # (the arm holds against it: the sensed force is the weight minus the push)
    d = log.rotation[-1] @ log.ft_wrench[-1, :3] - free.rotation[-1] @ free.ft_wrench[-1, :3]
    np.testing.assert_allclose(d, -np.array([0.0, 8.0, 0.0]), atol=0.05)
    assert np.abs(log.external_wrench[-1] - [0, 8, 0, 0, 0, 0]).max() == 0.0


def test_bad_settings() -> None:
    with pytest.raises(ScenarioError, match="force_noise_std"):
        FTSensorSettings(force_noise_std=-1.0)
    with pytest.raises(ScenarioError, match="rate_hz"):
        SimSettings(duration_s=1.0, ft_sensor={"rate_hz": 300.0}).ft_sensor.period_steps(1000, 250)
    with pytest.raises(ScenarioError, match="unknown"):
        FTSensorSettings.from_dict({"rate": 1})
