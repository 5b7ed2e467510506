"""Writing a video file all or nothing: checked up front, written beside, renamed when complete.

    from armdyn.viz.video_file import check_target, write_frames
    check_target("runs/circle.mp4")                  # before the run: OSError naming the file
    count = write_frames(frames, "runs/circle.mp4", fps=30.0, width=640, height=480)

:func:`check_target` refuses, before anything is simulated, a target that is a directory or
another non-regular file, or a place where no file can be made (a read-only or missing
directory: a probe file is made there and removed at once).

:func:`write_frames` writes into a hidden temporary file beside the target (``.NAME.*.partial``)
and renames it over the target only when the writer finished without error and the file is
complete: for MP4, ffmpeg (imageio-ffmpeg's binary, run here so that its exit status and its
error text are seen) exited 0 and the file's top-level boxes include ``ftyp``, ``moov`` and
``mdat`` and add up to its size; for GIF (imageio), the writer closed cleanly and the file ends
with the GIF trailer. On any failure the temporary file is removed, an earlier file at the
target is kept, and one :class:`VideoWriteError` says what went wrong (e.g. "No space left on
device").
"""

from __future__ import annotations

import collections
import contextlib
import os
import stat
import struct
import subprocess
import tempfile
import threading
from collections.abc import Iterable
from pathlib import Path
import numpy as np
from numpy.typing import NDArray

__all__ = ["VideoWriteError", "check_target", "write_frames"]

#: how long ffmpeg may take to finish the file once every frame is sent [s]
_FFMPEG_FINISH_S = 300.0


class VideoWriteError(OSError):
    """The video could not be written (the message names the file and the cause)."""


def _reason(exc: BaseException) -> str:
    if isinstance(exc, OSError) and exc.strerror:
        return exc.strerror
    return " ".join(str(exc).split())[:160] or type(exc).__name__


def check_target(path: str | Path, what: str = "--video") -> Path:
    """``path`` if a video can be written there (see the module docstring).

    Raises:
        VideoWriteError: a directory or other non-regular file at ``path``, a parent that is
            not a directory, or a place where no file can be made.
    """
    out = Path(path)
    try:
        info = os.stat(out)
    except FileNotFoundError:
        info = None
    except OSError as exc:
        raise VideoWriteError(f"{what}: cannot use {out} ({_reason(exc)})") from None
    if info is not None and stat.S_ISDIR(info.st_mode):
        raise VideoWriteError(f"{what}: {out} is a directory; give a file name ending in "
                              f"{out.suffix or '.mp4'}")
    if info is not None and not stat.S_ISREG(info.st_mode):
        raise VideoWriteError(f"{what}: {out} exists and is not a regular file")
    parent = out.parent
    while not parent.exists() and parent != parent.parent:
        parent = parent.parent
    if not parent.is_dir():
        raise VideoWriteError(f"{what}: cannot make {out}: {parent} is not a directory")
    try:
        fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{out.stem}.", suffix=".probe")
    except OSError as exc:
        raise VideoWriteError(f"{what}: cannot write in {parent} ({_reason(exc)})") from None
    os.close(fd)
    os.unlink(probe)
    return out


def write_frames(frames: Iterable[NDArray[np.uint8]], path: str | Path, *, fps: float,
                 width: int, height: int) -> int:
    """Write ``frames`` ((height, width, 3) uint8) as the MP4 or GIF ``path``; the frame count.

    Raises:
        VideoWriteError: the file could not be written whole (nothing is left behind, an
            earlier file at ``path`` is kept).
    """
    out = Path(path)
    suffix = out.suffix.lower()
    try:
        out.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(dir=out.parent, prefix=f".{out.stem}.",
                                    suffix=f".partial{suffix}")
    except OSError as exc:
        raise VideoWriteError(f"{out}: cannot write the video ({_reason(exc)})") from None
    os.close(fd)
    tmp = Path(name)
    try:
        mask = os.umask(0)
        os.umask(mask)
        os.chmod(tmp, 0o666 & ~mask)        # as an ordinary new file (mkstemp makes it 0600)
        if suffix == ".mp4":
            count = _write_mp4(frames, tmp, fps, width, height)
            complete = _mp4_complete(tmp)
        else:
            count = _write_gif(frames, tmp, fps)
            complete = _gif_complete(tmp)
        if count == 0 or not complete:
            raise VideoWriteError("the file is incomplete")
        os.replace(tmp, out)
    except BaseException as exc:
        with contextlib.suppress(OSError):
            tmp.unlink()
        if isinstance(exc, (KeyboardInterrupt, SystemExit, GeneratorExit)):
            raise
        if isinstance(exc, (OSError, RuntimeError, ValueError)):
            keep = " (the earlier file is kept)" if out.exists() else ""
            raise VideoWriteError(f"{out}: cannot write the video ({_reason(exc)}){keep}") \
                from None
        raise
    return count


