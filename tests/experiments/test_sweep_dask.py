"""`armdyn sweep --scheduler`: a loopback Dask cluster (a scheduler and two one-thread workers
started here on 127.0.0.1, dashboards off, stopped after) gives the local pool's rows, and
losing a worker mid-sweep still yields every row exactly once."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed", reason="Dask distributed is not installed (armdyn[cluster])")

from armdyn.experiments.sweep import SweepSpec, grid_cells, read_results, run_sweep  # noqa: E402

SRC = str(Path(__file__).resolve().parents[2] / "src")


def _env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


def _start_worker(address: str, name: str) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_worker", address, "--nthreads", "1",
         "--nworkers", "1", "--host", "127.0.0.1", "--no-dashboard", "--name", name,
         "--no-nanny", "--death-timeout", "30"],
        env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    d = tmp_path_factory.mktemp("dask")
    sfile = d / "scheduler.json"
    sched = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", "0", "--no-dashboard", "--scheduler-file", str(sfile)],
        env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    procs = [sched]
    try:
        t0 = time.monotonic()
        while not sfile.is_file() and time.monotonic() - t0 < 60:
            time.sleep(0.1)
        address = json.loads(sfile.read_text())["address"]
        assert address.startswith("tcp://127.0.0.1:")
        workers = [_start_worker(address, f"w{i}") for i in range(2)]
        procs += workers
        from distributed import Client

        with Client(address, timeout=30) as c:
            c.wait_for_workers(2, timeout=60)
        yield address, workers
    finally:
        for p in reversed(procs):
            if p.poll() is None:
                os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=20)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)


def _spec(durations: float, n: int) -> SweepSpec:
    kps = [500.0 + 100.0 * i for i in range(n)]
    return SweepSpec("dask", tuple(grid_cells(
        "circle", {"controller.kp": kps, "rates.control_hz": [250, 50]},
        {"duration.total_s": durations})))


def test_dask_rows_are_bit_for_bit_the_local_pools(cluster, tmp_path):
    address, _ = cluster
    spec = _spec(0.3, 3)
    bad = SweepSpec("dask", spec.cells + (grid_cells("circle", {"controller.inverse": ["nope"]})[0],))
    local = run_sweep(bad, tmp_path / "local", workers=2)
    dask = run_sweep(bad, tmp_path / "dask", scheduler=address)
    assert (dask.runs, dask.failed) == (local.runs, local.failed) == (7, 1)
    assert (tmp_path / "dask" / "results.csv").read_bytes() == \
        (tmp_path / "local" / "results.csv").read_bytes()


def test_losing_a_worker_mid_sweep_keeps_every_row_exactly_once(cluster, tmp_path):
    address, workers = cluster
    spec = _spec(1.5, 6)                    # 12 cells of ~0.1 s each on two workers
    killed: list[int] = []

    def progress(done: int, total: int) -> None:
        if done >= 2 and not killed:
            victim = workers[0]
            os.killpg(victim.pid, signal.SIGKILL)
            victim.wait(timeout=20)
            killed.append(victim.pid)

    s = run_sweep(spec, tmp_path, scheduler=address, progress=progress)
    assert killed, "the sweep ended before a worker could be stopped"
    rows = read_results(tmp_path / "results.csv")
    assert [r["run_id"] for r in rows] == [c.run_id for c in spec.cells]
    assert s.runs == len(spec.cells) and s.failed == 0
    reference = run_sweep(spec, tmp_path / "ref", workers=1)
    assert reference.runs == s.runs
    assert (tmp_path / "ref" / "results.csv").read_bytes() == (tmp_path / "results.csv").read_bytes()
