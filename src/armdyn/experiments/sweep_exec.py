"""Where a sweep's cells run: this process, a local process pool, or a Dask distributed cluster.

Every executor takes cells and yields one row per cell (:func:`armdyn.experiments.sweep.run_cell`
runs it, whichever process it is in), in the order the rows arrive. Cells go out in batches
(:func:`armdyn.experiments.sweep.batch`) so a short run does not pay a task's overhead alone;
workers live for the whole sweep, so imports and compiled kernels are paid once per worker.

- :class:`InProcess`: ``workers=1``.
- :class:`LocalPool`: ``workers`` processes (forked from a fork server that has imported the
  run path; as with any non-fork start method, a script that calls :func:`run_sweep` runs its
  top level under ``if __name__ == "__main__":``); if a worker process dies, the
  pool is restarted and the batches that had not come back are run again. Each worker watches
  the sweep's process and ends when it is gone (also after ``kill -9``, which the sweep cannot
  pass on), so no worker, fork server or resource tracker outlives it; a sweep interrupted
  (Ctrl-C, SIGTERM) stops its workers at once. Memory: before the first cell, the workers
  estimate each cell's log (:func:`armdyn.experiments.sweep.cell_log_bytes`); if the largest cells, as
  many at once as there are workers, would need more than :func:`armdyn.sim.loop.log_memory_limit`
  (half of this machine's memory), fewer cells run at once, and ``note`` says so.
- :class:`DaskExecutor`: ``scheduler="tcp://HOST:PORT"`` (the ``armdyn[cluster]`` extra:
  ``dask[distributed]``, imported only here). Batches are submitted as impure tasks; when a
  worker is lost the scheduler reruns its tasks elsewhere; a batch that the scheduler gives up
  on (``KilledWorker``) is submitted again, up to ``resubmits`` times, before its cells become
  rows with an error. Workers need armdyn importable (the same version); start them with one
  thread each (``dask worker tcp://HOST:PORT --nthreads 1 --nworkers N``): the kernels hold
  the GIL. The address is checked first (``tcp://HOST:PORT`` only); the connection, the first
  message (a Dask server's handshake, read with a size bound) and the first answers are each
  bounded by ``timeout_s``; with no worker the executor waits ``worker_wait_s`` for one,
  saying so. If the scheduler goes away (or no worker is left for ``worker_wait_s``) the
  sweep stops with :class:`~armdyn.experiments.sweep.ExecutorLost`: the cells it did not run
  get no row (a rerun runs them). Error texts in rows carry no task keys or addresses, so
  ``results.csv`` is the same bytes whichever executor wrote it.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import re
import select
import socket
import struct
import threading
import time
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any
from urllib.parse import urlsplit

from armdyn._fields import short
from armdyn.errors import ScenarioError
from armdyn.experiments.sweep import (COLUMNS, Cell, ExecutorLost, batch, cells_log_bytes,
                                      default_workers, run_cells)

__all__ = ["DaskExecutor", "InProcess", "LocalPool", "check_scheduler_address", "executor_for"]

Row = dict[str, Any]
Note = Callable[[str], None]


def _error_rows(cells: Sequence[Cell], why: str) -> list[Row]:
    rows = []
    for c in cells:
        r: Row = {k: None for k in COLUMNS}
        r.update(run_id=c.run_id, overrides=c.overrides_json(), error=why)
        rows.append(r)
    return rows


class InProcess:
    """Runs the cells one after the other in this process."""

    workers = 1

    def close(self) -> None:
        pass

    def run(self, cells: Sequence[Cell]) -> Iterator[Row]:
        for c in cells:
            yield from run_cells([c])


# ---------------------------------------------------------------------------------------------
# Local processes
# ---------------------------------------------------------------------------------------------

_PRELOAD = ("armdyn.experiments.build", "armdyn.experiments.run", "armdyn.experiments.sweep",
            "armdyn.sim")


def _pid_alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _watch_parent(pid: int) -> None:
    """End this (worker) process as soon as process ``pid`` (the sweep) is gone. A pidfd
    (Linux) becomes readable when the process ends; elsewhere the pid is polled each second."""
    try:
        fd: int | None = os.pidfd_open(pid)
    except ProcessLookupError:
        os._exit(1)
    except (AttributeError, OSError):
        fd = None

    def watch() -> None:
        if fd is not None:
            select.select([fd], [], [])
        else:
            while _pid_alive(pid):
                time.sleep(1.0)
        os._exit(1)

    threading.Thread(target=watch, name="armdyn-sweep-watch", daemon=True).start()


def _warm(parent_pid: int) -> None:
    """Worker initialiser: watch the sweep's process, import the run path once."""
    _watch_parent(parent_pid)
    import armdyn.experiments.build  # noqa: F401
    import armdyn.experiments.run  # noqa: F401
    import armdyn.sim  # noqa: F401


