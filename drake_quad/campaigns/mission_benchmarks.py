"""``drake-quad bench`` rows of whole-mission campaigns: short
missions of drake_quad/scenarios/mc_mission_dryden_light_imu_aided.yaml (light Dryden, the camera in
the loop).

- :func:`flat_mission_rows`: on the flat field (thesis 5.4's plain scene, a
  cheap render), the single loop and batches of :data:`MISSION_BATCH_SIZES`
  flown in this process: simulated seconds per CPU second, the batch's
  ratio to the single loop in the same run, and the 300 missions this makes
  on the machine's cores;
- :func:`mission_campaign_rows`: 40 missions of the campaign as written
  (realistic field) on 2 workers through the Monte Carlo CLI's default
  path (batched), timed after a warm-up; 300 extrapolated;
- :func:`camera_floor_rows`: what the camera alone costs 300 missions;
- :func:`batch_memory_rows`: the peak resident memory of a worker flying a
  batch of :data:`MEMORY_BATCH` realistic missions (a child process).
"""

from __future__ import annotations

import dataclasses
import json
import os
import pathlib
import subprocess
import sys
import time

import numpy as np

from drake_quad.campaigns.batching import (
    batch_payloads, batch_rows, batch_size_of, batch_task)
from drake_quad.campaigns.kinds import run_mission_batch
from drake_quad.vision.field import FieldConfig
from drake_quad.vision.frame_cost import camera_frame_cost
from drake_quad.scenario.catalog import scenario_file

_MISSION_YAML = scenario_file("mc_mission_dryden_light_imu_aided")
# Batch sizes of the flat-field rows (the campaign's default, 16, and 48).
MISSION_BATCH_SIZES = (16, 48)
# Base seed of the bench's flat-field samples (not a campaign's).
_FLAT_SEED = 6007


def _load(*, flat: bool = False, **changes):
    """The campaign of :data:`_MISSION_YAML` with ``changes`` (``flat``: on
    the flat field)."""
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.mc_schema import with_scenario
    config = mc.load_montecarlo(_MISSION_YAML)
    if flat:
        config = with_scenario(config, field=FieldConfig(realistic=False))
    return dataclasses.replace(config, **changes)


def _integrator(config) -> str:
    """The campaign's integrator in a few words."""
    s = config.scenario.simulator
    return (f"{s.integration_scheme}, "
            + (f"error control {s.accuracy:g}" if s.use_error_control
               else "fixed step")
            + f", steps <= {s.max_step_size:g} s")


def _field(config) -> str:
    return "realistic" if config.scenario.field.realistic else "flat"


def _single(config, samples) -> tuple:
    """(simulated s, process CPU s, wall s, frames) of ``samples`` flown one
    by one (the loop of drake-quad mission)."""
    from drake_quad.campaigns.kinds import run_mission_sample
    wall, cpu = time.perf_counter(), time.process_time()
    rows = [run_mission_sample(config, s) for s in samples]
    return (sum(r["sim_time"] for r in rows), time.process_time() - cpu,
            time.perf_counter() - wall, sum(r["camera_frames"] for r in rows),
            rows)


def _batch(config, samples) -> tuple:
    wall, cpu = time.perf_counter(), time.process_time()
    rows = run_mission_batch(config, samples)
    return (sum(r["sim_time"] for r in rows), time.process_time() - cpu,
            time.perf_counter() - wall, sum(r["camera_frames"] for r in rows),
            rows)


