"""``drake-quad bench`` rows of the campaigns: the 2-worker speed-up of a
fixed small Monte Carlo campaign (target >= 1.9x) and the time per
sample, the landing-campaign throughput of the batched path, and
the whole-mission rows of :mod:`~drake_quad.campaigns.mission_benchmarks`
(the peak memory of a worker's batch of realistic missions among them).
Each pool is started and warmed (one sample per worker, so every worker has
imported the package) before the campaign is timed; the start-up cost is
reported in its own row."""

from __future__ import annotations

import os
import time


from drake_quad.campaigns.mission_benchmarks import (
    batch_memory_rows, flat_mission_rows, mission_campaign_rows)

# A fixed campaign: short retrieval landings in light Dryden turbulence.
_CAMPAIGN = {"description": "bench", "kind": "landing", "seed": 7,
             "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                          "faults": {"turbulence": {}}},
             "draws": {"position_error_max": 1.5},
             "landing": {"duration": 10.0, "transfer_time": 2.0,
                         "descent_start": 2.0}}


def _time_campaign(n: int, workers: int) -> tuple[float, float]:
    """(start-up + warm-up wall time, campaign wall time) [s]."""
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.runner import CampaignPool
    config = mc.montecarlo_from_dict(dict(_CAMPAIGN, n=n + workers))
    payloads = mc.campaign_payloads(config)
    start = time.perf_counter()
    with CampaignPool(workers=workers) as pool:
        pool.map(mc.sample_task, payloads[n:])  # warm-up: one per worker
        warm = time.perf_counter()
        rows = pool.map(mc.sample_task, payloads[:n])
        end = time.perf_counter()
    bad = [r for r in rows if r.get("failure")]
    if bad:
        raise RuntimeError(f"benchmark campaign failed: {bad[0]['failure']}")
    return warm - start, end - warm


def bench_rows(quick: bool) -> list[dict]:
    n = 8 if quick else 64
    s1, t1 = _time_campaign(n, 1)
    s2, t2 = _time_campaign(n, 2)
    cores = os.cpu_count()
    note = (f"{n} landing samples (10 s simulated, Dryden + thesis wind), "
            f"process pool (forkserver) started and warmed before timing; "
            f"{cores} CPU cores; other load on the machine lowers it")
    return batch_throughput_rows(quick) + [
        {"name": "campaigns: 2-worker speed-up of a fixed Monte Carlo",
         "value": t1 / t2, "unit": "x", "target": ">= 1.9", "note": note},
        {"name": "campaigns: wall time per landing sample (1 worker)",
         "value": t1 / n, "unit": "s", "target": None, "note": note},
        {"name": "campaigns: pool start-up + warm-up (2 workers)",
         "value": s2, "unit": "s", "target": None,
         "note": "forkserver with pydrake preloaded; first sample per worker "
                 "imports drake_quad"},
    ] + flat_mission_rows(quick) + mission_campaign_rows(quick) + \
        batch_memory_rows(quick)


# Batch sizes of the landing-campaign throughput rows.
BATCH_SIZES = (1, 16, 64, 256)


def _landing_throughput(config, samples, batch: bool) -> tuple:
    """(sample-seconds simulated, process CPU seconds, wall seconds) of
    ``samples`` flown as one batch or one by one (single loop)."""
    from drake_quad.campaigns.kinds import (
        run_landing_batch, run_landing_sample)
    wall, cpu = time.perf_counter(), time.process_time()
    rows = (run_landing_batch(config, samples) if batch
            else [run_landing_sample(config, s) for s in samples])
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return sum(r["sim_time"] for r in rows), cpu, wall


def batch_throughput_rows(quick: bool) -> list[dict]:
    """Landing-campaign throughput, sample-seconds simulated per CPU
    second of this (single-threaded) process, i.e. per core: the single
    loop and batches of :data:`BATCH_SIZES`, in one run, on the samples of
    ``drake_quad/scenarios/mc_landing_dryden_light_imu_aided.yaml`` (base seed 6007; a sample flies until
    0.5 s after touchdown, about 16 s). Wall-clock figures are in the
    notes (other load on the machine lowers them, not the CPU figures)."""
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.scenario.catalog import scenario_file
    config = mc.load_montecarlo(
        scenario_file("mc_landing_dryden_light_imu_aided"))
    samples = [mc.draw_sample(config, mc.sample_seed(6007, i))
               for i in range(max(BATCH_SIZES))]
    n_single = 2 if quick else 8
    sim, cpu, wall = _landing_throughput(config, samples[:n_single], False)
    single = sim / cpu
    rows = [{"name": "campaigns: landing throughput, single loop",
             "value": single, "unit": "x real time per core",
             "target": None,
             "note": f"{n_single} samples one by one; {sim:.0f} sample-s "
                     f"in {cpu:.2f} s CPU ({sim / wall:.0f}x wall)"}]
    for n in BATCH_SIZES:
        sim, cpu, wall = _landing_throughput(config, samples[:n], True)
        rows.append({
            "name": f"campaigns: landing throughput, batch of {n}",
            "value": sim / cpu, "unit": "x real time per core",
            "target": ">= 300" if n >= 64 else None,
            "note": f"{sim:.0f} sample-s in {cpu:.2f} s CPU "
                    f"({sim / wall:.0f}x wall); {sim / cpu / single:.1f}x "
                    f"the single loop in the same run"})
    return rows


if __name__ == "__main__":
    import json
    import sys
    print(json.dumps(bench_rows("--quick" in sys.argv), indent=2))
