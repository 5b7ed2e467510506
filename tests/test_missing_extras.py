"""A command that needs an optional extra which is not installed: exit 2, one line naming the
extra to install (never "internal error"), and nothing written."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

# each case: the packages made unimportable, the command, the extra the line must name
CASES = [
    (["viser"], ["view", "itech", "--seconds", "0.1"], "view"),
    (["websockets"], ["view", "itech", "--screenshot", "{tmp}/shot.png"], "view"),
    (["imageio"], ["run", "circle", "--no-save", "--duration", "0.1", "--video", "{tmp}/a.mp4"],
     "video"),
    (["imageio_ffmpeg"], ["run", "circle", "--no-save", "--duration", "0.1", "--video",
                          "{tmp}/b.mp4"], "video"),
    (["PIL"], ["run", "circle", "--no-save", "--duration", "0.1", "--video", "{tmp}/c.gif"],
     "video"),
    (["mujoco"], ["run", "circle", "--no-save", "--duration", "0.1", "--backend", "mujoco"],
     "mujoco"),
    (["distributed"], ["sweep", "thesis", "--out", "{tmp}/sweep", "--scheduler",
                       "tcp://127.0.0.1:9"], "cluster"),
    (["optuna"], ["tune", "circle", "--out", "{tmp}/tune"], "tune"),
    (["rosbags"], ["run", "circle", "--duration", "0.1", "--out", "{tmp}/bag", "--log-format",
                   "npz,mcap"], "records"),
]

# one process for every case: each blocks its packages (sys.modules[name] = None makes any
# import of them fail, as when they are not installed), runs main(), and unblocks them
_DRIVER = """
import io, json, sys
from armdyn.cli import main
cases, out = json.loads(sys.argv[1]), []
for block, argv in cases:
    saved = {k: v for k, v in sys.modules.items() if k.split(".")[0] in block}
    for k in saved:
        del sys.modules[k]
    for name in block:
        sys.modules[name] = None
    err = io.StringIO()
    try:
        status = main(argv, stdout=io.StringIO(), stderr=err)
    finally:
        for name in block:
            del sys.modules[name]
        sys.modules.update(saved)
    out.append([status, err.getvalue()])
print(json.dumps(out))
"""


def test_a_missing_extra_is_one_line_naming_it_and_exit_2(tmp_path):
    cases = [[block, [a.format(tmp=tmp_path) for a in argv]] for block, argv, _ in CASES]
    env = dict(os.environ, PYTHONPATH=str(SRC) + os.pathsep + os.environ.get("PYTHONPATH", ""),
               MPLBACKEND="Agg")
    done = subprocess.run([sys.executable, "-c", _DRIVER, json.dumps(cases)],
                          capture_output=True, text=True, env=env, timeout=900)
    assert done.returncode == 0, done.stderr[-3000:]
    for (block, argv, extra), (status, err) in zip(CASES, json.loads(done.stdout)):
        assert status == 2, (block, argv, err)
        assert err.count("\n") == 1 and "internal error" not in err, (block, err)
        assert f"armdyn[{extra}]" in err and "pip install" in err, (block, err)
    # nothing written (a sweep makes its folder before it reaches for the scheduler)
    assert [p.name for p in tmp_path.iterdir() if p.name != "sweep"] == []


def test_an_import_error_of_armdyn_itself_stays_an_internal_error():
    from armdyn.cli import _missing_extra

    assert _missing_extra(ImportError("cannot import name 'x'", name="armdyn.sim")) is None
    assert _missing_extra(ModuleNotFoundError("No module named 'numpy.foo'", name="numpy.foo")) \
        is None
    line = _missing_extra(ModuleNotFoundError("No module named 'viser'", name="viser"))
    assert line is not None and 'pip install "armdyn[view]"' in line