def flat_mission_rows(quick: bool) -> list[dict]:
    """The single loop (samples 1-3, ``quick``: 1) and batches of
    :data:`MISSION_BATCH_SIZES` (``quick``: 4) of mc_mission_dryden_light_imu_aided on the
    flat field in this process, after a warm-up mission: simulated s per
    CPU s (Mesa's render threads included), per mission."""
    from drake_quad.campaigns import montecarlo as mc
    config = _load(flat=True)
    draw = [mc.draw_sample(config, mc.sample_seed(_FLAT_SEED, i))
            for i in range(max(MISSION_BATCH_SIZES) + 1)]
    _single(config, draw[:1])  # warm-up (imports, first render)
    n1 = 1 if quick else 3
    sim, cpu, wall, frames, _ = _single(config, draw[1:1 + n1])
    single = sim / cpu
    load = os.getloadavg()[0]
    note = (f"samples 1-{n1} of base seed {_FLAT_SEED}, {_MISSION_YAML.name} "
            f"({_integrator(config)}) on the flat field, camera on; "
            f"{sim / n1:.1f} s simulated and {frames / n1:.0f} frames per "
            f"mission, {wall / n1:.2f} s wall ({cpu / n1:.2f} s CPU) each; "
            f"load average {load:.1f}")
    rows = [
        {"name": "campaigns: whole mission on the flat field, real-time "
                 "factor (camera on)", "value": sim / wall, "unit": "x",
         "target": None, "note": note},
        {"name": "campaigns: whole mission on the flat field, simulated s "
                 "per CPU s", "value": single, "unit": "x",
         "target": None, "note": note}]
    cores = os.cpu_count() or 1
    for n in ((4,) if quick else MISSION_BATCH_SIZES):
        sim, cpu, wall, frames, out = _batch(config, draw[1:1 + n])
        ok = sum(r["outcome"] == "success" for r in out)
        note = (f"{n} missions in one batch (samples 1-{n}), {cpu:.0f} s "
                f"CPU, {wall:.0f} s wall, {cpu / n:.2f} CPU-s and "
                f"{frames / n:.0f} frames per mission, {ok}/{n} successes; "
                f"{sim / cpu / single:.2f}x the single loop's simulated s "
                f"per CPU s in the same run; load average "
                f"{os.getloadavg()[0]:.1f}")
        rows += [
            {"name": f"campaigns: whole missions on the flat field, batch "
                     f"of {n}, simulated s per CPU s", "value": sim / cpu,
             "unit": "x", "target": None, "note": note},
            {"name": f"campaigns: 300 whole missions on the flat field, "
                     f"batches of {n}, from CPU per mission ({cores} cores)",
             "value": 300 * cpu / n / cores / 60.0, "unit": "min",
             "target": "<= 10", "note": note}]
    return rows


def mission_campaign_rows(quick: bool) -> list[dict]:
    """Whole-mission campaign: 40 (``quick``: 4) samples of
    mc_mission_dryden_light_imu_aided as written on 2 workers, batched as the Monte Carlo
    CLI flies them (:func:`~drake_quad.campaigns.batching.batch_payloads`),
    timed after a warm-up batch of one sample per worker; 300 missions
    extrapolated linearly."""
    from drake_quad.campaigns import montecarlo as mc
    from drake_quad.campaigns.runner import CampaignPool
    n, workers = (4 if quick else 40), 2
    config = _load(n=n + workers, workers=workers)
    payloads = mc.campaign_payloads(config)
    warm = batch_payloads(dataclasses.replace(config, batch_size=1),
                          payloads[n:], workers=workers)
    batches = batch_payloads(config, payloads[:n], workers=workers)
    with CampaignPool(workers=workers) as pool:
        pool.map(batch_task, warm)
        start = time.perf_counter()
        rows = batch_rows(batches, pool.map(batch_task, batches))
        wall = time.perf_counter() - start
    bad = [r for r in rows if r.get("failure")]
    if bad:
        raise RuntimeError(f"mission benchmark failed: {bad[0]['failure']}")
    sim = sum(r["sim_time"] for r in rows)
    ok = sum(r["outcome"] == "success" for r in rows)
    note = (f"{n} short missions of {_MISSION_YAML.name} (seed "
            f"{config.seed}, {_field(config)} field, "
            f"{_integrator(config)}), {workers} workers, "
            f"{len(batches)} batches (batch_size "
            f"{batch_size_of(config)}), pool warmed; {sim / n:.0f} s "
            f"simulated per mission, {ok}/{n} successes; {os.cpu_count()} "
            f"CPU cores, load average {os.getloadavg()[0]:.1f} at the end "
            "(other load lowers it)")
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


