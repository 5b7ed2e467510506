"""`--video` all or nothing: a bad place is refused before the run; a write that fails (a full
disk) exits 2 with one line, keeps the earlier file and leaves no partial file behind."""

from __future__ import annotations

import gc
import io
import os
import stat
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("imageio", reason="the video extra is absent: pip install 'armdyn[video]'")
pytest.importorskip("imageio_ffmpeg", reason="the video extra is absent: pip install 'armdyn[video]'")

from armdyn.cli import main  # noqa: E402
from armdyn.viz import video_file  # noqa: E402
from armdyn.viz.video_file import VideoWriteError, check_target, write_frames  # noqa: E402

_FRAMES = [np.full((48, 64, 3), 40 * k, dtype=np.uint8) for k in range(4)]


@pytest.fixture(autouse=True)
def _plain_frames(monkeypatch):
    """Frames without any renderer: these tests are about the file, and MuJoCo's GL is chosen
    once per process (the rendering tests run it in their own processes)."""
    from armdyn.viz import video

    def frames(log, robot, indices, *, width=640, height=480, **_):  # type: ignore[no-untyped-def]
        for k in range(len(indices)):
            yield np.full((height, width, 3), (40 * k) % 256, dtype=np.uint8)

    monkeypatch.setattr(video, "mujoco_frames", frames)


def _run(args: list[str]) -> tuple[int, str]:
    err = io.StringIO()
    status = main(["run", "circle", "--duration", "0.3", "--no-plots", *args],
                  stdout=io.StringIO(), stderr=err)
    return status, err.getvalue()


def _fake_ffmpeg(tmp_path: Path, body: str) -> str:
    """An executable standing in for ffmpeg: reads its frames, then runs ``body`` (sh)."""
    exe = tmp_path / "fake-ffmpeg"
    exe.write_text("#!/bin/sh\n"
                   'for a in "$@"; do out="$a"; done\n'       # the last argument: the file
                   "cat > /dev/null\n" + body + "\n")
    exe.chmod(exe.stat().st_mode | stat.S_IXUSR)
    return str(exe)


def _left_behind(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if "partial" in p.name or "probe" in p.name)


@pytest.mark.skipif(sys.platform != "linux", reason="the stand-in ffmpeg is a POSIX shell script")
@pytest.mark.parametrize("body, words", [
    # ffmpeg on a full disk: a partial file, its error on stderr, a failing exit status
    ('head -c 700 /dev/zero > "$out"\n'
     'echo "[out#0/mp4] Error writing trailer: No space left on device" >&2\nexit 1',
     "No space left on device"),
    # an ffmpeg that says nothing and exits 0 but leaves an unplayable file
    ('head -c 700 /dev/zero > "$out"\nexit 0', "incomplete"),
])
def test_a_failed_mp4_exits_2_keeps_the_old_file_and_leaves_nothing(tmp_path, monkeypatch,
                                                                     body, words):
    import imageio_ffmpeg

    video = tmp_path / "v" / "run.mp4"
    video.parent.mkdir()
    video.write_bytes(b"the earlier, good video")
    monkeypatch.setattr(imageio_ffmpeg, "get_ffmpeg_exe", lambda: _fake_ffmpeg(tmp_path, body))
    status, err = _run(["--out", str(tmp_path / "run"), "--video", str(video),
                        "--video-fps", "10"])
    assert status == 2, err
    line = err.strip().splitlines()[-1]
    assert line.startswith("armdyn: error: ") and str(video) in line and words in line, err
    assert "wrote the video" not in err and "FFMPEG COMMAND" not in err
    assert video.read_bytes() == b"the earlier, good video"
    assert _left_behind(video.parent) == []


@pytest.mark.skipif(not Path("/dev/full").exists(), reason="no /dev/full to fill")
def test_a_gif_on_a_full_disk_exits_2_with_one_line_and_no_traceback(tmp_path, monkeypatch,
                                                                     capfd):
    video = tmp_path / "run.gif"
    video.write_bytes(b"GIF89a the earlier one")
    real_open = open

    def full_disk(file, mode="r", *args, **kwargs):  # type: ignore[no-untyped-def]
        if "partial" in str(file) and "w" in mode:
            return real_open("/dev/full", mode, *args, **kwargs)   # every write: ENOSPC
        return real_open(file, mode, *args, **kwargs)

    monkeypatch.setattr(video_file, "open", full_disk, raising=False)
    status, err = _run(["--no-save", "--video", str(video), "--video-fps", "10"])
    gc.collect()                                   # no writer left to fail again when collected
    captured = capfd.readouterr()
    assert status == 2, err
    assert err.count("\n") == 1 and "No space left on device" in err and str(video) in err, err
    assert "Traceback" not in captured.err and "Exception ignored" not in captured.err
    assert video.read_bytes() == b"GIF89a the earlier one"
    assert _left_behind(tmp_path) == []


@pytest.mark.parametrize("target, words", [
    ("dir.mp4", "is a directory"),
    ("file.txt/x.mp4", "not a directory"),
])
def test_a_bad_video_place_is_refused_before_the_run(tmp_path, target, words):
    (tmp_path / "dir.mp4").mkdir()
    (tmp_path / "file.txt").write_text("x")
    status, err = _run(["--out", str(tmp_path / "run"), "--video", str(tmp_path / target)])
    assert status == 2 and err.count("\n") == 1 and words in err.lower(), err
    assert not (tmp_path / "run").exists()            # refused before anything was run
    assert _left_behind(tmp_path) == []


def test_a_read_only_place_is_refused_before_the_run(tmp_path):
    place = Path("/sys/armdyn-video-test.mp4")       # sysfs: no file can be made there
    try:
        check_target(place)
    except VideoWriteError:
        pass
    else:
        pytest.skip("a file can be made in /sys here")
    status, err = _run(["--out", str(tmp_path / "run"), "--video", str(place)])
    assert status == 2 and err.count("\n") == 1 and "/sys" in err, err
    assert "Broken pipe" not in err and "FFMPEG" not in err
    assert not (tmp_path / "run").exists()


def test_write_frames_renames_only_a_complete_file(tmp_path):
    for name in ("a.mp4", "a.gif"):
        out = tmp_path / name
        assert write_frames(iter(_FRAMES), out, fps=10.0, width=64, height=48) == 4
        assert video_file._mp4_complete(out) if name.endswith("mp4") else \
            video_file._gif_complete(out)
        mode = stat.S_IMODE(out.stat().st_mode)
        mask = os.umask(0)
        os.umask(mask)
        assert mode == 0o666 & ~mask                  # as an ordinary new file
    with pytest.raises(VideoWriteError, match="incomplete"):
        write_frames(iter([]), tmp_path / "none.gif", fps=10.0, width=64, height=48)
    assert not (tmp_path / "none.gif").exists() and _left_behind(tmp_path) == []
    cut = tmp_path / "cut.mp4"
    cut.write_bytes((tmp_path / "a.mp4").read_bytes()[:-50])
    assert not video_file._mp4_complete(cut)


def test_a_frame_source_that_fails_leaves_nothing(tmp_path):
    def frames():
        yield _FRAMES[0]
        raise RuntimeError("renderer lost its context")

    out = tmp_path / "x.mp4"
    with pytest.raises(VideoWriteError, match="renderer lost its context"):
        write_frames(frames(), out, fps=10.0, width=64, height=48)
    assert list(tmp_path.iterdir()) == []
