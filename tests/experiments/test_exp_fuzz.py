"""Fuzzing scenario files: mutations of the bundled ones and random YAML, through
`load_scenario` + `build` (and the CLI): a ValueError subclass or a valid scenario, never
another exception type; the CLI exits 0 or 2 with one line on stderr, never a traceback.

The time bound is a hang guard, not a speed measurement: every example must finish within
``deadline`` (hypothesis reports one that does not)."""

from __future__ import annotations

import copy
import io
from datetime import timedelta
from pathlib import Path

import pytest
import yaml

hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from armdyn.cli import main  # noqa: E402
from armdyn.experiments.build import build  # noqa: E402
from armdyn.experiments.scenario import bundled_scenario_path, load_scenario, parse_scenario  # noqa: E402

BUNDLED = {name: yaml.safe_load(bundled_scenario_path(name).read_text())
           for name in ("circle", "pick-place", "joint-pd")}

# values a hostile or careless file may hold anywhere
scalars = st.one_of(
    st.none(), st.booleans(), st.integers(min_value=-2**70, max_value=2**70),
    st.floats(allow_nan=True, allow_infinity=True),
    st.sampled_from([0, -1, 1e-320, 1e-300, 1e300, 1e306, "pi/2", "-pi", "10**400", "1+1",
                     "nan", "inf", "", " ", "../../x", "/etc/passwd", "a" * 300, "ZYZ", "zyz",
                     "quintic", "trapezoidal", "start", "next", "euler", "pinv", "builtin",
                     "task_space_id", "joint_pd_gravity", "computed_torque"]),
    st.text(max_size=20),
)
values = st.recursive(scalars, lambda inner: st.one_of(
    st.lists(inner, max_size=7), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12)


def _paths(node, prefix=()):
    """Every (path, container) in a parsed YAML tree."""
    yield prefix
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, prefix + (i,))


def _set(tree, path, value):
    node = tree
    for p in path[:-1]:
        node = node[p]
    node[path[-1]] = value


def _delete(tree, path):
    node = tree
    for p in path[:-1]:
        node = node[p]
    del node[path[-1]]


@st.composite
def mutated(draw):
    name = draw(st.sampled_from(sorted(BUNDLED)))
    tree = copy.deepcopy(BUNDLED[name])
    for _ in range(draw(st.integers(1, 3))):
        paths = [p for p in _paths(tree) if p]
        path = draw(st.sampled_from(paths))
        action = draw(st.sampled_from(["set", "set", "delete"]))
        try:
            if action == "set":
                _set(tree, path, draw(values))
            else:
                _delete(tree, path)
        except (KeyError, IndexError, TypeError):
            pass
    return tree


def _check(raw) -> None:
    """A ValueError (subclass) or a scenario that builds; nothing else."""
    try:
        s = parse_scenario(raw, source="<fuzz>")
        if s.q0 is None:            # a start search on every example would be slow; give one
            return
        build(s)
    except ValueError as exc:
        msg = str(exc)
        assert "\n" not in msg and len(msg) < 2000, msg[:300]


FUZZ = settings(max_examples=150, deadline=timedelta(seconds=20),
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


@FUZZ
@given(mutated())
def test_mutated_bundled_scenarios(raw):
    _check(raw)


@FUZZ
@given(values)
def test_random_documents(raw):
    _check(raw)
    _check({"trajectory": raw})
    _check({"trajectory": {"segments": raw if isinstance(raw, list) else [raw]}})


@settings(max_examples=60, deadline=timedelta(seconds=20),
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.text(max_size=300))
def test_random_yaml_text(tmp_path_factory, text):
    p = Path(tmp_path_factory.mktemp("fuzz")) / "s.yaml"
    p.write_text(text, encoding="utf-8")
    try:
        s = load_scenario(p)
        if s.q0 is not None:
            build(s)
    except ValueError as exc:
        assert "\n" not in str(exc)


@settings(max_examples=40, deadline=timedelta(seconds=30),
          suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture])
@given(st.lists(st.sampled_from(["--rate", "--kp", "--kd", "--payload", "--delay", "--jitter",
                                 "--duration", "--seed", "--backend", "--set", "--out", "--robot",
                                 "--tip-link"]), min_size=1, max_size=3),
       st.lists(st.one_of(st.sampled_from(["-1", "0", "1e-320", "1e306", "nan", "abc", "",
                                          "rates.control_hz=1e-310", "x=1", "seed=-1",
                                          "controller.kp=[1,2]", "name=../x"]),
                          st.text(max_size=12)), min_size=3, max_size=3))
def test_cli_options_exit_0_or_2_with_one_line(tmp_path_factory, options, texts):
    argv = ["run", "circle"]
    for opt, val in zip(options, texts):
        argv += [opt, val]
    argv += ["--no-save", "--duration", "0.05"] if "--duration" not in options else ["--no-save"]
    out, err = io.StringIO(), io.StringIO()
    code = main(argv, stdout=out, stderr=err)
    assert code in (0, 2), (argv, err.getvalue())
    if code == 2:
        assert out.getvalue() == "" and err.getvalue().count("\n") == 1, (argv, err.getvalue())
        assert "Traceback" not in err.getvalue()
