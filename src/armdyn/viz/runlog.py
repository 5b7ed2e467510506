"""A run's ``log.npz`` read for the views with bounded work, every defect named with the file.

    from armdyn.viz.runlog import read_log
    log = read_log("results/circle/log.npz")      # a SimLog, or ValueError naming the file

:meth:`armdyn.sim.SimLog.load` trusts its file. A ``log.npz`` handed to ``armdyn view`` may be
anything: empty, truncated, a zip whose members expand without bound (a few MB of zeros that
inflate to GB), arrays of other lengths or types, meta that is not the SimLog's. Here:

- the file must be a regular file of at most :data:`MAX_LOG_BYTES` bytes, a zip of at most
  :data:`MAX_MEMBERS` ``.npy`` members;
- each member's declared (zip) size, its ``.npy`` header's shape and dtype, and the bytes it
  actually inflates to are checked against :data:`MAX_LOG_BYTES` (all members together) and
  :data:`MAX_META_BYTES` (``meta``), and the data are read in chunks with that cap, so a
  member that lies about its size cannot make the read unbounded;
- no object arrays (nothing is unpickled); numbers are real and finite; ``t`` has at least two
  samples and increases; every series has the length of ``t`` (the controller-tick series
  their own common length) and the joint count of ``q``;
- ``meta`` is the SimLog's JSON (format, stable, reason, backend, settings, plant, info).
"""

from __future__ import annotations

import json
import math
import os
import stat
import zipfile
import zlib
from pathlib import Path
from typing import Any, BinaryIO

import numpy as np

from armdyn.experiments.build import MAX_LOG_BYTES
from armdyn.sim.log import ARRAY_FIELDS, OPTIONAL_FIELDS, SimLog

__all__ = ["read_log", "MAX_LOG_BYTES", "MAX_META_BYTES", "MAX_MEMBERS", "MAX_JOINTS"]

#: the most bytes the JSON ``meta`` member may hold (it is a short string in a real log)
MAX_META_BYTES = 4_000_000
#: the most members a log's zip may have (a real log has 24 to 28)
MAX_MEMBERS = 64
#: the most joints a log may have
MAX_JOINTS = 1024
_CHUNK = 1 << 20
_HEADER_MAX = 10_000

#: series of the physics samples: name -> trailing shape ("n": the joint count)
_PER_SAMPLE: dict[str, tuple[Any, ...]] = {
    "q": ("n",), "qd": ("n",), "tau": ("n",), "tau_command": ("n",),
    "position": (3,), "position_ref": (3,), "rotation": (3, 3), "rotation_ref": (3, 3),
    "linear_velocity": (3,), "linear_velocity_ref": (3,), "angular_velocity": (3,),
    "angular_velocity_ref": (3,), "linear_acceleration": (3,), "linear_acceleration_ref": (3,),
    "payload_attached": (),
}
#: series that are either per sample or empty
_PER_SAMPLE_OR_EMPTY = {"q_ref": ("n",), "qd_ref": ("n",), "external_wrench": (6,),
                        "sensed_wrench": (6,)}
#: series of the controller ticks (their own common length)
_PER_TICK = {"control_times": (), "q_measured": ("n",), "qd_measured": ("n",),
             "tick_command": ("n",), "tick_latency": ()}
#: the wrist sensor's samples (their own common length)
_PER_FT = {"ft_times": (), "ft_wrench": (6,)}


class _Bad(Exception):
    """What is wrong with the file (the message without the file's name)."""


def read_log(path: str | Path) -> SimLog:
    """The :class:`~armdyn.sim.SimLog` in ``path`` (see the module docstring for the checks).

    Raises:
        ValueError: anything wrong with the file, in one line that starts with its name.
    """
    p = Path(path)
    try:
        return _read(p)
    except _Bad as exc:
        raise ValueError(f"{p}: {exc}") from None
    except (zipfile.BadZipFile, zipfile.LargeZipFile, EOFError, zlib.error, NotImplementedError,
            RuntimeError) as exc:  # RuntimeError: an encrypted member
        raise ValueError(f"{p}: not a readable log.npz (a damaged or truncated zip: "
                         f"{' '.join(str(exc).split())[:120]})") from None
    except OSError as exc:
        raise ValueError(f"{p}: cannot read the log ({exc.strerror or exc})") from None
    except MemoryError:
        raise ValueError(f"{p}: the log does not fit in memory") from None


