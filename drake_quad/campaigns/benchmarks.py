"""``drake-quad bench`` rows of the campaigns: the 2-worker speed-up of a
fixed small Monte Carlo campaign (target >= 1.9x, issue 7) and the time per
sample, and the wall time of 40 whole short missions under light Dryden
with the camera in the loop (diagrams/mc_mission_dryden.yaml, 2 workers;
target: 300 in <= 10 min, issue 13). Each pool is started and warmed (one sample per worker, so every
worker has imported the package) before the campaign is timed; the
start-up cost is reported in its own row."""

from __future__ import annotations

import dataclasses
import os
import pathlib
import time

import numpy as np

from drake_quad.vision.field import FieldConfig
from drake_quad.vision.frame_cost import camera_frame_cost

# A fixed campaign: short retrieval landings in light Dryden turbulence.
_CAMPAIGN = {"description": "bench", "kind": "landing", "seed": 7,
             "duration": 10.0, "transfer_time": 2.0, "landing_start": 2.0,
             "landing_beta": 2.0, "landing_c": 4.0,
             "position_error_max": 1.5,
             "wind": {"dryden": {"enabled": True}}}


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


_MISSION_YAML = (pathlib.Path(__file__).resolve().parents[2] / "diagrams"
                 / "mc_mission_dryden.yaml")


def mission_campaign_rows(quick: bool) -> list[dict]:
    """Whole-mission campaign: 40 (``quick``: 4) samples of
    mc_mission_dryden on 2 workers, timed after a warm-up mission per
    worker; 300 missions extrapolated linearly."""
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.runner import CampaignPool
    n, workers = (4 if quick else 40), 2
    config = dataclasses.replace(mc.load_montecarlo(_MISSION_YAML),
                                 n=n + workers, workers=workers)
    payloads = mc.campaign_payloads(config)
    with CampaignPool(workers=workers) as pool:
        pool.map(mc.sample_task, payloads[n:])  # warm-up: one per worker
        start = time.perf_counter()
        rows = pool.map(mc.sample_task, payloads[:n])
        wall = time.perf_counter() - start
    bad = [r for r in rows if r.get("failure")]
    if bad:
        raise RuntimeError(f"mission benchmark failed: {bad[0]['failure']}")
    sim = sum(r["sim_time"] for r in rows)
    ok = sum(r["outcome"] == "success" for r in rows)
    note = (f"{n} short missions of {_MISSION_YAML.name} (seed "
            f"{config.seed}, {config.mission_integrator}), {workers} "
            f"workers, pool warmed; {sim / n:.0f} s simulated per mission, "
            f"{ok}/{n} successes; {os.cpu_count()} CPU cores, load average "
            f"{os.getloadavg()[0]:.1f} at the end (other load lowers it)")
    return [
        {"name": f"campaigns: wall time of {n} whole missions (2 workers)",
         "value": wall, "unit": "s", "target": None, "note": note},
        {"name": "campaigns: 300 whole missions, extrapolated (2 workers)",
         "value": wall * 300 / n / 60.0, "unit": "min", "target": "<= 10",
         "note": note},
        {"name": "campaigns: whole-mission real-time factor per worker",
         "value": sim / (wall * workers), "unit": "x", "target": None,
         "note": note},
    ] + camera_floor_rows(config, rows, workers)


def flat_mission_rows(quick: bool) -> list[dict]:
    """One process flies samples of mc_mission_dryden on the flat field
    (thesis 5.4's plain scene, so the camera's rendering is a small part)
    with the camera in the loop, after a warm-up mission: simulated
    seconds per wall second, and per CPU second of this process."""
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.sampling import draw_sample, mission_scenario_for
    from drake_quad.mission.run import simulate_mission
    config = dataclasses.replace(mc.load_montecarlo(_MISSION_YAML),
                                 field="flat")

    def scenario(i):
        return mission_scenario_for(config, draw_sample(
            config, mc.sample_seed(config.seed, i)))
    simulate_mission(scenario(0))  # warm-up (imports, first render)
    samples = (1,) if quick else (1, 2, 3)
    sim = wall = cpu = 0.0
    frames = 0
    for i in samples:
        w, c = time.perf_counter(), time.process_time()
        run = simulate_mission(scenario(i))
        wall += time.perf_counter() - w
        cpu += time.process_time() - c
        sim += run.final_time
        frames += run.outcome.frames_rendered
    n = len(samples)
    note = (f"samples {samples} of {_MISSION_YAML.name} (seed "
            f"{config.seed}, {config.mission_integrator}) with field: flat, "
            f"camera on; {sim / n:.1f} s simulated and {frames / n:.0f} "
            f"frames per mission, {wall / n:.2f} s wall ({cpu / n:.2f} s "
            f"CPU) each; load average {os.getloadavg()[0]:.1f}")
    return [
        {"name": "campaigns: whole mission on the flat field, real-time "
                 "factor (camera on)", "value": sim / wall, "unit": "x",
         "target": None, "note": note},
        {"name": "campaigns: whole mission on the flat field, simulated s "
                 "per CPU s", "value": sim / cpu, "unit": "x",
         "target": None, "note": note},
    ]


