"""`armdyn run ... --video` of a URDF with meshes: the arm is drawn with them (UR5)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from viz_helpers import env_with_src, gl_reason, stderr_lines

imageio = pytest.importorskip("imageio.v3", reason="the video extra is absent: pip install 'armdyn[video]'")
pytest.importorskip("imageio_ffmpeg", reason="the video extra is absent: pip install 'armdyn[video]'")
pytest.importorskip("mujoco", reason="mujoco is not installed (pip install 'armdyn[video]')")

from armdyn.sim import SimLog  # noqa: E402

try:  # example-robot-data's URDFs, installed by pip with pinocchio (cmeel)
    import cmeel  # type: ignore[import-untyped]

    UR5 = (Path(cmeel.__file__).resolve().parent.parent / "cmeel.prefix" / "share"
           / "example-robot-data" / "robots" / "ur_description" / "urdf" / "ur5_robot.urdf")
except ImportError:
    UR5 = Path("no-example-robot-data")


# MuJoCo reads MUJOCO_GL when first imported: render in a fresh process with EGL
_RENDER = """
import dataclasses, io, sys
import armdyn
from armdyn.sim import SimLog
from armdyn.viz.video import render_video
urdf, log_path, variant, out = sys.argv[1:]
model = armdyn.load_robot(urdf, tip_link="tool0").model
meta = dict(model.metadata)
if variant == "bare":           # the same robot without meshes: primitives
    meta = {k: v for k, v in meta.items() if not k.endswith("_meshes")}
elif variant == "dae":          # .dae visuals and no STL collision meshes to stand in
    meta["collision_meshes"] = {}
err = io.StringIO()
size = {} if out.endswith(".mp4") else dict(fps=4, width=160, height=120)
info = render_video(SimLog.load(log_path), dataclasses.replace(model, metadata=meta), out,
                    renderer="mujoco", err=err, **size)
print(info.frames)
sys.stderr.write(err.getvalue())
"""


def _render(tmp: Path, variant: str, out: Path) -> tuple[int, str]:
    done = subprocess.run([sys.executable, "-c", _RENDER, str(UR5), str(tmp / "run" / "log.npz"),
                           variant, str(out)], capture_output=True, text=True,
                          env=env_with_src(MUJOCO_GL="egl"), timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    return int(done.stdout.split()[-1]), done.stderr


def _arm_mask(frame: np.ndarray) -> np.ndarray:
    """Pixels of the orange links (rgba 1 0.5 0.1), shaded."""
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    return (r > 150) & (g > 0.3 * r) & (g < 0.75 * r) & (b < 0.35 * r)


@pytest.fixture(scope="module")
def ur5_video(tmp_path_factory):
    reason = gl_reason()
    if reason:
        pytest.skip(reason)
    if not UR5.is_file():
        pytest.skip(f"example-robot-data's UR5 is not at {UR5}")
    tmp = tmp_path_factory.mktemp("ur5video")
    video = tmp / "x.mp4"
    done = subprocess.run(
        [sys.executable, "-m", "armdyn", "run", "circle", "--robot", str(UR5), "--tip-link",
         "tool0", "--duration", "1", "--no-plots", "--out", str(tmp / "run"), "--video",
         str(video)], capture_output=True, text=True, env=env_with_src(MUJOCO_GL="egl"),
        timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    return tmp, video, done.stderr


def test_ur5_video_is_drawn_with_its_meshes(ur5_video):
    tmp, video, stderr = ur5_video
    assert f"wrote the video {video}" in stderr and "mujoco" in stderr
    assert "mesh" not in stderr          # every .dae visual has an STL collision stand-in
    frames = imageio.imread(video, index=None)
    log = SimLog.load(tmp / "run" / "log.npz")
    assert frames.shape == (int(np.floor(log.duration * 30 + 1e-9)) + 1, 480, 640, 3)
    for f in (frames[0], frames[-1]):
        assert f.reshape(-1, 3).std(axis=0).max() > 10.0          # not a single colour
        assert len(np.unique(f.reshape(-1, 3)[::7], axis=0)) > 50

    # the same run drawn from a model without meshes: primitives
    count, _ = _render(tmp, "bare", tmp / "prim.mp4")
    prim = imageio.imread(tmp / "prim.mp4", index=None)
    assert prim.shape == frames.shape and count == frames.shape[0]
    differ = np.abs(prim.astype(int) - frames.astype(int)).sum(axis=-1) > 60
    assert differ.mean() > 0.01                                   # another picture
    # the meshes are the links' real bodies: much more arm on screen than thin capsules
    mid = frames.shape[0] // 2
    assert _arm_mask(frames[mid]).sum() > 1.5 * _arm_mask(prim[mid]).sum() > 0


def test_meshes_that_cannot_be_drawn_get_a_notice_and_primitives(ur5_video):
    tmp, _, _ = ur5_video
    _, notice = _render(tmp, "dae", tmp / "dae.gif")
    lines = stderr_lines(notice)
    assert len(lines) == 1 and "7 mesh file(s)" in lines[0] and "base.dae" in lines[0]
    _, quiet = _render(tmp, "bare", tmp / "bare.gif")
    assert stderr_lines(quiet) == []
    a = imageio.imread(tmp / "dae.gif", index=None)
    b = imageio.imread(tmp / "bare.gif", index=None)
    np.testing.assert_array_equal(a, b)                           # the primitive picture
