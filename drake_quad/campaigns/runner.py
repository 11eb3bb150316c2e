"""Run many independent simulations in parallel.

Every task is ``fn(payload) -> dict`` with ``fn`` an importable module-level
function and ``payload`` a JSON-ready dict; Drake diagrams and contexts do not
pickle, so each worker builds its own diagram (and may cache it per process).

Backends (same API, same results):

- ``workers = 0``: in this process (serial; replay, debugging).
- default: a pool of ``workers`` processes from a ``forkserver`` context
  (``spawn`` where forkserver is unavailable); pydrake is imported once in
  the fork server, workers start warm.
- ``scheduler = "local"``: a Dask ``distributed.LocalCluster`` with
  ``workers`` single-threaded worker processes; ``scheduler = "tcp://..."``:
  an existing Dask scheduler.

A task that raises is not lost: its result is ``{"index", "failure":
"exception: <type>: <message>", "traceback"}``. Results come back ordered
by ``index``; :meth:`CampaignPool.map` also hands each to ``on_result`` as
it arrives (the campaign journal appends it there).

Faults of the machinery are survived: a Dask worker that dies has its
tasks re-run elsewhere by the scheduler (a task that killed three workers
comes back as a failure row); a process-pool worker that dies breaks the
pool (BrokenProcessPool), which is rebuilt and given the unfinished
payloads again; a payload whose worker died twice while it ran is flown
alone in a fresh one-worker pool, and if its worker dies there too it gets
a failure row. A ``stop`` event (SIGINT, SIGTERM) ends :meth:`~CampaignPool.
map` within a fraction of a second (in this process, ``workers = 0``: once
the task in hand is done): the outstanding tasks are cancelled, the pool's
workers stopped, and :class:`CampaignInterrupted` is raised.

:class:`SimulationGuard` is the numerical-fault monitor: attached to a
Simulator it stops the run with a named cause (``non_finite_state``,
``diverged_position``, ``diverged_velocity``, ``diverged_attitude``) instead
of integrating garbage.
"""

from __future__ import annotations

import multiprocessing
import os
import signal
import sys
import time
import traceback
from typing import Callable

from drake_quad.checks.ranges import check_int, outside
# The guard lives with the other simulation tools; re-exported here.
from drake_quad.analysis.guard import (  # noqa: F401
    GuardLimits, SimulationGuard, advance_guarded)

# The campaign's task modules too: a worker that replaces one
# (tasks_per_worker) starts warm.
_FORKSERVER_PRELOAD = ["pydrake.all", "numpy", "scipy.linalg",
                       "drake_quad.campaigns.batching",
                       "drake_quad.campaigns.kinds"]


#: [s] how often map() looks at its stop event while it waits.
POLL_PERIOD = 0.2
#: A payload under which a process-pool worker died this many times is
#: flown alone in a fresh one-worker pool.
DEATHS_BEFORE_ALONE = 2


class CampaignInterrupted(Exception):
    """:meth:`CampaignPool.map` stopped by its ``stop`` event; ``done`` of
    ``total`` results were delivered."""

    def __init__(self, done: int, total: int):
        super().__init__(f"stopped after {done} of {total} tasks")
        self.done, self.total = done, total


def failure_result(index, failure: str, tb: str = "") -> dict:
    """The result of a task that gave no rows."""
    return {"index": index, "failure": failure, "traceback": tb}


def _safe_call(fn: Callable, payload: dict) -> dict:
    try:
        out = fn(payload)
    except Exception as e:  # recorded, not swallowed: the cause is in the row
        tb = traceback.format_exception_only(type(e), e)[-1].strip()
        return failure_result(payload.get("index"), f"exception: {tb}",
                              traceback.format_exc())
    if not isinstance(out, dict):
        return {"index": payload.get("index"),
                "failure": f"exception: task returned {type(out).__name__}"}
    out.setdefault("index", payload.get("index"))
    return out


# One core per worker: the thread pools of BLAS and of Mesa's llvmpipe (the
# render engines' software GL, one rasteriser thread per core by default,
# each render engine's threads holding a little memory of their own: a
# batch of 16 realistic missions peaked 26 MB lower on one thread; the
# images are the same on any number of threads).
ONE_CORE_ENV = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS",
                "LP_NUM_THREADS")


def _mp_context():
    # BLAS thread pools are sized when numpy loads, which happens in the
    # fork server (preload), so set them before it starts.
    for var in ONE_CORE_ENV:
        os.environ.setdefault(var, "1")
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_FORKSERVER_PRELOAD)
        return ctx
    return multiprocessing.get_context("spawn")