def camera_floor_rows(config, rows: list[dict], workers: int) -> list[dict]:
    """What the camera alone costs a mission campaign: the CPU time of one
    frame (render, image effects, detection;
    :func:`drake_quad.vision.frame_cost.camera_frame_cost`) on the
    campaign's field and on the other one, times the frames the timed
    missions rendered (``camera_frames``). Rendering stays per sample in
    every simulation path (issue 13), so 300 missions' camera time over the
    machine's cores is a floor no batched simulation goes below."""
    frames = float(np.mean([r["camera_frames"] for r in rows]))
    cores = min(workers, os.cpu_count() or 1)
    per_mission_cpu = float(np.mean([r["cpu_time"] for r in rows]))
    out = []
    for kind in (config.field, "flat" if config.field == "realistic"
                 else "realistic"):
        cost = camera_frame_cost(FieldConfig(realistic=kind == "realistic"))
        camera_s = frames * cost.total_ms / 1e3
        share = (f"; {100 * camera_s / per_mission_cpu:.0f} % of the timed "
                 f"missions' {per_mission_cpu:.1f} CPU-s each (cpu_time)"
                 if kind == config.field else
                 " (frame count of the campaign's field)")
        out.append({
            "name": f"campaigns: 300 missions, camera alone, {kind} field "
                    f"({cores} cores)",
            "value": 300 * camera_s / cores / 60.0, "unit": "min",
            "target": "<= 10",
            "note": f"{frames:.0f} frames per mission x {cost.total_ms:.1f} "
                    f"ms CPU (render {cost.render_ms:.1f}, effects "
                    f"{cost.effects_ms:.1f}, detection {cost.detect_ms:.1f}; "
                    f"median of {cost.frames}) = {camera_s:.1f} CPU-s per "
                    f"mission{share}; a floor for any path that renders "
                    "each sample's camera at the thesis's 512x512"})
    return out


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
    ] + flat_mission_rows(quick) + mission_campaign_rows(quick)


# Batch sizes of the landing-campaign throughput rows (issue 13).
BATCH_SIZES = (1, 16, 64, 256)


def _landing_throughput(config, samples, batch: bool) -> tuple:
    """(sample-seconds simulated, process CPU seconds, wall seconds) of
    ``samples`` flown as one batch or one by one (single loop)."""
    from drake_quad.campaigns.kinds import run_landing_sample
    from drake_quad.campaigns.landing_batch import run_landing_batch
    wall, cpu = time.perf_counter(), time.process_time()
    rows = (run_landing_batch(config, samples) if batch
            else [run_landing_sample(config, s) for s in samples])
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    return sum(r["sim_time"] for r in rows), cpu, wall


def batch_throughput_rows(quick: bool) -> list[dict]:
    """Landing-campaign throughput, sample-seconds simulated per CPU
    second of this (single-threaded) process, i.e. per core: the single
    loop and batches of :data:`BATCH_SIZES`, in one run, on the samples of
    ``diagrams/mc_dryden_light.yaml`` (base seed 6007; a sample flies until
    0.5 s after touchdown, about 16 s). Wall-clock figures are in the
    notes (other load on the machine lowers them, not the CPU figures)."""
    from drake_quad.campaigns import montecarlo as mc
    root = os.path.dirname(os.path.dirname(os.path.dirname(
        os.path.abspath(__file__))))
    config = mc.load_montecarlo(os.path.join(root, "diagrams",
                                             "mc_dryden_light.yaml"))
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
