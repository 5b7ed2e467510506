"""The documentation site: built strictly by MkDocs (zero warnings: no broken link or reference,
no docstring that does not render), with an API page for every function of the README's table
"What it computes"."""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _readme_api_names() -> list[str]:
    """The backticked names in the first column of the README's "What it computes" table."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## What it computes", 1)[1].split("\n## ", 1)[0]
    names = []
    for line in section.splitlines():
        if line.startswith("| `"):
            first = line.split("|")[1]
            names += [re.sub(r"\(.*", "", n) for n in re.findall(r"`([^`]+)`", first)]
    for extra in re.findall(r"`(frame_\w+)\(", section):       # the paragraph under the table
        names.append(extra)
    return names


def test_the_readme_table_is_read():
    names = _readme_api_names()
    assert {"forward_kinematics", "mass_matrix", "kinematics.rotations", "frame_jacobian"} <= set(names)
    assert len(names) >= 20


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    pytest.importorskip("mkdocs", reason="MkDocs is not installed (pip install -e '.[docs]')")
    pytest.importorskip("mkdocstrings_handlers.python",
                        reason="mkdocstrings[python] is not installed (pip install -e '.[docs]')")
    pytest.importorskip("material", reason="mkdocs-material is not installed (pip install -e '.[docs]')")
    out = tmp_path_factory.mktemp("site")
    env = {**os.environ, "NO_MKDOCS_2_WARNING": "1", "PYTHONPATH": str(ROOT / "src")}
    r = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(out)],
                       cwd=ROOT, capture_output=True, text=True, env=env, timeout=600)
    return r, out


def test_docs_build_strictly_with_zero_warnings(site):
    r, out = site
    log = r.stdout + r.stderr
    assert r.returncode == 0, log
    assert "WARNING" not in log, log
    assert (out / "index.html").is_file() and (out / "search" / "search_index.json").is_file()


def test_every_function_of_the_readme_table_has_an_api_page(site):
    r, out = site
    assert r.returncode == 0
    ids = set()
    for page in (out / "api").rglob("index.html"):
        ids |= set(re.findall(r'id="(armdyn\.[\w.]+)"', page.read_text(encoding="utf-8")))
    roles = [p for p in (out / "api").rglob("index.html")
             if re.search(r":(func|class|meth|mod|data|attr):", p.read_text(encoding="utf-8"))]
    assert not roles, f"reST roles shown as typed on {roles}"
    missing = []
    for name in _readme_api_names():
        if "." in name:            # kinematics.rotations: a module, kinematics.analytic_jacobian: a function
            head, _, last = name.rpartition(".")
            ok = f"armdyn.{name}" in ids or any(i.startswith(f"armdyn.{head}.") and i.endswith(f".{last}")
                                                for i in ids)
        else:                      # a method of Robot
            ok = f"armdyn.robot.Robot.{name}" in ids
        if not ok:
            missing.append(name)
    assert not missing, f"no API entry for {missing}"
