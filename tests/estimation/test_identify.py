"""``armdyn identify``: the base-parameter count against the rank of Pinocchio's stacked
regressors (with one armature column per joint), and the identified base parameters against the
model's own (noise-free: to the midpoint rule's O(Δt²); noisy: the validation torques within the
noise level)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from peers import to_pinocchio  # noqa: E402
from stderr_lines import stderr_lines  # noqa: E402

import armdyn
from armdyn.estimation.identify import FourierTrajectory, identify

SRC = str(Path(__file__).resolve().parents[2] / "src")


@pytest.fixture(scope="module")
def itech_result():
    return identify(armdyn.load_robot("itech"), duration_s=4.0, harmonics=4)


def test_rank_matches_pinocchio(itech_result) -> None:
    robot = armdyn.load_robot("itech")
    pm, _ = to_pinocchio(robot.model)
    pd = pm.createData()
    rng = np.random.default_rng(9)
    rows = []
    for _ in range(200):
        q, qd, qdd = rng.uniform(-3, 3, 6), rng.uniform(-2, 2, 6), rng.uniform(-5, 5, 6)
        Y = pin.computeJointTorqueRegressor(pm, pd, q, qd, qdd)
        rows.append(np.hstack((Y, np.diag(qdd))))
    assert np.linalg.matrix_rank(np.vstack(rows), tol=1e-8 * 1e3) == itech_result.rank


def test_noise_free_identification(itech_result) -> None:
    s = itech_result.summary()
    assert s["max_relative_error"] < 3e-3
    assert s["validation_residual_rms_nm"] < 1e-4 * s["validation_torque_rms_nm"]
    assert s["condition_number"] < 200


def test_noisy_torques() -> None:
    res = identify(armdyn.load_robot("itech"), duration_s=4.0, harmonics=4, torque_noise_std=0.1)
    s = res.summary()
    # the model predicts the validation torques to well inside the noise level
    assert s["validation_residual_rms_nm"] < 0.05
    assert s["median_relative_error"] < 1.0


def test_fourier_trajectory_derivatives() -> None:
    robot = armdyn.load_robot("panda")
    q0 = 0.5 * (robot.model.lower + robot.model.upper)
    tr = FourierTrajectory.random(robot, q0, np.random.default_rng(0))
    t = np.linspace(0.1, 3.9, 50)
    h = 1e-5
    q, qd, qdd = tr.evaluate(t)
    qp, qdp, _ = tr.evaluate(t + h)
    qm, qdm, _ = tr.evaluate(t - h)
    np.testing.assert_allclose(qd, (qp - qm) / (2 * h), atol=1e-6)
    np.testing.assert_allclose(qdd, (qdp - qdm) / (2 * h), atol=1e-5)
    np.testing.assert_allclose(tr.evaluate(np.array([0.0]))[0][0], q0, atol=1e-12)
    assert np.all(q >= robot.model.lower) and np.all(q <= robot.model.upper)


def test_cli_json_and_bad_option() -> None:
    env = dict(os.environ, PYTHONPATH=SRC + os.pathsep + os.environ.get("PYTHONPATH", ""))
    p = subprocess.run([sys.executable, "-m", "armdyn", "identify", "itech", "--duration", "2",
                        "--harmonics", "3", "--json"], capture_output=True, text=True, env=env,
                       timeout=600)
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    assert d["robot"] == "itech" and d["base_parameters"] == len(d["parameters"])
    p = subprocess.run([sys.executable, "-m", "armdyn", "identify", "--period", "0"],
                       capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 2 and len(stderr_lines(p.stderr)) == 1 and "--period" in p.stderr
