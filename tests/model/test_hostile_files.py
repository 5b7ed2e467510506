"""Hostile robot files (issue 10): one clear ModelError naming the file and field, at once and
in bounded memory — never a hang, MemoryError, RecursionError, OverflowError, TypeError or
OSError."""

from __future__ import annotations

import copy
import sys
import os
from pathlib import Path

import pytest
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import armdyn  # noqa: E402
from armdyn.errors import ModelError  # noqa: E402
from armdyn.model.description import load_yaml  # noqa: E402
from armdyn.model.loader import bundled_robot_path  # noqa: E402
from work_bounds import bounded_work  # noqa: E402

ITECH_TEXT = bundled_robot_path("itech").read_text(encoding="utf-8")


def _itech() -> dict:
    return yaml.safe_load(ITECH_TEXT)


def _bounded(call, *, calls: int = 250_000, megabytes: float = 50.0) -> ModelError:
    """Run ``call``, which must raise ModelError, within a bound on its Python-level calls and
    its peak traced memory (work, not seconds: the bound holds on a loaded machine)."""
    with bounded_work(max_calls=calls, max_megabytes=megabytes) as work:
        with pytest.raises(ModelError) as info:
            call()
    if os.environ.get("ARMDYN_PRINT_WORK"):
        print(f"work: {work.calls} calls, peak {work.peak_bytes / 1e6:.1f} MB")
    assert len(str(info.value)) < 1000, "the message is one short line"
    assert "\n" not in str(info.value)
    return info.value