def _in_flight(costs: Sequence[int], workers: int, limit: int) -> int:
    """How many batches may run at once: the most such that the largest ``costs`` [bytes]
    that many at once stay within ``limit`` (at least 1, at most ``workers``)."""
    top = sorted(costs, reverse=True)
    k, total = 0, 0
    while k < min(workers, len(top)) and (k == 0 or total + top[k] <= limit):
        total += top[k]
        k += 1
    return max(1, k)


class LocalPool:
    """``workers`` local processes that live for the whole sweep.

    Args:
        workers: processes.
        restarts: times the pool is restarted after a worker died, before the batches left
            become error rows.
        memory_limit_bytes: the most memory the cells running at once may take (default
            :func:`armdyn.sim.loop.log_memory_limit`, half of this machine's memory).
        note: called with a line for the user (fewer cells at once for memory).
    """

    def __init__(self, workers: int, restarts: int = 3, memory_limit_bytes: int | None = None,
                 note: Note | None = None) -> None:
        from armdyn.sim.loop import log_memory_limit

        self.workers = workers
        self.restarts = restarts
        self.memory_limit_bytes = (log_memory_limit() if memory_limit_bytes is None
                                   else int(memory_limit_bytes))
        self.note = note
        self.max_in_flight = 0          # the most batches that ran at once (for the record)
        self._pool: ProcessPoolExecutor | None = None

    def _context(self):  # type: ignore[no-untyped-def]
        # not fork: this process may already run OpenMP threads (numba, BLAS), which a forked
        # child cannot use. The fork server imports the run path once; workers fork from it.
        if "forkserver" in mp.get_all_start_methods():
            ctx = mp.get_context("forkserver")
            ctx.set_forkserver_preload(list(_PRELOAD))
            return ctx
        return mp.get_context("spawn")

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = ProcessPoolExecutor(max_workers=self.workers, mp_context=self._context(),
                                             initializer=_warm, initargs=(os.getpid(),))
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def _stop(self) -> None:
        """Stop the workers now (the sweep was interrupted): terminate, then reap them."""
        pool, self._pool = self._pool, None
        if pool is None:
            return
        procs = list(getattr(pool, "_processes", {}).values())
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(5.0)
            if p.is_alive():
                p.kill()
                p.join(5.0)
        pool.shutdown(wait=False, cancel_futures=True)

    def _budget(self, pending: Sequence[Sequence[Cell]]) -> int:
        """How many batches run at once for the memory budget (see the module docstring)."""
        if self.workers < 2 or len(pending) < 2:
            return self.workers
        try:
            sizes = list(self._get_pool().map(cells_log_bytes, pending))
        except BrokenProcessPool:
            self._pool = None
            return self.workers
        costs = [max(s, default=0) for s in sizes]
        k = _in_flight(costs, self.workers, self.memory_limit_bytes)
        if k < self.workers and self.note is not None:
            order = sorted(range(len(costs)), key=lambda i: -costs[i])[:self.workers]
            names = ", ".join(pending[i][sizes[i].index(costs[i])].run_id for i in order[:3])
            need = sum(costs[i] for i in order)
            self.note(f"--workers {self.workers}: running {k} cell{'s' if k > 1 else ''} at a "
                      f"time: the longest cells' logs ({names}) need about "
                      f"{max(costs) / 2**30:.3g} GiB each, {self.workers} at once "
                      f"{need / 2**30:.3g} GiB, more than the {self.memory_limit_bytes / 2**30:.3g} "
                      f"GiB a sweep may take (half of this machine's memory)")
        return k

    def run(self, cells: Sequence[Cell]) -> Iterator[Row]:
        try:
            yield from self._run(cells)
        except BaseException:       # interrupted (Ctrl-C, SIGTERM) or the consumer stopped
            self._stop()
            raise

    def _run(self, cells: Sequence[Cell]) -> Iterator[Row]:
        pending = batch(cells, self.workers)
        at_once = self._budget(pending)
        restarts = 0
        while pending:
            pool = self._get_pool()
            queue = list(enumerate(pending))
            futures: dict[Any, int] = {}
            finished: set[int] = set()
            broken = False
            while queue or futures:
                while queue and len(futures) < at_once and not broken:
                    i, b = queue.pop(0)
                    futures[pool.submit(run_cells, b)] = i
                self.max_in_flight = max(self.max_in_flight, len(futures))
                if not futures:
                    break
                done, _ = wait(list(futures), return_when=FIRST_COMPLETED)
                for f in done:
                    i = futures.pop(f)
                    try:
                        rows = f.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    finished.add(i)
                    yield from rows
            if broken:
                pool.shutdown(wait=False, cancel_futures=True)
                self._pool = None
            pending = [b for i, b in enumerate(pending) if i not in finished]
            if pending:
                restarts += 1
                if restarts > self.restarts:
                    for b in pending:
                        yield from _error_rows(b, "the worker process running this cell died "
                                                  f"{restarts} times")
                    return


