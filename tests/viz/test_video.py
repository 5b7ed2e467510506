"""`armdyn run ... --video`: a file that decodes to the frames asked for, showing the arm move."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest

from viz_helpers import env_with_src, gl_reason, stderr_lines

imageio = pytest.importorskip("imageio.v3", reason="the video extra is absent: pip install 'armdyn[video]'")
pytest.importorskip("imageio_ffmpeg", reason="the video extra is absent: pip install 'armdyn[video]'")

from armdyn.sim import SimLog  # noqa: E402
from armdyn.viz.video import frame_indices, render_video  # noqa: E402


def _arm_mask(frame: np.ndarray) -> np.ndarray:
    """Pixels of the exported MJCF's orange links (rgba 1 0.5 0.1), shaded."""
    r, g, b = (frame[..., k].astype(int) for k in range(3))
    return (r > 150) & (g > 0.3 * r) & (g < 0.75 * r) & (b < 0.35 * r)


def _check_frames(frames: np.ndarray) -> None:
    first, last = frames[0], frames[-1]
    for f in (first, last):
        assert f.reshape(-1, 3).std(axis=0).max() > 10.0          # not a single colour
        assert len(np.unique(f.reshape(-1, 3)[::7], axis=0)) > 50
    a, b = _arm_mask(first), _arm_mask(last)
    assert a.sum() > 200 and b.sum() > 200                        # the arm is in the picture
    ca = np.array(np.nonzero(a)).mean(axis=1)
    cb = np.array(np.nonzero(b)).mean(axis=1)
    assert np.linalg.norm(ca - cb) > 3.0 or (a ^ b).sum() > 0.2 * a.sum()   # and it moved


def test_run_video_mp4_decodes_to_the_expected_frames(tmp_path):
    reason = gl_reason()
    if reason:
        pytest.skip(reason)
    video = tmp_path / "circle.mp4"
    done = subprocess.run(
        [sys.executable, "-m", "armdyn", "run", "circle", "--duration", "1.6", "--no-plots",
         "--out", str(tmp_path / "run"), "--video", str(video), "--video-fps", "15"],
        capture_output=True, text=True, env=env_with_src(MUJOCO_GL="egl"), timeout=900)
    assert done.returncode == 0, done.stderr[-2000:]
    assert f"wrote the video {video}" in done.stderr and "mujoco" in done.stderr
    log = SimLog.load(tmp_path / "run" / "log.npz")
    expected = len(frame_indices(log.t, 15.0))
    assert expected == int(np.floor(log.duration * 15 + 1e-9)) + 1
    frames = imageio.imread(video, index=None)
    assert frames.shape == (expected, 480, 640, 3)
    _check_frames(frames)


def test_gif_by_the_stick_figure_without_gl(short_run, tmp_path):
    info = render_video(short_run.log, short_run.built.robot, tmp_path / "c.gif", fps=5,
                        width=320, height=240, renderer="matplotlib")
    assert info.renderer == "matplotlib"
    frames = imageio.imread(tmp_path / "c.gif", index=None)
    assert frames.shape[0] == info.frames == len(frame_indices(short_run.log.t, 5.0))
    assert frames.shape[1:3] == (240, 320)
    rgb = frames[..., :3]
    assert rgb[0].reshape(-1, 3).std(axis=0).max() > 10.0
    assert np.abs(rgb[0].astype(int) - rgb[-1].astype(int)).sum(axis=-1).astype(bool).mean() > 0.002


def test_no_gl_falls_back_with_a_one_line_notice(short_run, tmp_path):
    # a GL platform MuJoCo cannot use here: the video is still made, by matplotlib
    code = (
        "import io, sys\n"
        "from armdyn.experiments import load_scenario, run_scenario\n"
        "from armdyn.viz.video import render_video\n"
        "r = run_scenario(load_scenario('circle', {'duration.total_s': 0.3}))\n"
        "err = io.StringIO()\n"
        f"info = render_video(r.log, r.built.robot, {str(tmp_path / 'x.mp4')!r}, fps=10, err=err)\n"
        "print(info.renderer, info.frames); print(err.getvalue(), end='')\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env_with_src(MUJOCO_GL="no-such-gl"), timeout=600)
    if "mujoco" not in sys.modules and done.returncode != 0 and "MUJOCO_GL" in done.stderr:
        pytest.skip("this mujoco refuses an unknown MUJOCO_GL at import")
    assert done.returncode == 0, done.stderr[-2000:]
    lines = done.stdout.splitlines()
    assert lines[0].split()[0] == "matplotlib"
    notice = lines[1:]
    assert len(notice) == 1 and "stick figure" in notice[0]
    assert (tmp_path / "x.mp4").stat().st_size > 1000


def test_bad_video_name_exits_2_with_one_line(tmp_path):
    done = subprocess.run([sys.executable, "-m", "armdyn", "run", "circle", "--no-save",
                           "--video", str(tmp_path / "x.avi")], capture_output=True, text=True,
                          env=env_with_src(), timeout=300)
    assert done.returncode == 2
    assert len(stderr_lines(done.stderr)) == 1 and ".mp4 or .gif" in done.stderr
    assert not (tmp_path / "x.avi").exists()


def test_frame_times_follow_fps_and_speed():
    t = np.arange(0, 6001) * 1e-3
    idx = frame_indices(t, 30.0)
    assert len(idx) == 181 and idx[0] == 0 and idx[-1] == 6000
    assert np.allclose(t[idx], np.arange(181) / 30.0, atol=5e-4)
    assert len(frame_indices(t, 30.0, speed=2.0)) == 91
    with pytest.raises(ValueError, match="fps"):
        frame_indices(t, 0.0)


def test_the_scene_is_turned_so_that_gravity_is_down():
    from armdyn.viz.video import _rotation_onto

    for g in ([9.81, 0, 0], [0, 0, -9.81], [0, 0, 9.81], [1.0, -2.0, 0.5]):
        d = np.array(g) / np.linalg.norm(g)
        R = _rotation_onto(d, np.array([0.0, 0.0, -1.0]))
        assert np.allclose(R @ d, [0, 0, -1], atol=1e-12)
        assert np.allclose(R.T @ R, np.eye(3), atol=1e-12) and np.linalg.det(R) == pytest.approx(1.0)
