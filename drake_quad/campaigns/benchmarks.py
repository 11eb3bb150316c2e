"""``drake-quad bench`` rows of the campaigns: the 2-worker speed-up of a
fixed small Monte Carlo campaign (target >= 1.9x, issue 7) and the time per
sample. Both runs include starting their worker pool."""

from __future__ import annotations

import os
import time

# A fixed campaign: short retrieval landings in light Dryden turbulence.
_CAMPAIGN = {"description": "bench", "kind": "landing", "seed": 7,
             "duration": 10.0, "transfer_time": 2.0, "landing_start": 2.0,
             "landing_beta": 2.0, "landing_c": 4.0,
             "position_error_max": 1.5,
             "wind": {"dryden": {"enabled": True}}}


def _time_campaign(n: int, workers: int) -> float:
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.runner import run_tasks
    config = mc.montecarlo_from_dict(dict(_CAMPAIGN, n=n))
    start = time.perf_counter()
    rows = run_tasks(mc.sample_task, mc.campaign_payloads(config),
                     workers=workers)
    wall = time.perf_counter() - start
    bad = [r for r in rows if r.get("failure")]
    if bad:
        raise RuntimeError(f"benchmark campaign failed: {bad[0]['failure']}")
    return wall


def bench_rows(quick: bool) -> list[dict]:
    n = 8 if quick else 24
    t1 = _time_campaign(n, 1)
    t2 = _time_campaign(n, 2)
    cores = os.cpu_count()
    note = (f"{n} landing samples (10 s simulated, Dryden + thesis wind), "
            f"process pool (forkserver), pool start-up included; "
            f"{cores} CPU cores; other load on the machine lowers it")
    return [
        {"name": "campaigns: 2-worker speed-up of a fixed Monte Carlo",
         "value": t1 / t2, "unit": "x", "target": ">= 1.9", "note": note},
        {"name": "campaigns: wall time per landing sample (1 worker)",
         "value": t1 / n, "unit": "s", "target": None, "note": note},
    ]


if __name__ == "__main__":
    import json
    import sys
    print(json.dumps(bench_rows("--quick" in sys.argv), indent=2))
