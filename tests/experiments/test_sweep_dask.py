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


# ---------------------------------------------------------------------------------------------
# a scheduler that goes away, and addresses that are not a Dask scheduler
# ---------------------------------------------------------------------------------------------


def _start_scheduler(d: Path) -> tuple[subprocess.Popen, str]:
    sfile = d / "scheduler.json"
    sched = subprocess.Popen(
        [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
         "--port", "0", "--no-dashboard", "--scheduler-file", str(sfile)],
        env=_env(), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    for _ in range(600):
        if sfile.is_file() and sfile.read_text().strip():
            break
        time.sleep(0.1)
    return sched, json.loads(sfile.read_text())["address"]


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            os.killpg(p.pid, signal.SIGKILL)
        p.wait(timeout=30)


def test_a_scheduler_lost_mid_sweep_leaves_the_unrun_cells_without_rows(tmp_path):
    from armdyn.errors import ScenarioError

    sched, address = _start_scheduler(tmp_path)
    procs = [sched, _start_worker(address, "solo")]
    try:
        from distributed import Client

        with Client(address, timeout=30) as c:
            c.wait_for_workers(1, timeout=60)
        spec = _spec(0.5, 8)                # 16 cells in batches of 2 on one worker

        def progress(done: int, total: int) -> None:
            if done >= 2 and sched.poll() is None:
                os.killpg(sched.pid, signal.SIGKILL)
                sched.wait(timeout=20)

        with pytest.raises(ScenarioError, match=r"scheduler was lost.* of 16 cells were not run") as e:
            run_sweep(spec, tmp_path / "S", scheduler=address, progress=progress)
        assert "\n" not in str(e.value)
    finally:
        _stop(procs)
    rows = read_results(tmp_path / "S" / "results.csv")
    assert 2 <= len(rows) < 16
    assert all(r["error"] is None for r in rows)          # no "failed" rows for unrun cells
    assert f"{16 - len(rows)} of 16 cells" in str(e.value)
    s = run_sweep(spec, tmp_path / "S", workers=1)         # a plain resume runs the rest
    assert (s.runs, s.failed, s.ran) == (16, 0, 16 - len(rows))
    run_sweep(spec, tmp_path / "ref", workers=1)
    assert (tmp_path / "S" / "results.csv").read_bytes() == \
        (tmp_path / "ref" / "results.csv").read_bytes()


def test_error_texts_carry_no_task_keys_or_addresses():
    from armdyn.experiments.sweep_dask import deterministic_text

    a = deterministic_text("Dask task failed: CancelledError: run_cells-0123456789abcdef0123456789abcdef "
                           "on tcp://127.0.0.1:40575")
    b = deterministic_text("Dask task failed: CancelledError: run_cells-fedcba9876543210fedcba9876543210 "
                           "on tcp://127.0.0.1:39001")
    assert a == b == "Dask task failed: CancelledError: run_cells on <address>"


class _Server:
    """A TCP server on 127.0.0.1 that answers each connection with ``reply`` (None: never
    answers, holding the connections until stopped, at most ``hold_s``: then it closes them,
    so a client that does not bound its wait gets a closed connection, not a hang)."""

    def __init__(self, reply: bytes | None, hold_s: float = 60.0) -> None:
        import socket
        import threading

        self.reply, self.hold_s = reply, hold_s
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.port = self.sock.getsockname()[1]
        self.stopped = threading.Event()
        self.connections = 0
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self) -> None:
        import socket

        held = []
        polls = int(self.hold_s / 0.2)          # accept() waits 0.2 s: at most hold_s in all
        while not self.stopped.is_set() and polls > 0:
            polls -= 1
            try:
                conn, _ = self.sock.accept()
            except socket.timeout:
                continue
            self.connections += 1
            if self.reply is None:
                held.append(conn)
                continue
            try:
                conn.sendall(self.reply)
            except OSError:
                pass
            conn.close()
        for c in held:
            c.close()

    def __enter__(self) -> _Server:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stopped.set()
        self.thread.join(timeout=30)
        self.sock.close()


def _cli(*argv: str) -> tuple[int, str, str]:
    import io

    from armdyn.cli import main

    out, err = io.StringIO(), io.StringIO()
    code = main(list(argv), stdout=out, stderr=err)
    return code, out.getvalue(), err.getvalue()


@pytest.mark.parametrize("reply", [b"HTTP/1.1 400 Bad Request\r\nContent-Length: 0\r\n\r\n",
                                   b"\xff" * 64, b"\x10\x00\x00\x00\x00\x00\x00\x00short"],
                         ids=["http", "huge-length", "cut-short"])
def test_a_port_answering_junk_is_one_line_naming_scheduler(tmp_path, reply):
    with _Server(reply) as srv:
        code, _, err = _cli("sweep", "circle", "--kp", "600", "--duration", "0.25",
                            "--scheduler", f"tcp://127.0.0.1:{srv.port}", "--out", str(tmp_path / "S"))
    assert code == 2, err
    assert err.count("\n") == 1 and "--scheduler" in err and "not a Dask scheduler" in err, err
    assert "MemoryError" not in err and "internal error" not in err
    assert not (tmp_path / "S").exists()


def test_a_server_that_never_answers_is_refused_within_the_timeout():
    from armdyn.errors import ScenarioError
    from armdyn.experiments.sweep_dask import DaskExecutor

    with _Server(None) as srv:
        with pytest.raises(ScenarioError, match=r"--scheduler .*no handshake within 0.5 s"):
            DaskExecutor(f"tcp://127.0.0.1:{srv.port}", timeout_s=0.5)
        assert srv.connections == 1


@pytest.mark.parametrize("address", ["ucx://127.0.0.1:8786", "inproc://127.0.0.1/1/2",
                                     "ws://127.0.0.1:8786", "tls://127.0.0.1:8786",
                                     "127.0.0.1:8786", "tcp://127.0.0.1", "tcp://:8786",
                                     "tcp://127.0.0.1:99999", "tcp://127.0.0.1:8786/x",
                                     "tcp://127.0.0.1:port", "", "nope"])
def test_other_schemes_and_bad_addresses_are_refused_up_front(tmp_path, address):
    code, _, err = _cli("sweep", "circle", "--kp", "600", "--duration", "0.25",
                        "--scheduler", address, "--out", str(tmp_path / "S"))
    assert code == 2, err
    assert err.count("\n") == 1 and "--scheduler" in err and "tcp://HOST:PORT" in err, err
    assert not (tmp_path / "S").exists()


def test_a_scheduler_without_workers_says_so_and_gives_up(tmp_path):
    from distributed import LocalCluster

    from armdyn.errors import ScenarioError
    from armdyn.experiments.sweep_dask import DaskExecutor

    notes: list[str] = []
    with LocalCluster(n_workers=0, processes=False, protocol="tcp://", host="127.0.0.1",
                      dashboard_address="127.0.0.1:0") as lc:   # loopback, any port
        with pytest.raises(ScenarioError, match=r"no Dask worker joined within 0.5 s"):
            DaskExecutor(lc.scheduler_address, worker_wait_s=0.5, note=notes.append)
    assert len(notes) == 1 and "waiting up to 0.5 s" in notes[0]
