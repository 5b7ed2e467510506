"""A run's log.npz as `armdyn view` reads it: every broken, hostile or inflating file is one
error naming the file, in bounded work (armdyn.viz.runlog)."""

from __future__ import annotations

import io
import json
import struct
import subprocess
import sys
import tracemalloc
import zipfile
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from viz_helpers import env_with_src

from armdyn.sim import SimLog
from armdyn.viz import runlog
from armdyn.viz.runlog import read_log


class _Good(tuple):
    def __repr__(self) -> str:           # hypothesis prints the arguments of a failing case
        return "<the arrays and meta of a short log>"


@pytest.fixture(scope="module")
def good(tmp_path_factory):
    """(arrays, meta) of a real, short log."""
    from armdyn.experiments import load_scenario, run_scenario

    r = run_scenario(load_scenario("circle", {"duration.total_s": 0.05}))
    d = tmp_path_factory.mktemp("good")
    r.save_log(d)
    with np.load(d / "log.npz") as data:
        arrays = {k: data[k] for k in data.files}
    return _Good((arrays, json.loads(str(arrays.pop("meta")))))


def _write(path: Path, arrays: dict[str, np.ndarray], meta: object = None) -> Path:
    out = dict(arrays)
    if meta is not None:
        out["meta"] = np.array(meta if isinstance(meta, str) else json.dumps(meta))
    np.savez_compressed(path, **out)
    return path


def _cases(arrays, meta):
    """name -> (a function writing the broken log at a path, words its error has)."""
    n = arrays["q"].shape[1]

    def with_(**changes):
        out = dict(arrays)
        out.update(changes)
        return {k: v for k, v in out.items() if v is not None}

    def meta_(**changes):
        m = dict(meta)
        m.update(changes)
        return m

    zero = {k: v[:0] for k, v in arrays.items()}
    return {
        "empty": (lambda p: p.write_bytes(b""), "empty"),
        "text": (lambda p: p.write_text("hello"), "not a log.npz"),
        "truncated": (lambda p: p.write_bytes(_write(p, arrays, meta).read_bytes()[:3000]),
                      "log.npz"),
        "zero samples": (lambda p: _write(p, zero, meta), "at least 2 samples"),
        "one sample": (lambda p: _write(p, {k: v[:1] for k, v in arrays.items()}, meta),
                       "at least 2 samples"),
        "short q": (lambda p: _write(p, with_(q=arrays["q"][:-3]), meta), "'q'"),
        "wide tau": (lambda p: _write(p, with_(tau=np.zeros((arrays["t"].size, n + 1))), meta),
                     "'tau'"),
        "q 3-D": (lambda p: _write(p, with_(q=arrays["q"][:, :, None]), meta), "'q'"),
        "nan": (lambda p: _write(p, with_(qd=arrays["qd"] * np.nan), meta), "NaN"),
        "complex": (lambda p: _write(p, with_(tau=arrays["tau"] + 1j), meta), "complex"),
        "text array": (lambda p: _write(p, with_(position=np.full((arrays["t"].size, 3), "a")),
                                        meta), "'position'"),
        "t backwards": (lambda p: _write(p, with_(t=arrays["t"][::-1].copy()), meta), "increase"),
        "missing array": (lambda p: _write(p, with_(rotation=None), meta), "lacks"),
        "odd array": (lambda p: _write(p, with_(surprise=np.zeros(3)), meta), "surprise"),
        "no meta": (lambda p: _write(p, arrays), "meta"),
        "meta not json": (lambda p: _write(p, arrays, "{not json"), "JSON"),
        "meta a list": (lambda p: _write(p, arrays, [1, 2]), "armdyn SimLog"),
        "meta numbers": (lambda p: np.savez(p, meta=np.arange(3), **arrays), "meta"),
        "meta deep": (lambda p: _write(p, arrays, "[" * 100_000 + "]" * 100_000), "meta"),
        "stable a word": (lambda p: _write(p, arrays, meta_(stable="yes")), "stable"),
        "settings odd": (lambda p: _write(p, arrays, meta_(settings={"no_such": 1})), "meta"),
        "settings bad": (lambda p: _write(p, arrays, meta_(settings=dict(meta["settings"],
                                                                          physics_rate_hz=-5))),
                         "meta"),
        "plant a list": (lambda p: _write(p, arrays, meta_(plant=[1])), "plant"),
        "info a list": (lambda p: _write(p, arrays, meta_(info=[1])), "info"),
        "pickled": (lambda p: np.savez(p, meta=np.array(json.dumps(meta)),
                                       **with_(q=np.array([object()] * 3, dtype=object))),
                    "dtype object"),
    }


def test_the_good_log_reads_as_simlog_load_does(good, tmp_path):
    path = _write(tmp_path / "log.npz", *good)
    a, b = read_log(path), SimLog.load(path)
    assert a.equals(b) and a.settings == b.settings and a.plant == b.plant and a.info == b.info


def test_each_broken_log_is_one_error_naming_the_file(good, tmp_path):
    for name, (make, words) in _cases(*good).items():
        d = tmp_path / name.replace(" ", "_")
        d.mkdir()
        path = d / "log.npz"
        make(path)
        with pytest.raises(ValueError) as info:
            read_log(path)
        msg = str(info.value)
        assert msg.startswith(f"{path}: "), (name, msg)
        assert words.lower() in msg.lower(), (name, msg)
        assert "\n" not in msg and len(msg) < 400, (name, msg)


