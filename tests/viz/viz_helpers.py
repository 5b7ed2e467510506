"""Helpers of the 3D-view tests: this tree's environment for subprocesses, what the machine has."""

from __future__ import annotations

import functools
import os
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from stderr_lines import stderr_lines  # noqa: E402,F401  (for the viz tests)

SRC = Path(__file__).resolve().parents[2] / "src"


def env_with_src(**extra: str) -> dict[str, str]:
    """The environment for a subprocess that runs THIS tree's armdyn."""
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    env.update(extra)
    return env


@functools.cache
def gl_reason() -> str | None:
    """None if MuJoCo can render offscreen with EGL here, else why not."""
    try:
        import mujoco  # noqa: F401
    except ImportError:
        return "mujoco is not installed (pip install 'armdyn[video]')"
    code = ("import mujoco\n"
            "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\".1\"/>"
            "</worldbody></mujoco>')\n"
            "r = mujoco.Renderer(m, 32, 32); r.update_scene(mujoco.MjData(m)); r.render()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env_with_src(MUJOCO_GL="egl"), timeout=120)
    if done.returncode != 0:
        return ("no offscreen OpenGL (EGL) for MuJoCo: run scripts/install_gl_chromium.sh; "
                + " ".join(done.stderr.split())[-160:])
    return None