def _worker_init():
    # One core per worker: keep BLAS and llvmpipe from oversubscribing.
    for var in ONE_CORE_ENV:
        os.environ[var] = "1"
    # Ctrl-C reaches the whole process group: the parent stops the
    # campaign (and its workers) in order.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _stopped(stop) -> bool:
    return stop is not None and stop.is_set()


def validate_backend(workers, scheduler) -> None:
    check_int("workers", workers, 0, 256)  # 0: in this process
    if scheduler is not None and not isinstance(scheduler, str):
        raise ValueError(f"scheduler = {scheduler!r}; allowed values: None, "
                         "'local' or a Dask scheduler address")
    if scheduler is not None and scheduler != "local" and "://" not in scheduler \
            and ":" not in scheduler:
        raise ValueError(f"scheduler = {scheduler!r}; allowed values: 'local' "
                         "or an address such as tcp://host:8786")
    if scheduler is not None and workers == 0:
        raise outside("workers", workers, 1, 256,
                      note="in this process (0) there is no Dask scheduler")


class CampaignPool:
    """A pool of workers kept alive across batches (tuning runs one batch per
    SQP iteration). Use as a context manager; :meth:`map` runs a batch.

    ``tasks_per_worker``: a process-pool worker is replaced by a fresh one
    after this many tasks (None: kept), so what a task leaves behind in
    the process (a mission keeps memory after it ends) does not add up;
    Dask workers are kept (their nanny's memory limit bounds them)."""

    def __init__(self, *, workers: int = 2, scheduler: str | None = None,
                 tasks_per_worker: int | None = None):
        validate_backend(workers, scheduler)
        if tasks_per_worker is not None:
            check_int("tasks_per_worker", tasks_per_worker, 1, 10**6)
        self.workers, self.scheduler = workers, scheduler
        self.tasks_per_worker = tasks_per_worker
        self._pool = self._client = self._cluster = None

    def _new_pool(self, workers: int):
        from concurrent.futures import ProcessPoolExecutor
        return ProcessPoolExecutor(max_workers=workers,
                                   mp_context=_mp_context(),
                                   initializer=_worker_init,
                                   max_tasks_per_child=self.tasks_per_worker)

    def __enter__(self):
        if self.workers == 0:
            return self
        if self.scheduler is None:
            self._pool = self._new_pool(self.workers)
        else:
            from distributed import Client, LocalCluster
            if self.scheduler == "local":
                self._cluster = LocalCluster(
                    n_workers=self.workers, threads_per_worker=1,
                    processes=True, dashboard_address=None, silence_logs=40)
                self._client = Client(self._cluster)
            else:
                self._client = Client(self.scheduler, timeout=20)
        return self

    def __exit__(self, *exc):
        if self._pool is not None:
            self._pool.shutdown(wait=True, cancel_futures=True)
        if self._client is not None:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._pool = self._client = self._cluster = None

    def map(self, fn: Callable[[dict], dict], payloads: list[dict], *,
            progress: bool = False, desc: str = "samples",
            on_result: Callable[[dict], None] | None = None,
            stop=None) -> list[dict]:
        """Runs ``fn`` on every payload; results ordered by ``index``.

        ``on_result(result)`` is called in this process as each result
        arrives (an exception it raises stops the map and propagates);
        ``stop`` (an object with ``is_set()``, e.g. threading.Event) ends
        the map early with :class:`CampaignInterrupted`."""
        payloads = [dict(p, index=p.get("index", i))
                    for i, p in enumerate(payloads)]
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=len(payloads), desc=desc, file=sys.stderr,
                       dynamic_ncols=True)
        results = []

        def deliver(result):
            results.append(result)
            if on_result is not None:
                on_result(result)
            if bar:
                bar.update()

        try:
            if _stopped(stop):
                raise CampaignInterrupted(0, len(payloads))
            if self.workers == 0:
                for p in payloads:
                    if _stopped(stop):
                        raise CampaignInterrupted(len(results), len(payloads))
                    deliver(_safe_call(fn, p))
            elif self._pool is not None:
                self._map_pool(fn, payloads, deliver, stop)
            elif self._client is not None:
                self._map_dask(fn, payloads, deliver, stop)
            else:
                raise RuntimeError("CampaignPool.map outside its 'with' block")
        except CampaignInterrupted as e:
            e.done = len(results)
            raise
        finally:
            if bar:
                bar.close()
        return sorted(results, key=lambda r: r["index"])

    # -- process pool ------------------------------------------------------
    def _drain(self, pool, fn, payloads, deliver, stop) -> list:
        """Flies ``payloads`` on ``pool``, delivering each result; returns
        ``[(payload, was_running), ...]`` of those lost to a broken pool
        (``was_running``: on a worker when it died, as far as seen)."""
        from concurrent.futures import FIRST_COMPLETED, wait
        from concurrent.futures.process import BrokenProcessPool
        pending = {pool.submit(_safe_call, fn, p): p for p in payloads}
        running, lost = set(), []
        try:
            while pending:
                if _stopped(stop):
                    raise CampaignInterrupted(0, len(payloads))
                done, _ = wait(pending, timeout=POLL_PERIOD,
                               return_when=FIRST_COMPLETED)
                for f in done:
                    p = pending.pop(f)
                    try:
                        result = f.result()
                    except BrokenProcessPool:
                        lost.append((p, f in running))
                        continue
                    deliver(result)
                if not lost:  # the snapshot from before the break is kept
                    running = {f for f in pending if f.running()}
        except BaseException:
            for f in pending:
                f.cancel()
            self._stop_pool(pool)
            raise
        return lost

    def _stop_pool(self, pool) -> None:
        """Stops ``pool`` now: pending tasks cancelled, its worker processes
        (the ones this pool started) terminated."""
        procs = list((getattr(pool, "_processes", None) or {}).values())
        pool.shutdown(wait=False, cancel_futures=True)
        for proc in procs:
            if proc.is_alive():
                proc.terminate()
        for proc in procs:
            proc.join(5.0)
        if pool is self._pool:
            self._pool = None

    def _map_pool(self, fn, payloads, deliver, stop) -> None:
        deaths: dict = {}
        todo, alone = payloads, []
        while todo:
            lost = self._drain(self._pool, fn, todo, deliver, stop)
            todo = []
            if not lost:
                break
            # The pool is broken: a new one flies what it had not finished.
            self._pool.shutdown(wait=False)
            self._pool = self._new_pool(self.workers)
            suspects = [p for p, was_running in lost if was_running] or \
                [p for p, _ in lost]
            for p in suspects:
                deaths[p["index"]] = deaths.get(p["index"], 0) + 1
            for p, _ in lost:
                (alone if deaths.get(p["index"], 0) >= DEATHS_BEFORE_ALONE
                 else todo).append(p)
        for p in sorted(alone, key=lambda q: q["index"]):
            pool = self._new_pool(1)
            try:
                lost = self._drain(pool, fn, [p], deliver, stop)
            finally:
                pool.shutdown(wait=False)
            if lost:
                deliver(failure_result(
                    p["index"], "exception: WorkerDied: the worker process "
                    f"died while flying it ({DEATHS_BEFORE_ALONE} times in "
                    "the pool and once alone)"))

    # -- Dask ----------------------------------------------------------------
    def _map_dask(self, fn, payloads, deliver, stop) -> None:
        from distributed import as_completed
        futures = self._client.map(_safe_call, [fn] * len(payloads), payloads,
                                   pure=False)
        index_of = {f.key: p["index"] for f, p in zip(futures, payloads)}
        pending = set(futures)
        done = as_completed(futures)
        del futures
        try:
            while pending:
                if _stopped(stop):
                    raise CampaignInterrupted(0, len(payloads))
                if not done.has_ready():
                    time.sleep(POLL_PERIOD)
                    continue
                for f in done.next_batch(block=False):
                    pending.discard(f)
                    try:
                        result = f.result()
                    except Exception as e:  # KilledWorker, CancelledError
                        tb = traceback.format_exception_only(type(e), e)
                        result = failure_result(
                            index_of[f.key], f"exception: {tb[-1].strip()}")
                    f.release()
                    deliver(result)
        except BaseException:
            self._client.cancel(list(pending))
            raise


def run_tasks(fn: Callable[[dict], dict], payloads: list[dict], *,
              workers: int = 2, scheduler: str | None = None,
              progress: bool = False, desc: str = "samples") -> list[dict]:
    """Runs ``fn`` on every payload in a fresh :class:`CampaignPool`."""
    with CampaignPool(workers=workers, scheduler=scheduler) as pool:
        return pool.map(fn, payloads, progress=progress, desc=desc)