def _write_mp4(frames: Iterable[NDArray[np.uint8]], tmp: Path, fps: float, width: int,
               height: int) -> int:
    """H.264 (yuv420p, CRF 15: imageio's quality 7) through ffmpeg, frames on its stdin."""
    import imageio_ffmpeg

    W, H = -(-width // 16) * 16, -(-height // 16) * 16    # macro blocks of 16 px
    cmd = [imageio_ffmpeg.get_ffmpeg_exe(), "-y", "-v", "error", "-f", "rawvideo",
           "-vcodec", "rawvideo", "-s", f"{width}x{height}", "-pix_fmt", "rgb24",
           "-r", f"{fps:.12g}", "-i", "-", "-an", "-vcodec", "libx264", "-pix_fmt", "yuv420p",
           "-crf", "15"]
    if (W, H) != (width, height):
        cmd += ["-vf", f"scale={W}:{H}"]
    cmd += ["-f", "mp4", str(tmp)]
    proc = subprocess.Popen(cmd, stdin=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE)
    tail: collections.deque[str] = collections.deque(maxlen=8)

    def drain() -> None:
        assert proc.stderr is not None
        for raw in proc.stderr:
            line = raw.decode("utf-8", "replace").strip()
            if line:
                tail.append(line[:200])

    reader = threading.Thread(target=drain, name="armdyn-ffmpeg-stderr", daemon=True)
    reader.start()
    count, broke = 0, False
    assert proc.stdin is not None
    try:
        for frame in frames:
            try:
                proc.stdin.write(np.ascontiguousarray(frame[..., :3], dtype=np.uint8).data)
            except OSError:          # ffmpeg stopped (its error is on its stderr)
                broke = True
                break
            count += 1
        with contextlib.suppress(OSError):
            proc.stdin.close()
        status = proc.wait(timeout=_FFMPEG_FINISH_S)
    except BaseException:
        proc.kill()
        proc.wait()
        raise
    finally:
        reader.join(timeout=10.0)
    if status != 0 or broke:
        why = _ffmpeg_reason(list(tail)) or (f"ffmpeg exited with status {status}" if status
                                             else "ffmpeg stopped reading frames")
        raise VideoWriteError(why)
    return count


def _ffmpeg_reason(lines: list[str]) -> str:
    """The most telling of ffmpeg's error lines (the system's error text where it gives one)."""
    for line in lines:
        for known in ("No space left on device", "Permission denied", "Read-only file system",
                      "Disk quota exceeded", "Input/output error"):
            if known in line:
                return known
    return lines[-1] if lines else ""


def _mp4_complete(path: Path) -> bool:
    """True if the file's top-level boxes (ISO BMFF) include ftyp, moov and mdat and fill it
    exactly (a file cut short, or one whose index was never written, is not complete)."""
    size = path.stat().st_size
    seen: set[bytes] = set()
    with open(path, "rb") as f:
        at = 0
        while at < size:
            f.seek(at)
            head = f.read(16)
            if len(head) < 8:
                return False
            length, kind = struct.unpack(">I4s", head[:8])
            if length == 1 and len(head) >= 16:
                length = struct.unpack(">Q", head[8:16])[0]
            elif length == 0:
                length = size - at
            if length < 8:
                return False
            seen.add(kind)
            at += length
    return at == size and {b"ftyp", b"moov", b"mdat"} <= seen


def _write_gif(frames: Iterable[NDArray[np.uint8]], tmp: Path, fps: float) -> int:
    """An animated GIF (Pillow, as imageio writes it: adaptive palette per frame, looping),
    written through a file this function opens and closes, so that a failed write leaves no
    writer behind to fail again when it is collected."""
    from PIL import Image

    images = [Image.fromarray(np.ascontiguousarray(f[..., :3], dtype=np.uint8))
              .convert("P", palette=Image.Palette.ADAPTIVE) for f in frames]
    if not images:
        return 0
    with open(tmp, "wb") as fh:
        images[0].save(fh, format="GIF", save_all=True, append_images=images[1:],
                       duration=1000.0 / fps, loop=0)
    return len(images)


def _gif_complete(path: Path) -> bool:
    """True if the file starts as a GIF and ends with the GIF trailer (0x3B)."""
    size = path.stat().st_size
    if size < 14:
        return False
    with open(path, "rb") as f:
        head = f.read(6)
        f.seek(size - 1)
        last = f.read(1)
    return head in (b"GIF87a", b"GIF89a") and last == b"\x3b"