def test_armdyn_view_answers_each_broken_log_with_one_line_and_exit_2(good, tmp_path):
    pytest.importorskip("viser", reason="the view extra is absent: pip install 'armdyn[view]'")
    dirs = []
    for name, (make, _) in _cases(*good).items():
        d = tmp_path / name.replace(" ", "_")
        d.mkdir()
        make(d / "log.npz")
        dirs.append(str(d))
    # one process for every case: main() returns the status and writes the line to err
    code = ("import io, json, sys\nfrom armdyn.cli import main\nout = []\n"
            "for d in sys.argv[1:]:\n"
            "    err = io.StringIO()\n"
            "    out.append([d, main(['view', d, '--seconds', '0.1'], stdout=io.StringIO(),"
            " stderr=err), err.getvalue()])\n"
            "print(json.dumps(out))\n")
    done = subprocess.run([sys.executable, "-c", code, *dirs], capture_output=True, text=True,
                          env=env_with_src(), timeout=600)
    assert done.returncode == 0, done.stderr[-2000:]
    for d, status, err in json.loads(done.stdout):
        assert status == 2, (d, status, err)
        assert err.count("\n") == 1 and f"{d}/log.npz" in err, (d, err)
        assert "internal error" not in err, (d, err)


def _peak_bytes(fn) -> int:
    tracemalloc.start()
    try:
        fn()
    finally:
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
    return peak


def test_a_log_that_inflates_past_the_limit_is_refused_in_bounded_memory(good, tmp_path,
                                                                         monkeypatch):
    arrays, meta = good
    big = 200_000          # samples: 200 MB of zeros that compress to about 200 KB
    bomb = {k: np.zeros((big, *v.shape[1:]), dtype=v.dtype) if v.shape and v.shape[0] ==
            arrays["t"].size else v for k, v in arrays.items()}
    bomb["t"] = np.arange(big) * 1e-3
    path = _write(tmp_path / "log.npz", bomb, meta)
    assert path.stat().st_size < 5_000_000
    monkeypatch.setattr(runlog, "MAX_LOG_BYTES", 20_000_000)
    holder: dict[str, str] = {}

    def read():
        with pytest.raises(ValueError) as info:
            read_log(path)
        holder["msg"] = str(info.value)

    assert _peak_bytes(read) < 25_000_000
    assert holder["msg"].startswith(f"{path}: ") and "at most 20000000" in holder["msg"]


def _lying_zip(path: Path, name: str, payload: bytes, declared: int) -> None:
    """A zip whose one member says it inflates to ``declared`` bytes (it inflates to more)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr(name, payload)
    raw = bytearray(buf.getvalue())
    local = raw.find(b"PK\x03\x04")
    central = raw.find(b"PK\x01\x02")
    struct.pack_into("<I", raw, local + 22, declared)
    struct.pack_into("<I", raw, central + 24, declared)
    path.write_bytes(bytes(raw))


def test_a_member_that_lies_about_its_size_is_read_no_further(good, tmp_path):
    header = io.BytesIO()
    np.lib.format.write_array_header_1_0(header, {"descr": "<f8", "fortran_order": False,
                                                  "shape": (25_000_000,)})
    payload = header.getvalue() + bytes(200_000_000)        # 200 MB of zeros, ~200 KB deflated
    path = tmp_path / "log.npz"
    _lying_zip(path, "t.npy", payload, declared=1000)
    holder: dict[str, str] = {}

    def read():
        with pytest.raises(ValueError) as info:
            read_log(path)
        holder["msg"] = str(info.value)

    assert _peak_bytes(read) < 5_000_000
    assert holder["msg"].startswith(f"{path}: ")     # zipfile stops at the declared size


# -- fuzz ------------------------------------------------------------------------------------

_MUTATIONS = st.lists(st.tuples(st.integers(0, 10**9), st.integers(0, 255)), max_size=6)


@settings(max_examples=60, deadline=None, derandomize=True,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(data=st.data())
def test_fuzz_any_log_file_is_a_log_or_one_error_naming_it(good, tmp_path, data):
    arrays, meta = good
    kind = data.draw(st.sampled_from(["bytes", "arrays", "meta"]))
    path = tmp_path / "log.npz"
    if kind == "bytes":                    # a real file, cut and with bytes changed
        raw = bytearray(_write(path, arrays, meta).read_bytes())
        cut = data.draw(st.integers(0, len(raw)))
        raw = raw[:cut] if data.draw(st.booleans()) else raw
        for at, value in data.draw(_MUTATIONS):
            if raw:
                raw[at % len(raw)] = value
        path.write_bytes(bytes(raw))
    elif kind == "arrays":                 # arrays of other shapes, lengths and types
        out = dict(arrays)
        for name in data.draw(st.lists(st.sampled_from(sorted(arrays)), max_size=4)):
            shape = tuple(data.draw(st.lists(st.integers(0, 12), max_size=3)))
            dtype = data.draw(st.sampled_from(["f8", "f4", "i8", "u1", "?", "c16", "U3"]))
            out[name] = np.zeros(shape, dtype=dtype)
        _write(path, out, meta)
    else:                                  # meta of other values
        m = dict(meta)
        for key in data.draw(st.lists(st.sampled_from(sorted(meta) + ["info", "x"]), max_size=3)):
            m[key] = data.draw(st.one_of(st.none(), st.booleans(), st.integers(),
                                         st.floats(allow_nan=True), st.text(max_size=20),
                                         st.lists(st.integers(), max_size=3),
                                         st.dictionaries(st.text(max_size=8), st.integers(),
                                                         max_size=3)))
        _write(path, arrays, m)
    try:
        log = read_log(path)
    except ValueError as exc:
        msg = str(exc)
        assert msg.startswith(f"{path}: ") and "\n" not in msg, msg
        return
    n = log.t.size
    assert n >= 2 and np.all(np.diff(log.t) > 0)
    assert log.q.shape == (n, log.dof) and log.rotation.shape == (n, 3, 3)
    assert log.payload_attached.shape == (n,) and log.payload_attached.dtype == bool
