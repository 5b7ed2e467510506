"""Hostile simulator input: every bad SimSettings / PlantSpec value gets one clear
ScenarioError naming its field, before anything big is allocated; runs stay repeatable."""

from __future__ import annotations

import dataclasses
import math
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings, strategies as st

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from work_bounds import bounded_work  # noqa: E402

from armdyn.errors import ScenarioError  # noqa: E402
from armdyn.experiments.build import build
from armdyn.experiments.scenario import load_scenario
from armdyn.sim import PlantSpec, SimLog, SimSettings, simulate


@pytest.fixture(scope="module")
def circle():
    return build(load_scenario("circle"))


@pytest.mark.parametrize("kwargs, field", [
    ({"delay_s": 1e306}, "delay_s"),
    ({"jitter_s": 1e306}, "jitter_s"),
    ({"delay_s": 2.0}, "delay_s"),
    ({"control_rate_hz": 1e-310}, "control_rate_hz"),
    ({"control_rate_hz": 1e-320}, "control_rate_hz"),
    ({"physics_rate_hz": 1e-310}, "physics_rate_hz"),
    ({"physics_rate_hz": 1e300, "control_rate_hz": 1e300}, "physics_rate_hz"),
    ({"duration_s": 1e300}, "duration_s"),
    ({"duration_s": 10**400}, "duration_s"),
    ({"encoder_counts_per_motor_turn": 10**400}, "encoder_counts_per_motor_turn"),
    ({"integrator": ["rk4"]}, "integrator"),
])
def test_absurd_settings_are_refused_naming_the_field(kwargs, field):
    args = {"duration_s": 1.0, **kwargs}
    with pytest.raises(ScenarioError, match=f"^{field}: ") as info:
        SimSettings(**args)
    assert "\n" not in str(info.value) and len(str(info.value)) < 300


def test_a_run_whose_log_does_not_fit_in_memory_is_refused_before_allocating(circle):
    s = dataclasses.replace(circle.settings, duration_s=1e5)
    with bounded_work(max_calls=2_000, max_megabytes=5.0):   # nothing of the log allocated
        with pytest.raises(ScenarioError, match=r"^duration_s: .* GiB"):
            simulate(circle.robot, circle.controller, circle.reference, s, circle.plant,
                     q0=circle.q0)


def test_a_long_input_string_is_not_echoed_whole():
    with pytest.raises(ScenarioError) as info:
        SimSettings(duration_s="x" * 240_000)
    assert len(str(info.value)) < 200


def test_from_dict_refuses_what_is_not_a_mapping():
    with pytest.raises(ScenarioError, match="^simulation settings: "):
        SimSettings.from_dict([1, 2])  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match="^plant: "):
        PlantSpec.from_dict("friction")  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match="^payload_com_m: "):
        PlantSpec.from_dict({"payload_com_m": 3.0})
    with pytest.raises(ScenarioError, match=r"^payload_schedule\[0\]: "):
        PlantSpec.from_dict({"payload_kg": 1.0, "payload_schedule": [1.0]})


@pytest.mark.parametrize("backend", ["builtin", "mujoco"])
def test_a_seeded_run_is_repeatable_bit_for_bit(circle, backend):
    if backend == "mujoco":
        pytest.importorskip("mujoco")
    s = dataclasses.replace(circle.settings, duration_s=1.5, position_noise_std=2e-5,
                            velocity_noise_std=1e-3, jitter_s=0.002, delay_s=0.001, seed=11)
    p = dataclasses.replace(circle.plant, payload_kg=0.8, friction="model")
    logs = [simulate(circle.robot, circle.controller, circle.reference, s, p, backend=backend,
                     q0=circle.q0) for _ in range(2)]
    assert logs[0].equals(logs[1])
    other = simulate(circle.robot, circle.controller, circle.reference,
                     dataclasses.replace(s, seed=12), p, backend=backend, q0=circle.q0)
    assert not np.array_equal(other.q_measured, logs[0].q_measured)


# ------------------------------------------------------------------ fuzz
HOSTILE = [0.0, -1.0, -1e300, 1e-310, 5e-324, 1e306, 1e308, 10**400, math.inf, -math.inf,
           math.nan, "x", "1e3", None, [1.0], True, 3 + 0j]
NUMBERS = st.sampled_from(HOSTILE) | st.floats(allow_nan=True, allow_infinity=True)

