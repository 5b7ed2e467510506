"""The main job's runtime dependencies are declared: every distribution whose modules
`armdyn run circle` imports is in pyproject.toml's core dependencies (or required by one of
them), and scipy is there because numba's np.linalg calls LAPACK through it at run time.

A fresh install is also checked end to end by `.ci/run` (a bare venv runs the README's first
Quick start command); this test catches the same mistake inside the suite.
"""

from __future__ import annotations

import importlib.metadata as md
import json
import re
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: distributions a dependency imports inside ``try: ... except ImportError`` when they happen to
#: be installed (numba: colorama for coloured errors, cffi/pycparser for its cffi support;
#: numpy/numba's doc helpers: charset-normalizer, certifi): absent on a fresh install, and the
#: run works without them
SOFT = {"colorama", "cffi", "pycparser", "charset-normalizer", "certifi"}

_PROBE = r"""
import io, json, sys
start = set(json.loads(sys.argv[1]))
from armdyn.cli import main
code = main(["run", "circle", "--no-save", "--json"], stdout=io.StringIO(), stderr=io.StringIO())
mods = sorted({m.split(".")[0] for m in sys.modules} - start)
print(json.dumps({"code": code, "modules": mods}))
"""


def _name(req: str) -> str:
    return re.split(r"[\s<>=!~;\[(]", req.strip(), maxsplit=1)[0].lower().replace("_", "-")


def _declared() -> set[str]:
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    return {_name(r) for r in data["project"]["dependencies"]}


def _closure(names: set[str]) -> set[str]:
    """``names`` and everything their installed metadata requires (without extras)."""
    seen: set[str] = set()
    todo = list(names)
    while todo:
        n = todo.pop()
        if n in seen:
            continue
        seen.add(n)
        try:
            reqs = md.requires(n) or []
        except md.PackageNotFoundError:
            continue
        todo += [_name(r) for r in reqs if "extra ==" not in r]
    return seen


def _imported_distributions() -> set[str]:
    startup = subprocess.run([sys.executable, "-c",
                              "import sys, json; print(json.dumps(sorted(sys.modules)))"],
                             capture_output=True, text=True, check=True).stdout
    start_tops = sorted({m.split(".")[0] for m in json.loads(startup)})
    env = {"PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"}
    done = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(start_tops)],
                          capture_output=True, text=True, timeout=600, cwd=ROOT, env=env)
    assert done.returncode == 0, done.stderr[-2000:]
    probe = json.loads(done.stdout.splitlines()[-1])
    assert probe["code"] == 0
    dist_of = md.packages_distributions()
    out: set[str] = set()
    for top in probe["modules"]:
        for dist in dist_of.get(top, []):
            out.add(dist.lower().replace("_", "-"))
    return out


def test_scipy_is_a_core_dependency_because_numba_linalg_needs_it():
    declared = _declared()
    assert "numba" in declared and "scipy" in declared


def test_every_module_the_main_job_imports_is_declared():
    declared = _declared()
    allowed = _closure(declared) | {"armdyn"} | SOFT
    imported = _imported_distributions()
    missing = sorted(imported - allowed)
    assert not missing, f"imported by `armdyn run circle` but not declared: {missing}"
    # the builtin backend really runs on numba, and numba's linalg on scipy
    assert {"numba", "numpy", "pyyaml"} <= imported
    if "numba" in imported:
        assert "scipy" in declared


def test_missing_optional_backend_names_its_extra(monkeypatch):
    """A missing MuJoCo names `armdyn[mujoco]`; a missing core dependency names no extra."""
    from armdyn.experiments.run import missing_dependency_hint

    assert "armdyn[mujoco]" in missing_dependency_hint("mujoco", ImportError("No module named 'mujoco'"))
    hint = missing_dependency_hint("builtin", ImportError("scipy 0.16+ is required for linear algebra"))
    assert "armdyn[mujoco]" not in hint and "scipy" in hint


@pytest.mark.parametrize("extra", ["mujoco"])
def test_optional_extras_exist(extra):
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert extra in data["project"]["optional-dependencies"]
