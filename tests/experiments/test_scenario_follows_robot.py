"""A scenario's motion follows its robot: a bundled file whose `robot:` is edited moves its
base-frame motion to the new arm's start pose, as `--robot` does (the file names the arm it was
written for in `trajectory.written_for`); a file that does not is told how."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from armdyn.errors import ScenarioError
from armdyn.experiments.build import build
from armdyn.experiments.scenario import bundled_scenario_path, load_scenario


def _edited(tmp_path: Path, name: str, robot: str, *, drop_anchor: bool = False) -> Path:
    raw = yaml.safe_load(bundled_scenario_path(name).read_text(encoding="utf-8"))
    raw["robot"] = robot
    if drop_anchor:
        del raw["trajectory"]["written_for"]
    p = tmp_path / f"{name}-{robot}.yaml"
    p.write_text(yaml.safe_dump(raw), encoding="utf-8")
    return p


@pytest.mark.parametrize("name", ["circle", "pick-place"])
def test_editing_robot_moves_the_motion_as_the_robot_option_does(name, tmp_path):
    edited = build(load_scenario(_edited(tmp_path, name, "panda")))
    option = build(load_scenario(name, {"robot": "panda"}))
    assert edited.q0_searched and option.q0_searched
    np.testing.assert_array_equal(edited.q0, option.q0)
    t = np.linspace(0.0, option.reference.duration, 50)
    a, b = edited.reference.sample_many(t), option.reference.sample_many(t)
    np.testing.assert_array_equal(a.position, b.position)
    np.testing.assert_array_equal(a.rotation, b.rotation)
    # the motion starts at the new arm's start pose, with the shape it has on ITECH
    T0 = edited.robot.forward_kinematics(edited.q0)
    np.testing.assert_allclose(a.position[0], T0[:3, 3], atol=1e-12)
    home = build(load_scenario(name))
    h = home.reference.sample_many(t)
    np.testing.assert_allclose(a.position - a.position[0], h.position - h.position[0],
                               atol=1e-9)


def test_on_its_own_arm_the_file_runs_as_written():
    s = load_scenario("circle")
    assert s.home is None and s.q0 is not None
    # the same file named back to its own arm: no move, its own q0
    s = load_scenario("circle", {"robot": "itech"})
    assert s.home is None and s.q0 is not None


def test_a_file_without_written_for_says_how_to_move_its_motion(tmp_path):
    path = _edited(tmp_path, "circle", "panda", drop_anchor=True)
    with pytest.raises(ScenarioError) as err:
        build(load_scenario(path))
    msg = str(err.value)
    assert "initial.q: expected 7 numbers for panda, got 6" in msg
    assert "segment circle" in msg and "trajectory.written_for" in msg
    assert "--robot panda" in msg and "frame: start" in msg
    # the start searched for: the search fails on the ITECH coordinates, and says why
    with pytest.raises(ScenarioError) as err:
        build(load_scenario(path, {"initial.q": "search"}))
    assert "no start configuration found" in str(err.value)
    assert "trajectory.written_for" in str(err.value)


def test_written_for_is_checked(tmp_path):
    raw = yaml.safe_load(bundled_scenario_path("circle").read_text(encoding="utf-8"))
    raw["robot"] = "panda"
    raw["trajectory"]["written_for"] = {"robot": "itech", "q": [0.1, 0.2]}
    p = tmp_path / "bad.yaml"
    p.write_text(yaml.safe_dump(raw), encoding="utf-8")
    with pytest.raises(ScenarioError, match=r"trajectory.written_for.q: .* has 2 numbers, but "
                                            r"itech has 6 joints"):
        build(load_scenario(p))
    raw["trajectory"]["written_for"] = {"robot": "itech"}
    p.write_text(yaml.safe_dump(raw), encoding="utf-8")
    with pytest.raises(ScenarioError, match="trajectory.written_for"):
        load_scenario(p)


def test_a_motion_no_start_can_fix_is_named_itself():
    """joint-pd's joint targets are 6 offsets: on a 7-joint arm no start configuration helps,
    and the error is the segment's, not a failed search."""
    with pytest.raises(ScenarioError) as err:
        build(load_scenario("joint-pd", {"robot": "panda"}))
    msg = str(err.value)
    assert "trajectory.segments[1] (swing): to: expected 7 joint positions" in msg
    assert "no start configuration" not in msg and msg.count("joint-pd.yaml") == 1
