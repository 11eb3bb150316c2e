"""Campaign samples flown in batches: one batched diagram per batch
(landing kind: the landing loop at width n, kinds.run_landing_batch;
mission and faults kinds: the mission at width n, mission.fly,
kinds.run_mission_batch and run_fault_batch), the batches spread over the
workers.

:func:`batch_size_of` is the campaign's batch size (None: the kind has no
batch path, every sample flies alone); :func:`batch_payloads` groups the
sample payloads, :func:`batch_task` flies one batch in a worker and
:func:`batch_rows` puts the rows back in sample order.

A batch that raises is flown again one sample at a time (each a batch of
one), so only the sample that raises becomes an ``error`` row (its
exception and traceback); the other samples keep their rows.
"""

from __future__ import annotations

import traceback

import numpy as np

from drake_quad.campaigns.kinds import (
    run_fault_batch, run_landing_batch, run_mission_batch)
from drake_quad.campaigns.mc_schema import (
    MonteCarloConfig, batch_size, montecarlo_from_dict)
from drake_quad.campaigns.sampling import draw_sample, fault_names

# The batched path of each kind that has one.
_RUN_BATCH = {"landing": run_landing_batch, "mission": run_mission_batch,
              "faults": run_fault_batch}


def batch_size_of(config: MonteCarloConfig) -> int | None:
    """The most samples one batch flies (the campaign's ``batch_size``, or
    its kind's default); None for a kind without a batch path or
    a size of 1 (every sample alone)."""
    size = batch_size(config)
    return size if size is not None and size > 1 else None


def batch_payloads(config: MonteCarloConfig, payloads: list, *,
                   workers: int = 1) -> list:
    """The sample ``payloads`` (campaign_payloads) grouped into batch
    payloads of at most the kind's batch size, as many batches for every
    worker (a multiple of the workers, up to one sample each), sizes as
    even as possible: ``{"config", "index": batch number, "samples":
    [{"index", "seed"}, ...]}``."""
    n = len(payloads)
    if n == 0:
        return []
    w = min(max(workers, 1), n)
    k = -(-n // batch_size(config))
    k = min(-(-k // w) * w, n)
    bounds = np.linspace(0, n, k + 1).round().astype(int)
    return [{"config": payloads[0]["config"], "index": b,
             "samples": [{"index": p["index"], "seed": p["seed"]}
                         for p in payloads[bounds[b]:bounds[b + 1]]]}
            for b in range(k)]


def batch_task(payload: dict) -> dict:
    """Worker entry point of a batch payload (:func:`batch_payloads`):
    ``{"index": batch number, "rows": [row, ...]}``, each row with its
    sample's ``index``."""
    config = montecarlo_from_dict(payload["config"])
    samples = payload["samples"]
    run = _RUN_BATCH[config.kind]
    items = [_item(config, p) for p in samples]
    try:
        rows = run(config, items)
    except Exception:
        if len(samples) == 1:
            raise
        # One of them raises: each alone, so the others keep their rows.
        rows = [_alone(run, config, p, item)
                for p, item in zip(samples, items)]
    for p, r in zip(samples, rows):
        r["index"] = p["index"]
    return {"index": payload["index"], "rows": rows}


def _item(config, p):
    """What the kind's batch path flies for sample payload ``p``: its drawn
    sample, or (faults) the name of its fault."""
    if config.kind == "faults":
        return fault_names(config)[p["index"]]
    return draw_sample(config, p["seed"])


def _alone(run, config, p, item) -> dict:
    try:
        return run(config, [item])[0]
    except Exception as e:
        return error_row(p, e)


def error_row(sample: dict, e: BaseException) -> dict:
    """The ``error`` row of a sample whose flight raised ``e`` (in an
    ``except`` block: its traceback)."""
    msg = traceback.format_exception_only(type(e), e)[-1].strip()
    return {"index": sample["index"], "seed": sample["seed"],
            "outcome": "error", "failure_reason": f"exception: {msg}",
            "failure": f"exception: {msg}",
            "traceback": traceback.format_exc()}


def batch_rows(batches: list, results: list) -> list:
    """The sample rows of :func:`batch_task` results, in sample order; a
    batch that failed gives each of its samples the failure."""
    rows = []
    for b, res in zip(batches, results):
        if "rows" in res:
            rows.extend(res["rows"])
            continue
        for p in b["samples"]:
            rows.append({"index": p["index"], "seed": p["seed"],
                         "failure": res.get("failure", "batch failed"),
                         "traceback": res.get("traceback", "")})
    return sorted(rows, key=lambda r: r["index"])


__all__ = ["batch_payloads", "batch_rows", "batch_size_of", "batch_task",
           "error_row"]