# ---------------------------------------------------------------------------------------------
# Dask distributed
# ---------------------------------------------------------------------------------------------

#: the largest first message a Dask server's handshake may announce [bytes] (it is ~100)
_HANDSHAKE_MAX = 1 << 20
_KEYS = re.compile(r"-[0-9a-f]{32}\b")
_ADDRESSES = re.compile(r"\b(?:tcp|tls|inproc|ucx|ws|wss)://[^\s'\",)]+")


def deterministic_text(text: str) -> str:
    """``text`` without Dask task keys and worker addresses (which differ between runs)."""
    return _ADDRESSES.sub("<address>", _KEYS.sub("", " ".join(text.split())))


def check_scheduler_address(address: str) -> tuple[str, int]:
    """(host, port) of ``tcp://HOST:PORT``; a ScenarioError naming ``--scheduler`` for
    anything else (other schemes, a missing or bad port, a path), before any connection."""
    where = f"--scheduler {short(address, 200)}"
    try:
        u = urlsplit(address.strip())
        port = u.port
    except ValueError as exc:
        raise ScenarioError(f"{where}: expected tcp://HOST:PORT ({exc})") from None
    if u.scheme != "tcp":
        why = f"the scheme {u.scheme!r} is not supported" if u.scheme else "no scheme"
        raise ScenarioError(f"{where}: expected tcp://HOST:PORT ({why})")
    if not u.hostname or port is None or not 0 < port < 65536 or u.username or u.password \
            or u.path not in ("", "/") or u.query or u.fragment:
        raise ScenarioError(f"{where}: expected tcp://HOST:PORT with a host and a port 1-65535")
    return u.hostname, port


def _recv_exactly(sock: socket.socket, n: int, deadline: float) -> bytes:
    buf = bytearray()
    while len(buf) < n:
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError
        sock.settimeout(left)
        chunk = sock.recv(min(n - len(buf), 65536))
        if not chunk:
            raise ConnectionError("the connection was closed")
        buf += chunk
    return bytes(buf)


def probe_dask_server(host: str, port: int, timeout_s: float, where: str) -> None:
    """Check within ``timeout_s`` that ``host:port`` speaks Dask's protocol: a Dask server
    sends its handshake first, a message announced by an 8-byte length. Raises a ScenarioError
    naming ``where`` for no connection, no answer, or an answer that is not a Dask handshake
    (Dask itself would wait forever, or allocate what the first 8 bytes announce)."""
    deadline = time.monotonic() + timeout_s
    try:
        sock = socket.create_connection((host, port), timeout=timeout_s)
    except (TimeoutError, socket.timeout):
        raise ScenarioError(f"{where}: cannot reach a Dask scheduler (no connection within "
                            f"{timeout_s:g} s)") from None
    except OSError as exc:
        raise ScenarioError(f"{where}: cannot reach a Dask scheduler "
                            f"({exc.strerror or exc})") from None
    with sock:
        try:
            (n,) = struct.unpack("Q", _recv_exactly(sock, 8, deadline))
            if not 0 < n <= _HANDSHAKE_MAX:
                raise ScenarioError(f"{where}: not a Dask scheduler (its first message announces "
                                    f"{n} bytes; a Dask handshake has at most {_HANDSHAKE_MAX})")
            _recv_exactly(sock, n, deadline)
        except (TimeoutError, socket.timeout):
            raise ScenarioError(f"{where}: not a Dask scheduler (no handshake within "
                                f"{timeout_s:g} s)") from None
        except OSError as exc:
            raise ScenarioError(f"{where}: not a Dask scheduler (before its handshake: "
                                f"{exc.strerror or exc})") from None


