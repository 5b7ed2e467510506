"""scripts/install_ros.sh names the interpreter it links and refuses to guess one: checked with
stand-ins for apt-get, apt-cache, dpkg and sudo that only record their calls (nothing is
installed)."""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

SCRIPT = Path(__file__).resolve().parents[2] / "scripts" / "install_ros.sh"


def _run(tmp_path: Path, env_extra: dict[str, str]) -> tuple[subprocess.CompletedProcess, str]:
    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    calls = tmp_path / "calls"
    for tool in ("apt-get", "apt-cache", "dpkg", "sudo"):
        f = bin_dir / tool
        f.write_text(f'#!/bin/sh\necho "{tool} $*" >> "{calls}"\nexit 1\n')
        f.chmod(0o755)
    env = {"PATH": f"{bin_dir}:/usr/bin:/bin", "HOME": str(tmp_path),
           "ARMDYN_ROS_PYTHON_DIR": str(tmp_path / "links")}
    env.update(env_extra)
    p = subprocess.run(["bash", str(SCRIPT)], env=env, capture_output=True, text=True,
                       stdin=subprocess.DEVNULL)
    return p, calls.read_text() if calls.exists() else ""


def test_under_sudo_without_python_it_stops_before_apt_and_says_how_to_name_yours(tmp_path):
    p, calls = _run(tmp_path, {"SUDO_USER": "someone"})
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert calls == ""
    assert "PYTHON=$(command -v python3)" in p.stderr and p.stderr.count("\n") == 1


def test_an_interpreter_that_is_not_there_is_named_before_apt_runs(tmp_path):
    missing = str(tmp_path / "no-such-python3")
    p, calls = _run(tmp_path, {"PYTHON": missing})
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert calls == ""
    assert missing in p.stderr and p.stderr.count("\n") == 1
    assert not (tmp_path / "links").exists()