def _read(p: Path) -> SimLog:
    try:
        info = os.stat(p)
    except OSError as exc:
        raise _Bad(f"cannot read the log ({exc.strerror or exc})") from None
    if not stat.S_ISREG(info.st_mode):
        raise _Bad("the log must be a regular file")
    if info.st_size == 0:
        raise _Bad("the log is empty (0 bytes)")
    if info.st_size > MAX_LOG_BYTES:
        raise _Bad(f"the log is {info.st_size} bytes; at most {MAX_LOG_BYTES} are accepted")
    with open(p, "rb") as handle:
        if not zipfile.is_zipfile(handle):
            raise _Bad("not a log.npz (not a zip file: empty, truncated or another format)")
        handle.seek(0)
        with zipfile.ZipFile(handle) as zf:
            arrays = _members(zf)
    meta = _meta(arrays.pop("meta", None))
    return _log(arrays, meta)


def _members(zf: zipfile.ZipFile) -> dict[str, np.ndarray]:
    infos = zf.infolist()
    if len(infos) > MAX_MEMBERS:
        raise _Bad(f"the zip has {len(infos)} members; a log has at most {MAX_MEMBERS}")
    names = [i.filename for i in infos]
    if len(set(names)) != len(names):
        raise _Bad("the zip holds a member twice")
    declared = sum(i.file_size for i in infos)
    if declared > MAX_LOG_BYTES:
        raise _Bad(f"its arrays expand to {declared} bytes; at most {MAX_LOG_BYTES} are "
                   "accepted")
    out: dict[str, np.ndarray] = {}
    budget = MAX_LOG_BYTES
    for i in infos:
        if not i.filename.endswith(".npy"):
            raise _Bad(f"member {i.filename[:80]!r} is not a .npy array")
        name = i.filename[:-4]
        cap = MAX_META_BYTES if name == "meta" else budget
        if i.file_size > cap:
            raise _Bad(f"array {name!r} expands to {i.file_size} bytes; at most {cap} are "
                       "accepted")
        with zf.open(i) as member:
            arr = _read_npy(member, name, min(cap, i.file_size))
        budget -= arr.nbytes
        out[name] = arr
    return out


def _read_npy(member: BinaryIO, name: str, cap: int) -> np.ndarray:
    """One ``.npy`` member, at most ``cap`` bytes of data read (the zip's declared size)."""
    fmt = np.lib.format
    try:
        version = fmt.read_magic(member)
        if version == (1, 0):
            shape, fortran, dtype = fmt.read_array_header_1_0(member, max_header_size=_HEADER_MAX)
        else:
            shape, fortran, dtype = fmt.read_array_header_2_0(member, max_header_size=_HEADER_MAX)
    except (ValueError, TypeError, SyntaxError) as exc:
        raise _Bad(f"array {name!r} is not a readable .npy array "
                   f"({' '.join(str(exc).split())[:100]})") from None
    if dtype.hasobject or dtype.kind not in "biufU" or dtype.itemsize == 0:
        raise _Bad(f"array {name!r} has dtype {dtype}; a log holds numbers (and a text meta)")
    if len(shape) > 3 or any(int(s) < 0 for s in shape):
        raise _Bad(f"array {name!r} has shape {tuple(shape)}; a log's have at most 3 dimensions")
    count = math.prod(int(s) for s in shape)
    nbytes = count * dtype.itemsize
    if nbytes > cap:
        raise _Bad(f"array {name!r} declares shape {tuple(shape)} of {dtype} ({nbytes} bytes), "
                   f"more than the {cap} bytes its zip member holds or a log may take")
    data = bytearray()
    while len(data) < nbytes:
        chunk = member.read(min(_CHUNK, nbytes - len(data)))
        if not chunk:
            raise _Bad(f"array {name!r} is truncated ({len(data)} of {nbytes} bytes)")
        data += chunk
    if member.read(1):
        raise _Bad(f"array {name!r} holds more data than its shape {tuple(shape)}")
    arr = np.frombuffer(data, dtype=dtype, count=count)
    return arr.reshape(shape, order="F" if fortran else "C")