def _write(tmp_path: Path, text: str, name: str = "arm.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text, encoding="utf-8")
    return p


def _bomb(levels: int = 10) -> str:
    lines = ['  b0: &b0 ["lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol", "lol"]']
    for k in range(1, levels):
        lines.append(f"  b{k}: &b{k} [" + ", ".join([f"*b{k - 1}"] * 9) + "]")
    return "\n".join(lines)


@pytest.mark.parametrize("where", ["notes", "source", "joint_notes"])
def test_alias_bomb_is_refused_quickly(tmp_path: Path, where: str) -> None:
    if where == "joint_notes":
        nested = _bomb().replace("\n  ", "\n      ").replace("  b0", "      b0", 1)
        text = ITECH_TEXT.replace("  - name: joint1\n", "  - name: joint1\n    notes:\n"
                                  + nested + "\n", 1)
    else:
        text = ITECH_TEXT + f"{where}:\n" + _bomb() + "\n"
    path = _write(tmp_path, text)
    err = _bounded(lambda: load_yaml(path))
    assert str(path) in str(err) and "expands to more than" in str(err)


@pytest.mark.parametrize("text, words", [
    ("source: " + "[" * 5000 + "\n", ["nested deeper than"]),
    ("joints: " + "{a: " * 5000 + "\n", ["nested deeper than"]),
    ("name: a\nname: b\njoints: []\n", ["duplicate key 'name'"]),
    ("1: x\nfoo: y\n", ["field names must be text", "1"]),
    ("joints:\n  - {a: 1, a: 2, alpha: 0, d: 0, theta: 0}\n", ["duplicate key 'a'"]),
])
def test_bad_yaml_structure(tmp_path: Path, text: str, words: list[str]) -> None:
    path = _write(tmp_path, text)
    err = str(_bounded(lambda: load_yaml(path)))
    assert str(path) in err
    for w in words:
        assert w in err, err


def test_not_utf8_names_the_file(tmp_path: Path) -> None:
    path = tmp_path / "latin1.yaml"
    path.write_bytes(ITECH_TEXT.encode("utf-8").replace(b"name: itech", b"name: caf\xe9"))
    err = str(_bounded(lambda: armdyn.load_robot(path)))
    assert str(path) in err and "0xE9" in err


@pytest.mark.parametrize("name", ["z.yaml", "z.urdf", "z.yml"])
def test_dev_zero_is_not_read(tmp_path: Path, name: str) -> None:
    link = tmp_path / name
    os.symlink("/dev/zero", link)
    err = str(_bounded(lambda: armdyn.load_robot(link)))
    assert "must be a regular file" in err and name in err


def test_fifo_is_not_read(tmp_path: Path) -> None:
    fifo = tmp_path / "pipe.yaml"
    os.mkfifo(fifo)
    assert "must be a regular file" in str(_bounded(lambda: armdyn.load_robot(fifo)))


@pytest.mark.parametrize("value, words", [
    ("10**400", ["joint1", "'a'", "cannot read"]),
    ("+".join(["1"] * 30000), ["joint1", "a", "at most 100 characters"]),
    ("(" * 99 + "1", ["joint1", "a"]),
    ("9**9**9**9", ["joint1", "a"]),
    ("(-8)**0.5", ["joint1", "a"]),
    ("1e308*10", ["joint1", "a"]),
])
def test_angle_strings_that_explode(tmp_path: Path, value: str, words: list[str]) -> None:
    data = _itech()
    data["joints"][0]["a"] = value
    path = _write(tmp_path, yaml.safe_dump(data))
    err = str(_bounded(lambda: load_yaml(path)))
    for w in words:
        assert w.strip("'") in err, err


def _every_joint(key: str, value: object):
    def mutate(data: dict) -> None:
        for j in data["joints"]:
            j[key] = value
    return mutate


def _link(key: str, value: object):
    def mutate(data: dict) -> None:
        data["joints"][1]["link"][key] = value
    return mutate


def _top(key: str, value: object):
    def mutate(data: dict) -> None:
        data[key] = value
    return mutate


ABSURD = {
    "a 1e308": (_every_joint("a", 1e308), ["joint1", "a", "beyond"]),
    "d 1e10": (_every_joint("d", 1e10), ["joint1", "d", "beyond"]),
    "theta 1e300": (_every_joint("theta", 1e300), ["joint1", "theta"]),
    "gravity 1e308": (_top("gravity", [1e308] * 3), ["gravity", "beyond"]),
    "gravity huge": (_top("gravity", [0.0, 0.0, -5e3]), ["gravity"]),
    "mass 1e308": (_link("mass", 1e308), ["joint2", "mass"]),
    "com 1e308": (_link("com", [1e308, 0.0, 0.0]), ["joint2", "com"]),
    "inertia 1e300": (_link("inertia", [1e300, 1e300, 1e300, 0, 0, 0]), ["joint2", "inertia"]),
    "effort 1e300": (lambda d: d["joints"][0]["limits"].update(effort=1e300),
                     ["joint1", "effort"]),
    "position 1e300": (lambda d: d["joints"][0]["limits"].update(position=[-1e300, 1e300]),
                       ["joint1", "position"]),
    "tool 1e308": (_top("tool", {"xyz": [1e308, 0, 0]}), ["tool"]),
    "long name": (_top("name", "r" * 5000), ["name", "5000 characters"]),
    "long joint name": (lambda d: d["joints"][0].update(name="j" * 5000),
                        ["joints[0].name", "5000 characters"]),
    "name not text": (_top("name", {"a": 1}), ["name", "expected a non-empty string"]),
    "control characters": (_top("name", "arm\x07"), ["name", "control characters"]),
    "source not text": (_top("source", [1, 2]), ["source", "text"]),
    "joint not a mapping": (lambda d: d["joints"].__setitem__(0, [1, 2]), ["#1", "mapping"]),
    "joints a mapping": (_top("joints", {"a": 1}), ["joints"]),
    "huge int": (_every_joint("a", 10 ** 400), ["joint1", "a"]),
}


@pytest.mark.parametrize("case", sorted(ABSURD))
def test_absurd_values_are_refused_naming_the_field(tmp_path: Path, case: str) -> None:
    mutate, words = ABSURD[case]
    data = copy.deepcopy(_itech())
    mutate(data)
    try:
        text = yaml.safe_dump(data, allow_unicode=True)
    except yaml.YAMLError:  # pragma: no cover - the dumper refuses nothing here
        raise
    path = _write(tmp_path, text)
    err = str(_bounded(lambda: load_yaml(path)))
    assert str(path) in err
    for w in words:
        assert w in err, f"{case}: {w!r} not in {err!r}"


def test_long_robot_source_is_a_model_error_not_oserror() -> None:
    for source in ("x" * 5000, "x" * 5000 + ".yaml", "x" * 5000 + ".urdf", "a/" * 3000,
                   "nul\x00byte"):
        err = str(_bounded(lambda: armdyn.load_robot(source)))
        assert len(err) < 600
    with pytest.raises(ModelError, match="expected a name or a path"):
        armdyn.load_robot(42)  # type: ignore[arg-type]


def test_api_arguments_of_the_wrong_type_are_model_errors(tmp_path: Path) -> None:
    from test_urdf import FIXTURE

    path = tmp_path / "arm.urdf"
    path.write_text(FIXTURE, encoding="utf-8")
    for kwargs, words in [({"locked": [1, 2]}, "locked: expected a mapping"),
                          ({"tip_link": ["tcp"]}, "tip_link: expected a link name"),
                          ({"base_link": 3, "tip_link": "tcp"}, "base_link: expected"),
                          ({"tip_link": "tcp", "locked": {1: 0.0}}, "locked: expected")]:
        with pytest.raises(ModelError, match=words):
            armdyn.load_robot(path, **kwargs)
    with pytest.raises(ModelError, match="robot: expected a name or a path, got bytes"):
        armdyn.load_robot(b"itech")  # type: ignore[arg-type]


def test_too_many_joints_and_huge_tool_angles(tmp_path: Path) -> None:
    data = _itech()
    data["joints"] = [dict(j, name=f"j{k}") for k, j in enumerate(data["joints"] * 200)]
    assert "1200 joints; at most 1000" in str(_bounded(lambda: load_yaml(
        _write(tmp_path, yaml.safe_dump(data))), calls=12_000_000, megabytes=200.0))
    data = _itech()
    data["tool"] = {"xyz": [0, 0, 0], "rpy": [1e308, 0, 0]}
    assert "tool.rpy[0]" in str(_bounded(lambda: load_yaml(_write(tmp_path,
                                                                    yaml.safe_dump(data)))))
