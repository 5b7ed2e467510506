"""The kernel cache cannot go stale, and the first compilation says so once on stderr.

In a temporary copy of the package (its own in-tree cache), a helper that RNEA inlines from
another file (``kinematics/_spatial.py``'s ``cross3``) is edited between two runs: the second
run must see the edit without anyone deleting a cache file. numba's own ``cache=True`` keys a
kernel on its defining file only, so without armdyn's locator the second run would load the
stale machine code and print the old torques.
"""

from __future__ import annotations

import ast
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

import armdyn
from armdyn import _jit

SRC = Path(armdyn.__file__).resolve().parent

SCRIPT = ("import numpy as np, armdyn; r = armdyn.load_robot('itech'); "
          "print(repr(r.inverse_dynamics(np.full(6, 0.3), np.full(6, 0.2), "
          "np.full(6, 0.1)).tolist()))")


def _run(root: Path) -> tuple[list[float], str]:
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["PYTHONPATH"] = str(root)
    proc = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                          text=True, check=True, cwd=root, timeout=600)
    return eval(proc.stdout.strip()), proc.stderr  # noqa: S307 - our own repr of a list


@pytest.fixture()
def package_copy(tmp_path: Path) -> Path:
    shutil.copytree(SRC, tmp_path / "armdyn",
                    ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    return tmp_path


def test_edited_inlined_helper_is_recompiled(package_copy: Path) -> None:
    before, err1 = _run(package_copy)
    assert _jit.NOTICE in err1                      # empty cache: compiles, says so once
    assert err1.count(_jit.NOTICE) == 1
    again, err2 = _run(package_copy)
    assert again == before and _jit.NOTICE not in err2   # cached: silent
    spatial = package_copy / "armdyn" / "kinematics" / "_spatial.py"
    text = spatial.read_text()
    old = "return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0"
    assert text.count(old) == 1
    spatial.write_text(text.replace(old, "return a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, "
                                         "2.0 * (a0 * b1 - a1 * b0)"))
    after, err3 = _run(package_copy)
    assert after != before                          # the edit is in the machine code
    assert _jit.NOTICE in err3


def test_dependencies_follow_imports() -> None:
    deps = {p.relative_to(SRC).as_posix() for p in _jit.dependencies(SRC / "dynamics" / "rnea.py")}
    assert {"dynamics/rnea.py", "kinematics/_spatial.py", "_jit.py"} <= deps
    fused = {p.relative_to(SRC).as_posix()
             for p in _jit.dependencies(SRC / "control" / "fused.py")}
    assert {"dynamics/rnea.py", "kinematics/task_terms.py", "kinematics/_spatial.py"} <= fused


def test_import_statements_finds_what_a_full_walk_finds() -> None:
    # the oracle: ast.walk visits every node of every armdyn module
    for path in sorted(SRC.rglob("*.py")):
        tree = ast.parse(path.read_bytes())
        walked = [ast.dump(n) for n in ast.walk(tree) if isinstance(n, (ast.Import, ast.ImportFrom))]
        found = [ast.dump(n) for n in _jit.import_statements(tree.body)]
        assert sorted(found) == sorted(walked), path


def test_import_statements_reaches_every_kind_of_block() -> None:
    src = textwrap.dedent("""
        import a
        def f():
            import b
            class C:
                import c
        if x:
            import d
        else:
            import e
        for i in y:
            import f
        else:
            import g
        while z:
            import h
        try:
            import i
        except E:
            import j
        else:
            import k
        finally:
            import l
        with w:
            import m
        match v:
            case 1:
                import n
        async def g():
            async with w:
                import o
            async for i in y:
                import p
        """)
    names = [n.names[0].name for n in _jit.import_statements(ast.parse(src).body)]
    assert sorted(names) == list("abcdefghijklmnop")
