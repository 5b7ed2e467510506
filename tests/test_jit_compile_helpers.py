"""armdyn._jit's compile helpers: gc_paused (the garbage collector off inside the block and
back as it was after it, also when the block raises or was off before) and compile_in_worker
(a worker process compiles a function into the disk cache this process then loads)."""

from __future__ import annotations

import gc

import pytest

from armdyn._jit import gc_paused


def test_the_collector_is_paused_and_restored() -> None:
    assert gc.isenabled()
    with gc_paused():
        assert not gc.isenabled()
    assert gc.isenabled()


def test_restored_when_the_block_raises() -> None:
    with pytest.raises(ZeroDivisionError):
        with gc_paused():
            1 / 0
    assert gc.isenabled()


def test_a_collector_off_before_stays_off() -> None:
    gc.disable()
    try:
        with gc_paused():
            assert not gc.isenabled()
        assert not gc.isenabled()
    finally:
        gc.enable()


_WORKER_SCRIPT = """
import armdyn._jit as j
from numba import types
from armdyn.sim import compiled_loop as cl
sig = (types.int64, types.int64, types.int64, types.int64, types.int64[::1])
assert not j._in_cache(cl._command_in_force, sig)
w = j.compile_in_worker(cl._command_in_force, sig)
assert w is not None
j.join_worker(w)
assert w.returncode == 0
assert j._in_cache(cl._command_in_force, sig)        # compiled by the worker, cached
assert j.compile_in_worker(cl._command_in_force, sig) is None   # nothing left to do
print("ok")
"""


def test_a_worker_compiles_into_the_cache_this_process_reads(tmp_path) -> None:
    import os
    import subprocess
    import sys
    from pathlib import Path

    src = str(Path(__file__).resolve().parents[1] / "src")
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path), ARMDYN_PARALLEL_COMPILE="1",
               PYTHONPATH=os.pathsep.join([src, os.environ.get("PYTHONPATH", "")]))
    out = subprocess.run([sys.executable, "-c", _WORKER_SCRIPT], env=env, capture_output=True,
                         text=True, timeout=300)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "ok"


def test_no_worker_when_switched_off_or_compiled_here(monkeypatch) -> None:
    import numpy as np

    import armdyn._jit as j
    from armdyn.sim import compiled_loop as cl

    lat = np.zeros(3, dtype=np.int64)
    cl._command_in_force(0, 0, -1, 1, lat)               # compiled (or loaded) here
    sig = tuple(cl._command_in_force.signatures[0])
    assert j.compile_in_worker(cl._command_in_force, sig) is None
    monkeypatch.setenv("ARMDYN_PARALLEL_COMPILE", "0")
    assert j.compile_in_worker(cl._command_in_force, sig) is None
