"""No test bounds CPU or wall seconds (such a bound fails on a loaded machine): tests bound work
instead (tests/work_bounds.py). Polling loops may wait on ``time.monotonic()`` for a condition;
clocks that measure speed are not called from tests."""

from __future__ import annotations

import ast
from pathlib import Path

TESTS = Path(__file__).resolve().parent
SPEED_CLOCKS = {"process_time", "perf_counter", "thread_time", "process_time_ns",
                "perf_counter_ns", "thread_time_ns"}


def _speed_clock_calls(path: Path, root: Path = TESTS) -> list[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute) and node.attr in SPEED_CLOCKS:
            found.append(f"{path.relative_to(root)}:{node.lineno} {node.attr}")
        elif isinstance(node, ast.ImportFrom) and node.module == "time":
            found += [f"{path.relative_to(root)}:{node.lineno} {a.name}" for a in node.names
                      if a.name in SPEED_CLOCKS]
    return sorted(found)


def test_no_test_measures_seconds() -> None:
    files = sorted(TESTS.rglob("*.py"))
    assert len(files) > 50
    found = [hit for path in files for hit in _speed_clock_calls(path)]
    assert found == [], "tests that time themselves: " + ", ".join(found)


def test_the_check_sees_a_timed_test(tmp_path: Path) -> None:
    timed = tmp_path / "test_timed.py"
    timed.write_text("import time\nt0 = time.perf_counter()\nfrom time import process_time\n")
    assert _speed_clock_calls(timed, tmp_path) == ["test_timed.py:2 perf_counter",
                                                   "test_timed.py:3 process_time"]