def camera_floor_rows(config, rows: list[dict], workers: int) -> list[dict]:
    """What the camera alone costs a mission campaign: the CPU time of one
    frame (render, image effects, detection;
    :func:`drake_quad.vision.frame_cost.camera_frame_cost`) on the
    campaign's field and on the other one, times the frames the timed
    missions rendered (``camera_frames``). Rendering stays per sample in
    every simulation path, so 300 missions' camera time over the
    machine's cores is a floor no batched simulation goes below."""
    frames = float(np.mean([r["camera_frames"] for r in rows]))
    cores = min(workers, os.cpu_count() or 1)
    per_mission_cpu = float(np.mean([r["cpu_time"] for r in rows]))
    out = []
    field = _field(config)
    for kind in (field, "flat" if field == "realistic" else "realistic"):
        cost = camera_frame_cost(FieldConfig(realistic=kind == "realistic"))
        camera_s = frames * cost.total_ms / 1e3
        share = (f"; {100 * camera_s / per_mission_cpu:.0f} % of the timed "
                 f"missions' {per_mission_cpu:.1f} CPU-s each (cpu_time)"
                 if kind == field else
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


# The campaign's default batch size (mc_schema: batch_size) that the memory
# row flies in one worker.
MEMORY_BATCH = 16
# A worker flying one batch in a fresh process: VmHWM (the peak resident set
# of the process's own address space; getrusage's ru_maxrss would also count
# the parent's memory at the fork) after the diagram is built, after every
# sample's camera has rendered once (the render engines upload their
# textures), and after the flight.
_PEAK_CHILD = """
import dataclasses, json, sys
from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.sampling import mission_scenario_for
from drake_quad.mission.fly import run_missions, start_missions
from drake_quad.mission.resolve import resolve_mission

def hwm():
    for line in open("/proc/self/status"):
        if line.startswith("VmHWM"):
            return int(line.split()[1]) / 1024.0

config = mc.load_montecarlo(sys.argv[1])
k, duration = int(sys.argv[2]), float(sys.argv[3])
samples = [mc.draw_sample(config, mc.sample_seed(config.seed, i)) for i in range(k)]
scenarios = [mission_scenario_for(config, s) for s in samples]
if duration > 0:
    scenarios = [dataclasses.replace(s, duration=duration) for s in scenarios]
flight = start_missions([resolve_mission(s) for s in scenarios])
out = {"built": hwm()}
for j in range(k):
    cam = flight.diagram.GetSubsystemByName(
        "eye_in_hand_camera" if k == 1 else f"eye_in_hand_camera_{j}")
    cam.color_image_output_port().Eval(cam.GetMyContextFromRoot(flight.context))
out["rendered"] = hwm()
runs = run_missions(flight, scenarios)
out["flown"] = hwm()
out["sim_time"] = sum(r.final_time for r in runs)
print(json.dumps(out))
"""


def peak_batch_memory(path, k: int, duration: float = 0.0) -> dict:
    """[MB] VmHWM of a fresh process flying the first ``k`` samples of the
    campaign file ``path`` as one batch, with a campaign worker's
    environment (campaigns.runner.ONE_CORE_ENV; ``duration`` > 0: each
    mission cut to that many seconds): {"built", "rendered", "flown"} and the simulated
    ``sim_time`` [s]."""
    from drake_quad.campaigns.runner import ONE_CORE_ENV
    root = str(pathlib.Path(__file__).resolve().parents[2])
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        [root] + [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]))
    env.update({var: "1" for var in ONE_CORE_ENV})  # as a pool worker has it
    proc = subprocess.run([sys.executable, "-c", _PEAK_CHILD, str(path), str(k),
                           str(duration)], env=env, capture_output=True,
                          text=True, timeout=7200)
    if proc.returncode != 0:
        raise RuntimeError(f"batch memory child failed: {proc.stderr[-2000:]}")
    return json.loads(proc.stdout.strip().splitlines()[-1])


def batch_memory_rows(quick: bool) -> list[dict]:
    """Peak resident memory of a worker flying a batch of
    :data:`MEMORY_BATCH` missions of mc_mission_dryden_light_imu_aided (the
    realistic field) in a fresh child process, against the campaign's
    batch estimate (campaigns.memory); ``quick``: every camera renders once
    and the batch flies 2 s (the render engines' memory, not the logs')."""
    from drake_quad.campaigns import memory
    config = _load()
    peak = peak_batch_memory(_MISSION_YAML, MEMORY_BATCH, 2.0 if quick else 0.0)
    estimate = memory.batch_memory_mb(config, MEMORY_BATCH)
    return [{
        "name": f"campaigns: peak resident memory of a worker flying a batch "
                f"of {MEMORY_BATCH} realistic missions",
        "value": peak["flown"], "unit": "MB", "target": "<= 1500",
        "note": f"VmHWM of a child process flying samples 0-{MEMORY_BATCH - 1} "
                f"of {_MISSION_YAML.name} (seed {config.seed}) as one diagram; "
                f"{peak['built']:.0f} MB with the diagram built, "
                f"{peak['rendered']:.0f} MB once every camera has rendered, "
                f"{peak['sim_time'] / MEMORY_BATCH:.0f} s simulated per mission"
                f"; campaigns.memory estimates {estimate:.0f} MB"}]


__all__ = ["MEMORY_BATCH", "MISSION_BATCH_SIZES", "batch_memory_rows",
           "camera_floor_rows", "flat_mission_rows", "mission_campaign_rows",
           "peak_batch_memory"]