class DaskExecutor:
    """Runs the cells on the Dask distributed scheduler at ``address`` (``tcp://HOST:PORT``).

    Args:
        address: the scheduler.
        resubmits: times a batch the scheduler gave up on (``KilledWorker``) is submitted again.
        timeout_s: bound of the connection, the handshake and each question to the scheduler.
        worker_wait_s: how long to wait for a worker when there is none (at the start, or
            when every worker left mid-sweep) before giving up.
        note: called with a line for the user (waiting for workers).
    """

    def __init__(self, address: str, resubmits: int = 3, timeout_s: float = 10.0,
                 worker_wait_s: float = 60.0, note: Note | None = None) -> None:
        host, port = check_scheduler_address(address)
        where = f"--scheduler {short(address, 200)}"
        try:
            from distributed import Client
        except ImportError as exc:
            raise ScenarioError("--scheduler needs Dask distributed: pip install 'armdyn[cluster]'") from exc
        probe_dask_server(host, port, timeout_s, where)
        try:
            self.client = Client(address, timeout=timeout_s)
        except (OSError, TimeoutError) as exc:
            raise ScenarioError(f"{where}: cannot reach a Dask scheduler "
                                f"({deterministic_text(str(exc)) or type(exc).__name__})") from None
        except Exception as exc:  # noqa: BLE001 - whatever a server that is not Dask's made it do
            raise ScenarioError(f"{where}: not a Dask scheduler ({type(exc).__name__}: "
                                f"{short(deterministic_text(str(exc)), 200)})") from None
        self.address, self.where = address, where
        self.resubmits = resubmits
        self.timeout_s = timeout_s
        self.worker_wait_s = worker_wait_s
        self.poll_s = 1.0
        try:
            info = self._identity()
            if info.get("type", "Scheduler") != "Scheduler":
                raise ScenarioError(f"{where}: a Dask {info.get('type')}, not the scheduler")
            n = self._threads(info)
            if n == 0:
                if note is not None:
                    note(f"{where}: no Dask worker has joined yet; waiting up to "
                         f"{worker_wait_s:g} s for one")
                try:
                    self.client.wait_for_workers(1, timeout=worker_wait_s)
                except TimeoutError:
                    raise ScenarioError(f"{where}: no Dask worker joined within {worker_wait_s:g} "
                                        f"s; start some: dask worker {address} --nthreads 1") from None
                n = self._threads(self._identity())
        except BaseException:
            self.client.close()
            raise
        self.workers = max(1, n)

    def _identity(self) -> dict[str, Any]:
        try:
            return dict(self.client.sync(self.client.scheduler.identity,
                                         callback_timeout=self.timeout_s))
        except Exception as exc:  # noqa: BLE001 - no answer, or the connection went away
            raise ExecutorLost(f"{self.where}: the Dask scheduler does not answer "
                               f"({type(exc).__name__})") from None

    @staticmethod
    def _threads(info: dict[str, Any]) -> int:
        return sum(int(w.get("nthreads", 1)) for w in info.get("workers", {}).values())

    def close(self) -> None:
        self.client.close(timeout=self.timeout_s)

    def run(self, cells: Sequence[Cell]) -> Iterator[Row]:
        from distributed import wait as dask_wait
        from distributed.scheduler import KilledWorker

        batches = batch(cells, self.workers)
        tries = {i: 0 for i in range(len(batches))}
        futures: dict[Any, int] = {}
        lost = ExecutorLost(f"{self.where}: the Dask scheduler was lost")
        try:
            try:
                for i, b in enumerate(batches):
                    futures[self.client.submit(run_cells, b, pure=False)] = i
            except Exception:  # noqa: BLE001 - the client is closed or lost its scheduler
                raise lost from None
            no_worker_since: float | None = None
            while futures:
                try:
                    done, _ = dask_wait(list(futures), timeout=self.poll_s,
                                        return_when="FIRST_COMPLETED")
                except TimeoutError:
                    done = set()
                except Exception:  # noqa: BLE001 - futures cancelled: the scheduler went away
                    raise lost from None
                if not done:
                    if self.client.status in ("closing", "closed"):
                        raise lost
                    if self._threads(self._identity()) == 0:
                        no_worker_since = no_worker_since or time.monotonic()
                        if time.monotonic() - no_worker_since > self.worker_wait_s:
                            raise ExecutorLost(f"{self.where}: no Dask worker left for "
                                               f"{self.worker_wait_s:g} s")
                    else:
                        no_worker_since = None
                    continue
                for f in done:
                    i = futures.pop(f)
                    if f.status == "finished":
                        yield from f.result()
                        continue
                    if f.status != "error":          # cancelled or lost: not by this sweep
                        raise lost
                    exc = f.exception()
                    if isinstance(exc, KilledWorker):
                        tries[i] += 1
                        if tries[i] > self.resubmits:
                            yield from _error_rows(batches[i], "lost with its Dask worker "
                                                               f"{tries[i]} times")
                            continue
                        try:
                            futures[self.client.submit(run_cells, batches[i], pure=False)] = i
                        except Exception:  # noqa: BLE001
                            raise lost from None
                        continue
                    # the task itself failed (e.g. armdyn not importable on the worker)
                    yield from _error_rows(batches[i], deterministic_text(
                        f"Dask task failed: {type(exc).__name__}: {exc}"))
        finally:
            for f in futures:
                f.cancel()


def executor_for(*, workers: int | None = None, scheduler: str | None = None,
                 note: Note | None = None):  # type: ignore[no-untyped-def]
    """The executor for ``--workers`` / ``--scheduler`` (see the module docstring)."""
    if scheduler is not None:
        return DaskExecutor(scheduler, note=note)
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {n}")
    return InProcess() if n == 1 else LocalPool(n, note=note)
