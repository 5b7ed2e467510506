"""Where a sweep's cells run: this process, a local process pool, or a Dask distributed cluster.

Every executor takes cells and yields one row per cell (:func:`armdyn.experiments.sweep.run_cell`
runs it, whichever process it is in), in the order the rows arrive. Cells go out in batches
(:func:`armdyn.experiments.sweep.batch`) so a short run does not pay a task's overhead alone;
workers live for the whole sweep, so imports and compiled kernels are paid once per worker.

- :class:`InProcess`: ``workers=1``.
- :class:`LocalPool`: ``workers`` processes (forked from a fork server that has imported the
  run path; as with any non-fork start method, a script that calls :func:`run_sweep` runs its
  top level under ``if __name__ == "__main__":``); if a worker process dies, the
  pool is restarted and the batches that had not come back are run again.
- :class:`DaskExecutor`: ``scheduler="tcp://HOST:PORT"`` (the ``armdyn[cluster]`` extra:
  ``dask[distributed]``, imported only here). Batches are submitted as impure tasks; when a
  worker is lost the scheduler reruns its tasks elsewhere; a batch that the scheduler gives up
  on (``KilledWorker``) is submitted again, up to ``resubmits`` times, before its cells become
  rows with an error. Workers need armdyn importable (the same version); start them with one
  thread each (``dask worker tcp://HOST:PORT --nthreads 1 --nworkers N``): the kernels hold
  the GIL.
"""

from __future__ import annotations

import multiprocessing as mp
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from typing import Any

from armdyn.errors import ScenarioError
from armdyn.experiments.sweep import COLUMNS, Cell, batch, default_workers, run_cells

__all__ = ["DaskExecutor", "InProcess", "LocalPool", "executor_for"]

Row = dict[str, Any]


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


_PRELOAD = ("armdyn.experiments.build", "armdyn.experiments.run", "armdyn.experiments.sweep",
            "armdyn.sim")


def _warm() -> None:
    """Worker initialiser: import the run path once, before the first cell."""
    import armdyn.experiments.build  # noqa: F401
    import armdyn.experiments.run  # noqa: F401
    import armdyn.sim  # noqa: F401


class LocalPool:
    """``workers`` local processes that live for the whole sweep."""

    def __init__(self, workers: int, restarts: int = 3) -> None:
        self.workers = workers
        self.restarts = restarts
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
                                             initializer=_warm)
        return self._pool

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
            self._pool = None

    def run(self, cells: Sequence[Cell]) -> Iterator[Row]:
        pending = batch(cells, self.workers)
        restarts = 0
        while pending:
            pool = self._get_pool()
            futures = {pool.submit(run_cells, b): i for i, b in enumerate(pending)}
            finished: set[int] = set()
            broken = False
            live = set(futures)
            while live:
                done, live = wait(live, return_when=FIRST_COMPLETED)
                for f in done:
                    try:
                        rows = f.result()
                    except BrokenProcessPool:
                        broken = True
                        continue
                    finished.add(futures[f])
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


class DaskExecutor:
    """Runs the cells on the Dask distributed scheduler at ``address``."""

    def __init__(self, address: str, resubmits: int = 3, timeout_s: float = 10.0) -> None:
        try:
            from distributed import Client
        except ImportError as exc:
            raise ScenarioError("--scheduler needs Dask distributed: pip install 'armdyn[cluster]'") from exc
        try:
            self.client = Client(address, timeout=timeout_s)
        except (OSError, TimeoutError) as exc:
            raise ScenarioError(f"--scheduler {address}: cannot reach a Dask scheduler "
                                f"({' '.join(str(exc).split())})") from exc
        self.address = address
        self.resubmits = resubmits
        try:
            info = self.client.scheduler_info(n_workers=-1)   # newer distributed lists them all
        except TypeError:
            info = self.client.scheduler_info()
        n = sum(w.get("nthreads", 1) for w in info["workers"].values())
        self.workers = max(1, n)

    def close(self) -> None:
        self.client.close()

    def run(self, cells: Sequence[Cell]) -> Iterator[Row]:
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        batches = batch(cells, self.workers)
        tries = {i: 0 for i in range(len(batches))}
        futures = {}
        for i, b in enumerate(batches):
            futures[self.client.submit(run_cells, b, pure=False)] = i
        ac = as_completed(list(futures))
        try:
            for f in ac:
                i = futures.pop(f)
                try:
                    rows = f.result()
                except KilledWorker:
                    tries[i] += 1
                    if tries[i] > self.resubmits:
                        yield from _error_rows(batches[i], "lost with its Dask worker "
                                                           f"{tries[i]} times")
                        continue
                    nf = self.client.submit(run_cells, batches[i], pure=False)
                    futures[nf] = i
                    ac.add(nf)
                    continue
                except Exception as exc:  # the task itself failed (e.g. armdyn not on the worker)
                    yield from _error_rows(batches[i], " ".join(
                        f"Dask task failed: {type(exc).__name__}: {exc}".split()))
                    continue
                yield from rows
        finally:
            for f in futures:
                f.cancel()


def executor_for(*, workers: int | None = None, scheduler: str | None = None):  # type: ignore[no-untyped-def]
    """The executor for ``--workers`` / ``--scheduler`` (see the module docstring)."""
    if scheduler:
        return DaskExecutor(scheduler)
    n = default_workers() if workers is None else int(workers)
    if n < 1:
        raise ScenarioError(f"--workers: must be >= 1, got {n}")
    return InProcess() if n == 1 else LocalPool(n)