SETTINGS_FIELDS = {
    "duration_s": st.sampled_from(HOSTILE + [0.05, 0.2]),
    "physics_rate_hz": st.sampled_from(HOSTILE + [1000.0, 500.0]),
    "control_rate_hz": st.sampled_from(HOSTILE + [250.0, 100.0, 1000.0]),
    "integrator": st.sampled_from(["rk4", "semi_implicit", "euler", None, 1]),
    "delay_s": NUMBERS,
    "jitter_s": NUMBERS,
    "encoder_counts_per_motor_turn": st.sampled_from([None, 0, -3, 1, 1024, 10**400, 1.5,
                                                      True, "x"]),
    "position_noise_std": NUMBERS,
    "velocity_noise_std": NUMBERS,
    "velocity_from": st.sampled_from(["true", "difference", "x", None]),
    "saturate": st.sampled_from([True, False, 1, None]),
    "joint_limits": st.sampled_from([True, False, "yes"]),
    "seed": st.sampled_from([0, 1, -1, 10**40, 1.5, None, True]),
    "max_position_error_m": NUMBERS,
    "max_joint_velocity_factor": NUMBERS,
    "max_torque_factor": NUMBERS,
    "max_joint_velocity_abs": NUMBERS,
    "max_torque_abs": NUMBERS,
    "initial_torque": st.sampled_from(["first_command", "zero", "x"]),
}
VECTOR = st.sampled_from([None, (0.1,) * 6, (1e308,) * 6, (math.nan,) * 6, (-1.0,) * 6,
                          (0.1,) * 3, 5.0, "abc", ((1.0,),) * 6])
PLANT_FIELDS = {
    "payload_kg": NUMBERS,
    "payload_com_m": st.sampled_from([(0.0, 0.0, 0.0), (1e308, 0.0, 0.0), (math.nan, 0, 0),
                                      (0.0,), 3.0, "abc"]),
    "payload_schedule": st.sampled_from([None, ((0.0, 0.1),), ((0.1, 0.0),), ((math.inf, 1),),
                                         (1.0,), ((0.0, 0.05), (0.1, 1e300)), "x"]),
    "friction": st.sampled_from(["none", "model", "smooth", "stick_slip", "x", None]),
    "viscous": VECTOR,
    "coulomb": VECTOR,
    "static_friction": VECTOR,
    "friction_smoothing_velocity": NUMBERS,
    "stick_velocity": NUMBERS,
    "mass_scale": NUMBERS,
    "armature": st.sampled_from([True, False, 0]),
}


ALL_FIELDS = [("sim", k) for k in SETTINGS_FIELDS] + [("plant", k) for k in PLANT_FIELDS]


def _fuzz_run(circle, sim, plant, backend):
    """A ValueError (ScenarioError, ModelError, ...) or a valid log, never another exception
    type; the work is bounded by the step count (longer runs are not this test's business).
    Returns what happened."""
    sim.setdefault("duration_s", 0.05)
    home = os.getcwd()
    with tempfile.TemporaryDirectory() as tmp:
        os.chdir(tmp)           # nothing may be written there (e.g. MUJOCO_LOG.TXT)
        try:
            s = SimSettings(**sim)
            p = PlantSpec(**plant)
            if s.n_steps > 2000:
                return "long"       # a valid but long run: not this test's business
            log = simulate(circle.robot, circle.controller, circle.reference, s, p,
                           backend=backend, q0=circle.q0)
        except ValueError:
            return "refused"
        finally:
            os.chdir(home)
            assert os.listdir(tmp) == []
    assert isinstance(log, SimLog)
    assert isinstance(log.stable, bool)
    for name in ("q", "qd", "tau", "position"):
        assert np.isfinite(getattr(log, name)).all()
    return "run"


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          derandomize=True)
@given(data=st.data(), which=st.lists(st.sampled_from(ALL_FIELDS), min_size=1, max_size=3,
                                      unique=True),
       backend=st.sampled_from(["builtin", "mujoco"]))
def test_fuzz_a_few_hostile_fields_in_a_valid_run(circle, data, which, backend):
    """One to three fields set to any value (huge, tiny, inf, NaN, negative, wrong type), the
    others the circle's: one clear ValueError or a valid run."""
    if backend == "mujoco":
        pytest.importorskip("mujoco")
    sim: dict = {"duration_s": 0.2}
    plant: dict = {}
    for part, name in which:
        pool = SETTINGS_FIELDS if part == "sim" else PLANT_FIELDS
        (sim if part == "sim" else plant)[name] = data.draw(pool[name], label=name)
    _fuzz_run(circle, sim, plant, backend)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow],
          derandomize=True)
@given(sim=st.fixed_dictionaries({}, optional=SETTINGS_FIELDS),
       plant=st.fixed_dictionaries({}, optional=PLANT_FIELDS),
       backend=st.sampled_from(["builtin", "mujoco"]))
def test_fuzz_any_fields(circle, sim, plant, backend):
    """Any values of any fields at once: one clear ValueError or a valid run."""
    if backend == "mujoco":
        pytest.importorskip("mujoco")
    _fuzz_run(circle, sim, plant, backend)


def test_a_plant_mujoco_refuses_is_one_line_naming_the_plant(circle, tmp_path, monkeypatch):
    pytest.importorskip("mujoco")
    monkeypatch.chdir(tmp_path)
    s = dataclasses.replace(circle.settings, duration_s=0.05)
    p = dataclasses.replace(circle.plant, mass_scale=1e-300)
    with pytest.raises(ScenarioError, match=r"^plant: .*mass_scale=1e-300") as info:
        simulate(circle.robot, circle.controller, circle.reference, s, p, backend="mujoco",
                 q0=circle.q0)
    assert "\n" not in str(info.value)
    assert list(tmp_path.iterdir()) == []
