"""A run's files appear together or not at all, in a folder of their own: interrupted runs
leave nothing that looks complete, two runs never mix, `--out` problems are found before the
simulation, and `armdyn scenarios --show` prints a bundled file."""

from __future__ import annotations

import io
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from stderr_lines import stderr_lines  # noqa: E402

from armdyn.cli import main  # noqa: E402
from armdyn.experiments.output import RunFolder  # noqa: E402
from armdyn.experiments.scenario import bundled_scenario_path  # noqa: E402

SHORT = ["--duration", "0.4", "--no-plots"]
RUN_FILES = {"log.npz", "log.csv", "summary.json", "scenario.yaml", "run.json"}
ROOT = Path(__file__).resolve().parents[2]


def cli(*argv: str) -> tuple[int, str, str]:
    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


def _files(d: Path) -> set[str]:
    return {p.name for p in d.iterdir()}


def test_two_runs_with_different_options_keep_both_results(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert cli("run", "circle", "--kp", "1000", *SHORT)[0] == 0
    assert cli("run", "circle", "--kp", "900", *SHORT)[0] == 0
    runs = sorted((tmp_path / "results" / "circle").iterdir())
    assert len(runs) == 2
    kps = set()
    for d in runs:
        assert _files(d) == RUN_FILES
        summary = json.loads((d / "summary.json").read_text())
        kps.add(summary["kp"])
        assert d.name.startswith(f"250hz-kp{summary['kp']:g}-kd50-")
    assert kps == {900.0, 1000.0}
    first = cli("run", "circle", "--kp", "800", *SHORT)
    assert first[0] == 0 and "replacing" not in first[1]
    runs = sorted((tmp_path / "results" / "circle").iterdir())
    # the same options again replace their own folder, whole, and say so
    code, out, _ = cli("run", "circle", "--kp", "900", *SHORT)
    assert code == 0
    assert "replacing the earlier run with these options" in out.splitlines()[-1]
    assert sorted((tmp_path / "results" / "circle").iterdir()) == runs
    code, _, err = cli("run", "circle", "--kp", "900", "--json", *SHORT)
    assert code == 0 and "replacing the earlier run" in err
    assert not [p for p in (tmp_path / "results" / "circle").iterdir() if p.name.startswith(".")]


def test_summary_json_is_the_json_object(tmp_path):
    out = tmp_path / "run"
    code, stdout, _ = cli("run", "circle", "--json", "--out", str(out), *SHORT)
    assert code == 0
    printed = json.loads(stdout)
    saved = json.loads((out / "summary.json").read_text())
    printed.pop("wall_time_s"), saved.pop("wall_time_s")
    assert printed == saved


def _full(d: Path) -> str:
    (d / "full").mkdir()
    (d / "full" / "old.csv").write_text("x")
    return str(d / "full")


@pytest.mark.parametrize("make, match", [
    (lambda d: "", "expected a folder"),
    (lambda d: (d / "file.txt").write_text("x") and str(d / "file.txt"), "not a folder"),
    (lambda d: _full(d), "holds files of an earlier run"),
    (lambda d: (d / "f").write_text("x") and str(d / "f" / "sub"), "cannot create"),
])
def test_out_problems_are_found_before_simulating(tmp_path, monkeypatch, make, match):
    import armdyn.experiments.run as run_mod

    def no_simulation(*a, **k):  # the run must not start
        raise AssertionError("simulated before checking --out")

    monkeypatch.setattr(run_mod, "simulate", no_simulation)
    code, out, err = cli("run", "circle", "--out", make(tmp_path), "--no-plots")
    assert code == 2 and out == "" and err.count("\n") == 1, err
    assert match in err
    assert not [p for p in tmp_path.rglob(".*")]           # no lock or staging left


def test_overwrite_replaces_an_earlier_run_whole(tmp_path):
    out = tmp_path / "S"
    assert cli("run", "circle", "--kp", "1000", "--out", str(out), *SHORT)[0] == 0
    (out / "stale.png").write_bytes(b"old figure")
    assert cli("run", "circle", "--kp", "900", "--out", str(out), "--overwrite", *SHORT)[0] == 0
    assert _files(out) == RUN_FILES
    assert json.loads((out / "summary.json").read_text())["kp"] == 900.0


def test_interrupted_writing_leaves_no_files(tmp_path, monkeypatch):
    """Ctrl-C while the files are written: exit 130, nothing at the target, the earlier run's
    folder untouched, no staging folder or lock left."""
    import armdyn.experiments.run as run_mod

    real = run_mod.write_csv

    def interrupted(result, path):
        Path(path).write_text("t_s\n0.0\n")             # a cut CSV ...
        raise KeyboardInterrupt                           # ... and Ctrl-C

    out = tmp_path / "fresh"
    monkeypatch.setattr(run_mod, "write_csv", interrupted)
    code, _, err = cli("run", "circle", "--out", str(out), *SHORT)
    assert code == 130 and "interrupted" in err
    assert not out.exists()
    assert _files(tmp_path) == set()

    monkeypatch.setattr(run_mod, "write_csv", real)
    earlier = tmp_path / "earlier"
    assert cli("run", "circle", "--out", str(earlier), *SHORT)[0] == 0
    before = {n: (earlier / n).read_bytes() for n in _files(earlier)}
    monkeypatch.setattr(run_mod, "write_csv", interrupted)
    code, _, _ = cli("run", "circle", "--kp", "900", "--out", str(earlier), "--overwrite", *SHORT)
    assert code == 130
    assert {n: (earlier / n).read_bytes() for n in _files(earlier)} == before
    assert _files(tmp_path) == {"earlier"}


def test_a_second_run_into_a_claimed_folder_is_refused(tmp_path):
    out = tmp_path / "S"
    holder = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:
        lock = tmp_path / ".S.lock"
        lock.mkdir()
        (lock / "pid").write_text(str(holder.pid))
        code, _, err = cli("run", "circle", "--out", str(out), *SHORT)
        assert code == 2 and f"another run (process {holder.pid})" in err
    finally:
        holder.kill()
        holder.wait()
    # a lock whose process is gone is taken over
    code, _, err = cli("run", "circle", "--out", str(out), *SHORT)
    assert code == 0, err
    assert _files(out) == RUN_FILES
    assert not (tmp_path / ".S.lock").exists()


def test_concurrent_runs_into_one_out_never_mix(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    out = tmp_path / "S"
    procs = [subprocess.Popen([sys.executable, "-m", "armdyn", "run", "circle", "--kp", kp,
                               "--out", str(out), "--json", *SHORT], env=env, cwd=tmp_path,
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
             for kp in ("1000", "900")]
    results = [(p.wait(timeout=300), p.stdout.read(), p.stderr.read()) for p in procs]
    codes = sorted(r[0] for r in results)
    assert codes == [0, 2], results
    for code, _, err in results:
        if code == 2:   # refused while the other one ran, or after it had finished
            assert ("another run" in err or "holds files of an earlier run" in err), err
            assert len(stderr_lines(err)) == 1, err   # a cold kernel cache adds its notice
    summary = json.loads((out / "summary.json").read_text())
    with np.load(out / "log.npz") as log:
        q = log["q"]
    winner = next(json.loads(o) for c, o, _ in results if c == 0 and json.loads(o)["kp"] == summary["kp"])
    assert summary["kp"] == winner["kp"] and q.shape[0] > 0
    assert _files(out) == RUN_FILES


def test_run_folder_claims_once():
    import tempfile

    with tempfile.TemporaryDirectory() as d:
        target = Path(d) / "x"
        with RunFolder(target) as a:
            (a.staging / "f.txt").write_text("1")
            with pytest.raises(ValueError, match="another run"):
                # same process holds it: a second claim from another process would be refused;
                # here the lock's pid is ours, so simulate a foreign one
                (Path(d) / ".x.lock" / "pid").write_text(str(os.getppid()))
                RunFolder(target).__enter__()
            (Path(d) / ".x.lock" / "pid").write_text(str(os.getpid()))
            assert [p.name for p in a.commit()] == ["f.txt"]
        assert (target / "f.txt").read_text() == "1"
        assert sorted(p.name for p in Path(d).iterdir()) == ["x"]


def test_scenarios_show_prints_the_bundled_file():
    code, out, _ = cli("scenarios", "--show", "circle")
    assert code == 0 and out == bundled_scenario_path("circle").read_text()
    code, out, err = cli("scenarios", "--show", "nope")
    assert code == 2 and "circle" in err and err.count("\n") == 1


def test_set_from_the_cli(tmp_path):
    code, out, err = cli("run", "circle", "--set", "rates.physics_hz=2000", "--set",
                         "controller.kp={position: 900, orientation: 1200}", "--json", "--no-save",
                         "--duration", "0.4")
    assert code == 0, err
    data = json.loads(out)
    assert data["physics_hz"] == 2000.0 and data["kp"] == 900.0 and data["kp_orientation"] == 1200.0
    for bad in ("novalue", "rates.control_hz=[1, 2", "x..y=1", "colour=red"):
        code, out, err = cli("run", "circle", "--set", bad, "--no-save")
        assert code == 2 and out == "" and err.count("\n") == 1, (bad, err)


def test_sigint_while_the_files_are_written(tmp_path):
    """A real Ctrl-C (SIGINT) once log.npz appears in the staging folder: exit 130, no target
    folder, no staging folder, no lock."""
    import signal
    import time

    env = dict(os.environ, PYTHONPATH=str(ROOT / "src"), MPLBACKEND="Agg")
    out = tmp_path / "S"
    p = subprocess.Popen([sys.executable, "-m", "armdyn", "run", "circle", "--out", str(out)],
                         env=env, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                         text=True)
    sent = False
    t_end = time.monotonic() + 300
    while p.poll() is None and time.monotonic() < t_end:
        if any(tmp_path.glob(".S.staging-*/log.npz")):
            p.send_signal(signal.SIGINT)
            sent = True
            break
        time.sleep(0.005)
    _, err = p.communicate(timeout=300)
    if not sent:
        pytest.skip("the run finished before its files could be interrupted")
    assert p.returncode == 130, err
    assert "interrupted" in err and "Traceback" not in err
    assert not out.exists()
    assert list(tmp_path.iterdir()) == []
