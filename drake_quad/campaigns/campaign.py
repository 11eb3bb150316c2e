"""A Monte Carlo campaign flown into its output folder through the sample
journal (:mod:`~drake_quad.campaigns.journal`).

:func:`run_campaign` plans the tasks (batches of the campaign's batch
size, split to fit the memory available: :mod:`~drake_quad.campaigns.
memory`), records the plan, flies the tasks on a :class:`~drake_quad.
campaigns.runner.CampaignPool` and appends every task's rows to the
journal as the task finishes (the pool's ``on_result``); the outputs
(``samples.csv``, ``summary.json``/``summary.md``, the plots,
``failed/``) are then built from the journal by :func:`write_outputs`,
which also makes the partial summary of an unfinished campaign (``drake-quad
montecarlo --summarise DIR``).

A resumed campaign (``resume=True``) flies only the samples the journal
lacks, each in the task an earlier run planned for it (the same samples
together: the rows an uninterrupted run gives), and refuses a
configuration or code version other than the journal's. A stop event
(:func:`stop_on_signals`: SIGINT, SIGTERM) ends the run with the journal
consistent and the partial summary written (:class:`CampaignStopped`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import pathlib
import shlex
import shutil
import signal
import tempfile
import threading

import numpy as np

from drake_quad.campaigns.batching import batch_payloads, batch_task
from drake_quad.campaigns.journal import Journal, JournalWriteError, code_version
from drake_quad.campaigns.kinds import sample_task
from drake_quad.campaigns.mc_schema import (
    MonteCarloConfig, batch_size, config_to_dict, montecarlo_from_dict)
from drake_quad.campaigns.memory import fit_batch_size, memory_available_mb
from drake_quad.campaigns.report import (
    plot_campaign, summarize, summary_markdown, write_failed_scenarios,
    write_rows_csv)
from drake_quad.campaigns.runner import CampaignInterrupted, CampaignPool
from drake_quad.campaigns.sampling import fault_names, sample_seed

#: The files :func:`write_outputs` builds from the journal.
OUTPUTS = ("samples.csv", "summary.json", "summary.md", "config.json",
           "histograms.png", "landing_scatter.png")


class CampaignStopped(Exception):
    """The campaign stopped before every sample finished (a signal, or a
    journal append that failed: ``cause``); the journal holds every row
    finished so far and the partial summary is written (``summary``, None
    when it could not be)."""

    def __init__(self, message: str, *, summary=None, cause=None,
                 signum=None):
        super().__init__(message)
        self.summary, self.cause, self.signum = summary, cause, signum


def resolved_config(config: MonteCarloConfig, *,
                    single: bool = False) -> MonteCarloConfig:
    """``config`` with its batch size resolved (the kind's default, or 1
    with ``single``; None for a kind without a batch path)."""
    size = batch_size(config)
    if size is not None and single:
        size = 1
    return dataclasses.replace(config, batch_size=size)


def _batched(config: MonteCarloConfig) -> bool:
    return config.batch_size is not None and config.batch_size > 1


def _target(config: MonteCarloConfig, journal: Journal | None,
            indices) -> list:
    if config.kind == "faults":
        return list(range(len(fault_names(config))))
    if indices is None and (journal is None or not journal.plans):
        indices = range(config.n)
    target = set(indices or ())
    if journal is not None:
        target |= journal.planned()
    return sorted(target)


def _split(task: tuple, size: int) -> list:
    k = -(-len(task) // size)
    return [tuple(int(i) for i in part) for part in np.array_split(task, k)]


def plan_tasks(config: MonteCarloConfig, journal: Journal, target: list, *,
               workers: int, size: int) -> tuple[list, list]:
    """(tasks to fly, tasks not planned before) for the target samples the
    journal lacks: a sample an earlier run planned flies in its task again
    (unless the task is larger than ``size``: then it is split), the
    others in new batches of at most ``size`` samples, spread over the
    workers as :func:`~drake_quad.campaigns.batching.batch_payloads`
    spreads them."""
    missing = [i for i in target if i not in journal.rows]
    task_of = journal.task_of()
    tasks, new, seen = [], [], set()
    for i in missing:
        t = task_of.get(i)
        if t is None or t in seen:
            continue
        seen.add(t)
        parts = [t] if len(t) <= size else _split(t, size)
        tasks.extend(parts)
        if len(parts) > 1:
            new.extend(parts)
    fresh = [i for i in missing if i not in task_of]
    if fresh and _batched(config):
        payloads = [{"config": None, "index": i, "seed": 0} for i in fresh]
        capped = dataclasses.replace(config, batch_size=size)
        fresh_tasks = [tuple(p["index"] for p in b["samples"])
                       for b in batch_payloads(capped, payloads,
                                               workers=workers)]
    else:
        fresh_tasks = [(i,) for i in fresh]
    tasks.extend(fresh_tasks)
    new.extend(fresh_tasks)
    return sorted(tasks), new


def _payloads(config: MonteCarloConfig, tasks: list) -> tuple:
    """(task function, payloads) of the tasks."""
    data = config_to_dict(config)
    seed = config.seed
    if _batched(config):
        return batch_task, [
            {"config": data, "index": k,
             "samples": [{"index": i, "seed": sample_seed(seed, i)}
                         for i in t]} for k, t in enumerate(tasks)]
    if config.kind == "faults":
        names = fault_names(config)
        return sample_task, [{"config": data, "index": t[0], "seed": 0,
                              "fault": names[t[0]]} for t in tasks]
    return sample_task, [{"config": data, "index": t[0],
                          "seed": sample_seed(seed, t[0])} for t in tasks]


def replay_command(source, config: MonteCarloConfig, index: int) -> str:
    """The command that re-flies sample ``index`` alone."""
    return (f"drake-quad montecarlo {shlex.quote(str(source or '<file>'))} "
            f"--replay-index {index}")


def _rows_of(config, result, tasks, source) -> list:
    """The journal rows of one task result (a row, batch rows, or a
    failure for each of the task's samples)."""
    if _batched(config):
        task = tasks[result["index"]]
        rows = result.get("rows") or [
            {"index": i, "failure": result.get("failure", "batch failed"),
             "traceback": result.get("traceback", "")} for i in task]
    else:
        rows = [result]
    out = []
    for r in rows:
        i = int(r["index"])
        if config.kind == "faults":
            r.setdefault("seed", 0)
            r.setdefault("fault", fault_names(config)[i])
        else:
            r.setdefault("seed", sample_seed(config.seed, i))
        if r.get("failure") and not r.get("outcome"):
            r["outcome"], r["failure_reason"] = "error", r["failure"]
        if r.get("outcome") == "error":
            r["replay"] = replay_command(source, config, i)
        out.append(r)
    return out


def resume_command(source, out, scheduler=None) -> str:
    cmd = (f"drake-quad montecarlo {shlex.quote(str(source or '<file>'))} "
           f"--out {shlex.quote(str(out))} --resume")
    return cmd + (f" --scheduler {shlex.quote(scheduler)}" if scheduler
                  else "")


def _open_journal(out: pathlib.Path, data: dict, *, resume: bool,
                  source) -> Journal:
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    if Journal.exists(out):
        if not resume:
            rows = len(Journal.read(out).rows)
            raise ValueError(
                f"--out {out}: holds the journal of a campaign ({rows} "
                "samples); --resume continues it, or choose another --out")
        journal = Journal.open(out)
        try:
            journal.check_resumable(data, code_version())
        except ValueError:
            journal.close()
            raise
        return journal
    if out.is_dir() and any(out.iterdir()):
        raise ValueError(f"--out {out}: a folder with files but no campaign "
                         "journal; choose an empty or new folder")
    return Journal.create(out, config_data=data, source=source)


def run_campaign(config: MonteCarloConfig, out, *, workers: int,
                 scheduler: str | None = None, single: bool = False,
                 indices=None, resume: bool = False, source=None,
                 progress: bool = False, stop=None, log=print) -> dict:
    """Flies the campaign's samples ``indices`` (None: ``range(config.n)``,
    or with ``resume`` only what the journal planned; with ``resume`` the
    journal's planned samples are always added) that the journal in
    ``out`` lacks,
    and returns the summary :func:`write_outputs` wrote. Raises
    :class:`CampaignStopped` if ``stop`` is set or the journal cannot be
    appended to."""
    out = pathlib.Path(out)
    config = resolved_config(config, single=single)
    data = config_to_dict(config)
    how = resume_command(source, out, scheduler)
    try:
        journal = _open_journal(out, data, resume=resume, source=source)
    except JournalWriteError as e:
        raise CampaignStopped(f"{e.strerror}", cause=e) from None
    try:
        target = _target(config, journal, indices)
        cap = fit_batch_size(config, config.batch_size or 1, workers=workers,
                             available=memory_available_mb(), log=log)
        tasks, new = plan_tasks(config, journal, target, workers=workers,
                                size=cap)
        done = sum(i in journal.rows for i in target)
        if resume and done:
            log(f"[montecarlo] resuming {out}: {done} of {len(target)} "
                f"samples in the journal, {len(target) - done} to fly")
        fn, payloads = _payloads(config, tasks)

        def on_result(result):
            journal.append_rows(_rows_of(config, result, tasks, source))

        try:
            if new:
                journal.append_plan(new, workers=workers,
                                    scheduler=scheduler, batch_size=cap)
            if payloads:
                with CampaignPool(workers=workers, scheduler=scheduler,
                                  tasks_per_worker=_tasks_per_worker(
                                      config)) as pool:
                    pool.map(fn, payloads, progress=progress,
                             desc="montecarlo", on_result=on_result,
                             stop=stop)
        except CampaignInterrupted:
            signum = getattr(stop, "signum", None)
            name = signal.Signals(signum).name if signum else "a stop"
            msg = (f"stopped by {name} with {len(journal.rows)} of "
                   f"{len(target)} samples in the journal {journal.path}; "
                   f"resume with: {how}")
            raise CampaignStopped(msg, summary=_partial_summary(out, log),
                                  signum=signum) from None
        except JournalWriteError as e:
            msg = f"{e.strerror}; free some space and resume with: {how}"
            raise CampaignStopped(msg, summary=_partial_summary(out, log),
                                  cause=e) from None
    finally:
        journal.close()
    return write_outputs(out)


def _tasks_per_worker(config: MonteCarloConfig):
    """A mission keeps memory in its process after it ends (about 9 MB on
    the flat field and 45 MB on the realistic one, per mission flown):
    every mission task gets a fresh worker, so a worker holds one batch
    at a time (campaigns.memory estimates that)."""
    return None if config.kind == "landing" else 1


def _partial_summary(out, log):
    try:
        return write_outputs(out)
    except OSError as e:
        log(f"[montecarlo] the partial summary could not be written: {e}")
        return None


def _replace_into(tmp: pathlib.Path, out: pathlib.Path) -> None:
    """Moves every file of ``tmp`` to the same place under ``out`` (each
    an atomic rename), then removes ``tmp``."""
    for path in sorted(tmp.rglob("*")):
        if path.is_file():
            dest = out / path.relative_to(tmp)
            dest.parent.mkdir(parents=True, exist_ok=True)
            os.replace(path, dest)
    shutil.rmtree(tmp, ignore_errors=True)


def jsonable(v):
    """``v`` as strict JSON data (numpy to Python, NaN and infinities to
    null)."""
    if isinstance(v, dict):
        return {k: jsonable(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [jsonable(x) for x in v]
    if hasattr(v, "item"):
        v = v.item()
    if isinstance(v, float) and not math.isfinite(v):
        return None
    return v


def write_outputs(folder) -> dict:
    """Builds ``samples.csv``, ``summary.json``/``summary.md``,
    ``config.json``, the plots and ``failed/`` of ``folder`` from its
    journal (each file replaced atomically); returns the summary. A
    campaign not finished gets a partial summary (``journal.complete``
    false)."""
    folder = pathlib.Path(folder)
    journal = Journal.read(folder)
    config = montecarlo_from_dict(journal.header["config"])
    rows = journal.sorted_rows()
    planned = journal.planned() | set(journal.rows)
    missing = sorted(planned - set(journal.rows))
    plan = journal.plans[-1] if journal.plans else {}
    info = {"rows": len(rows), "planned": len(planned),
            "missing": len(missing), "complete": not missing,
            "config_hash": journal.header["config_hash"],
            "code_version": journal.header["code_version"],
            "source": journal.header.get("source")}
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=".outputs-", dir=folder))
    try:
        if rows:
            summary = summarize(config, rows)
        else:
            summary = {"description": config.description,
                       "kind": config.kind, "samples": 0}
        summary["journal"] = info
        summary["backend"] = {k: plan.get(k) for k in
                              ("workers", "scheduler", "batch_size")}
        summary["errors"] = [
            {"index": r["index"], "seed": r.get("seed"),
             "failure": r.get("failure_reason"), "replay": r.get("replay")}
            for r in rows if r.get("outcome") == "error"]
        if not info["complete"]:
            summary["journal"]["resume"] = resume_command(
                info["source"], folder)
        if rows:
            summary["failed_scenarios"] = write_failed_scenarios(
                config, rows, tmp)
            for r in rows:
                if r.get("outcome") == "error" and r.get("traceback"):
                    (tmp / "failed").mkdir(exist_ok=True)
                    (tmp / "failed" / f"{r['index']:04d}_seed{r['seed']}"
                     "_error.txt").write_text(
                        f"{r.get('replay', '')}\n\n{r['traceback']}")
            write_rows_csv(rows, tmp / "samples.csv")
            plot_campaign(config, rows, tmp)
        (tmp / "config.json").write_text(json.dumps(
            journal.header["config"], indent=2))
        (tmp / "summary.json").write_text(
            json.dumps(jsonable(summary), indent=2))
        (tmp / "summary.md").write_text(summary_markdown(summary))
        _replace_into(tmp, folder)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    return summary


@contextlib.contextmanager
def stop_on_signals(signals=(signal.SIGINT, signal.SIGTERM)):
    """Yields a stop event that SIGINT and SIGTERM set (its ``signum``: the
    signal), so a campaign stops in order; a second signal gets the
    previous handler (Ctrl-C twice stops at once), and the previous
    handlers come back at the end. (Only in the main thread; elsewhere the
    event is never set.)"""
    stop = threading.Event()
    stop.signum = None

    def handler(signum, frame):
        stop.signum = signum
        stop.set()
        # A second signal acts as it did before (Ctrl-C twice: at once).
        signal.signal(signum, old[signum])

    if threading.current_thread() is not threading.main_thread():
        yield stop
        return
    old = {}
    for s in signals:
        old[s] = signal.signal(s, handler)
    try:
        yield stop
    finally:
        for s, h in old.items():
            signal.signal(s, h)


__all__ = ["CampaignStopped", "OUTPUTS", "plan_tasks", "replay_command",
           "jsonable", "resolved_config", "resume_command", "run_campaign",
           "stop_on_signals", "write_outputs"]