def _meta(raw: np.ndarray | None) -> dict[str, Any]:
    if raw is None:
        raise _Bad("not an armdyn SimLog (no 'meta' entry)")
    if raw.dtype.kind != "U" or raw.shape != ():
        raise _Bad(f"'meta' must be one JSON string, got an array of {raw.dtype} "
                   f"and shape {raw.shape}")
    try:
        meta = json.loads(str(raw))
    except (ValueError, RecursionError) as exc:
        raise _Bad(f"'meta' is not JSON ({' '.join(str(exc).split())[:100]})") from None
    if not isinstance(meta, dict) or meta.get("format") != "armdyn.SimLog":
        raise _Bad("not an armdyn SimLog ('meta' lacks format 'armdyn.SimLog')")
    for key, kind in (("stable", bool), ("reason", str), ("backend", str), ("settings", dict),
                      ("plant", dict)):
        if not isinstance(meta.get(key), kind):
            raise _Bad(f"meta field {key!r}: expected {kind.__name__}, "
                       f"got {_short(meta.get(key))}")
    if not isinstance(meta.get("info", {}), dict):
        raise _Bad(f"meta field 'info': expected an object, got {_short(meta.get('info'))}")
    return meta


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def _log(arrays: dict[str, np.ndarray], meta: dict[str, Any]) -> SimLog:
    missing = [k for k in ARRAY_FIELDS if k not in arrays]
    if missing:
        raise _Bad(f"the log lacks arrays {missing[:6]}{' ...' if len(missing) > 6 else ''}")
    extra = sorted(set(arrays) - set(ARRAY_FIELDS) - set(OPTIONAL_FIELDS))
    if extra:
        raise _Bad(f"the log holds arrays a SimLog has not: {extra[:6]}")
    t = arrays["t"]
    if t.ndim != 1 or t.size < 2:
        raise _Bad(f"array 't' must hold at least 2 samples, got shape {t.shape}")
    q = arrays["q"]
    if q.ndim != 2 or not 1 <= q.shape[1] <= MAX_JOINTS:
        raise _Bad(f"array 'q' must be (samples, joints) with 1 to {MAX_JOINTS} joints, "
                   f"got shape {q.shape}")
    n, samples = int(q.shape[1]), int(t.size)
    ticks = _length(arrays, "control_times")
    ft = _length(arrays, "ft_times") if "ft_times" in arrays else 0
    want: dict[str, tuple[tuple[int, ...], ...]] = {"t": ((samples,),)}

    def tail(shape: tuple[Any, ...]) -> tuple[int, ...]:
        return tuple(n if s == "n" else int(s) for s in shape)

    for k, s in _PER_SAMPLE.items():
        want[k] = ((samples, *tail(s)),)
    for k, s in _PER_SAMPLE_OR_EMPTY.items():
        want[k] = ((samples, *tail(s)), (0, *tail(s)))
    for k, s in _PER_TICK.items():
        want[k] = ((ticks, *tail(s)),)
    for k, s in _PER_FT.items():
        want[k] = ((ft, *tail(s)),)
    out: dict[str, np.ndarray] = {}
    for k, arr in arrays.items():
        if arr.shape not in want[k]:
            raise _Bad(f"array {k!r} has shape {arr.shape}; expected "
                       f"{' or '.join(str(w) for w in want[k])} ({samples} samples, {n} joints)")
        if k == "payload_attached":
            out[k] = arr.astype(bool)
            continue
        if arr.dtype.kind not in "biuf":
            raise _Bad(f"array {k!r} has dtype {arr.dtype}; expected numbers")
        val = np.asarray(arr, dtype=np.float64)
        if not np.isfinite(val).all():
            raise _Bad(f"array {k!r} holds NaN or infinite values (a log never does)")
        out[k] = val
    if not (np.diff(out["t"]) > 0).all():
        raise _Bad("array 't' must increase from sample to sample")
    try:
        from armdyn.sim.settings import PlantSpec, SimSettings

        return SimLog(**out, stable=bool(meta["stable"]), reason=str(meta["reason"]),
                      backend=str(meta["backend"]),
                      settings=SimSettings.from_dict(meta["settings"]),
                      plant=PlantSpec.from_dict(meta["plant"]), info=dict(meta.get("info", {})))
    except (ValueError, TypeError, KeyError, AttributeError, OverflowError, RecursionError) as exc:
        raise _Bad(f"meta: {' '.join(str(exc).split())[:160]}") from None


def _length(arrays: dict[str, np.ndarray], name: str) -> int:
    arr = arrays[name]
    if arr.ndim != 1:
        raise _Bad(f"array {name!r} must be one-dimensional, got shape {arr.shape}")
    return int(arr.size)
