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
"exception: <type>: <message>"}``. Results come back ordered by ``index``.

:class:`SimulationGuard` is the numerical-fault monitor: attached to a
Simulator it stops the run with a named cause (``non_finite_state``,
``diverged_position``, ``diverged_velocity``, ``diverged_attitude``) instead
of integrating garbage.
"""

from __future__ import annotations

import multiprocessing
import os
import sys
import traceback
from typing import Callable

from drake_quad.checks.ranges import check_int, outside
# The guard lives with the other simulation tools; re-exported here.
from drake_quad.analysis.guard import (  # noqa: F401
    GuardLimits, SimulationGuard, advance_guarded)

_FORKSERVER_PRELOAD = ["pydrake.all", "numpy", "scipy.linalg"]


def _safe_call(fn: Callable, payload: dict) -> dict:
    try:
        out = fn(payload)
    except Exception as e:  # recorded, not swallowed: the cause is in the row
        tb = traceback.format_exception_only(type(e), e)[-1].strip()
        return {"index": payload.get("index"), "failure": f"exception: {tb}"}
    if not isinstance(out, dict):
        return {"index": payload.get("index"),
                "failure": f"exception: task returned {type(out).__name__}"}
    out.setdefault("index", payload.get("index"))
    return out


def _mp_context():
    # One core per worker: BLAS thread pools are sized when numpy loads,
    # which happens in the fork server (preload), so set it before it starts.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ.setdefault(var, "1")
    methods = multiprocessing.get_all_start_methods()
    if "forkserver" in methods:
        ctx = multiprocessing.get_context("forkserver")
        ctx.set_forkserver_preload(_FORKSERVER_PRELOAD)
        return ctx
    return multiprocessing.get_context("spawn")


def _worker_init():
    # One core per worker: keep BLAS from oversubscribing.
    for var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = "1"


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
    SQP iteration). Use as a context manager; :meth:`map` runs a batch."""

    def __init__(self, *, workers: int = 2, scheduler: str | None = None):
        validate_backend(workers, scheduler)
        self.workers, self.scheduler = workers, scheduler
        self._pool = self._client = self._cluster = None

    def __enter__(self):
        if self.workers == 0:
            return self
        if self.scheduler is None:
            from concurrent.futures import ProcessPoolExecutor
            self._pool = ProcessPoolExecutor(
                max_workers=self.workers, mp_context=_mp_context(),
                initializer=_worker_init)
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
            progress: bool = False, desc: str = "samples") -> list[dict]:
        """Runs ``fn`` on every payload; results ordered by ``index``."""
        payloads = [dict(p, index=p.get("index", i))
                    for i, p in enumerate(payloads)]
        bar = None
        if progress:
            from tqdm import tqdm
            bar = tqdm(total=len(payloads), desc=desc, file=sys.stderr,
                       dynamic_ncols=True)
        results = []
        try:
            if self.workers == 0:
                for p in payloads:
                    results.append(_safe_call(fn, p))
                    if bar:
                        bar.update()
            elif self._pool is not None:
                from concurrent.futures import as_completed
                futures = [self._pool.submit(_safe_call, fn, p)
                           for p in payloads]
                for f in as_completed(futures):
                    results.append(f.result())
                    if bar:
                        bar.update()
            elif self._client is not None:
                from distributed import as_completed
                futures = self._client.map(
                    _safe_call, [fn] * len(payloads), payloads, pure=False)
                for f in as_completed(futures):
                    results.append(f.result())
                    if bar:
                        bar.update()
            else:
                raise RuntimeError("CampaignPool.map outside its 'with' block")
        finally:
            if bar:
                bar.close()
        return sorted(results, key=lambda r: r["index"])


def run_tasks(fn: Callable[[dict], dict], payloads: list[dict], *,
              workers: int = 2, scheduler: str | None = None,
              progress: bool = False, desc: str = "samples") -> list[dict]:
    """Runs ``fn`` on every payload in a fresh :class:`CampaignPool`."""
    with CampaignPool(workers=workers, scheduler=scheduler) as pool:
        return pool.map(fn, payloads, progress=progress, desc=desc)


