"""Campaigns that lose nothing, each fault made for real on this machine:
the CLI killed with SIGKILL at a random point and resumed, stopped with
SIGTERM and resumed, a process-pool worker and a Dask worker (of a
scheduler and two workers started here, on loopback) killed by their
process id part-way, the journal's file cut short by a file-size limit.
Every one must end with the rows of an uninterrupted run of the same seeds
(every field but the timings, bit for bit) and every sample exactly once.
"""

import dataclasses
import json
import os
import pathlib
import random
import resource
import shutil
import signal
import subprocess
import sys
import threading
import time

import pytest
import yaml

from drake_quad.scenario.catalog import scenario_file
from drake_quad.campaigns import campaign
from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.journal import JOURNAL_NAME, TIMING_FIELDS, Journal

pytestmark = pytest.mark.slow

ROOT = pathlib.Path(__file__).resolve().parents[1]
N = 16
# Short landings (each < 0.5 s alone) in batches of 2: 8 tasks, the same
# 8 whatever the worker count (a multiple of 1 and 2).
CAMPAIGN = {"description": "resilience test", "seed": 31, "n": N,
            "batch_size": 2, "workers": 2,
            "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                         "faults": {"turbulence": {}}},
            "draws": {"position_error_max": 0.5},
            "landing": {"duration": 10.0, "transfer_time": 2.0,
                        "descent_start": 2.0}}
ENV = dict(os.environ, PYTHONPATH=str(ROOT), OMP_NUM_THREADS="1",
           OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
CLI = [sys.executable, "-c",
       "import sys; from drake_quad.cli import main; sys.exit(main())",
       "montecarlo"]
WAIT = 900.0  # [s] the longest a run may take on a loaded machine


def _row_key(row: dict) -> str:
    return json.dumps({k: v for k, v in row.items() if k not in TIMING_FIELDS},
                      sort_keys=True)


def _sample_lines(folder) -> list:
    """The sample records of the journal's complete lines, in file order."""
    path = pathlib.Path(folder) / JOURNAL_NAME
    if not path.is_file():
        return []
    data = path.read_bytes()
    lines = data[:data.rfind(b"\n") + 1].split(b"\n")[:-1]
    return [r for r in map(json.loads, lines) if r["record"] == "sample"]


def _wait_for_rows(folder, k, proc=None, timeout=WAIT) -> int:
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        n = len(_sample_lines(folder))
        if n >= k:
            return n
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the campaign ended (code {proc.returncode})"
                                 f" with {n} rows, before {k}")
        time.sleep(0.05)
    raise AssertionError(f"{k} rows not in the journal after {timeout} s")


def _assert_same_rows(folder, reference):
    lines = _sample_lines(folder)
    # Every sample exactly once ...
    assert sorted(r["index"] for r in lines) == list(range(N))
    # ... with the row of the uninterrupted run.
    rows = {r["index"]: r["row"] for r in lines}
    for i in range(N):
        assert _row_key(rows[i]) == reference[i], f"sample {i}"
    assert (pathlib.Path(folder) / "samples.csv").read_text().count("\n") \
        == N + 1


def _start(args, **kw):
    return subprocess.Popen(CLI + [str(a) for a in args], cwd=ROOT, env=ENV,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, **kw)


@pytest.fixture(scope="module")
def campaign_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("campaign") / "mc_resilience.yaml"
    path.write_text(yaml.safe_dump(CAMPAIGN))
    return path


@pytest.fixture(scope="module")
def reference(campaign_file):
    """The rows of an uninterrupted run (the CLI, two pool workers)."""
    out = campaign_file.parent / "reference"
    proc = subprocess.run(CLI + [str(campaign_file), "--out", str(out),
                                 "--no-progress"], cwd=ROOT, env=ENV,
                          capture_output=True, text=True, timeout=WAIT)
    assert proc.returncode == 0, proc.stderr
    lines = _sample_lines(out)
    assert sorted(r["index"] for r in lines) == list(range(N))
    return {r["index"]: _row_key(r["row"]) for r in lines}


def _group_gone(pgid, timeout=30.0) -> bool:
    t = time.monotonic()
    while time.monotonic() - t < timeout:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_a_campaign_killed_at_a_random_point_and_resumed_gives_its_rows(
        campaign_file, reference, tmp_path):
    seed = random.randrange(2**32)
    rng = random.Random(seed)
    rows_before_kill = rng.randrange(2, 11, 2)
    extra = rng.uniform(0.0, 0.5)
    print(f"random point: seed {seed}: after {rows_before_kill} rows "
          f"+ {extra:.3f} s")
    out = tmp_path / "mc"
    proc = _start([campaign_file, "--out", out, "--no-progress"],
                  start_new_session=True)
    try:
        _wait_for_rows(out, rows_before_kill, proc)
        time.sleep(extra)
    finally:
        # The whole process group: the CLI, its fork server and workers.
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(60)
    assert _group_gone(proc.pid)
    kept = len(_sample_lines(out))
    assert rows_before_kill <= kept < N, "killed before the end"
    # The folder holds every row so far: a partial summary from it.
    s = campaign.write_outputs(out)
    assert s["journal"]["rows"] == kept and not s["journal"]["complete"]
    proc = subprocess.run(CLI + [str(campaign_file), "--out", str(out),
                                 "--resume", "--no-progress"], cwd=ROOT,
                          env=ENV, capture_output=True, text=True,
                          timeout=WAIT)
    assert proc.returncode == 0, proc.stderr
    assert f"{kept} of {N} samples in the journal" in proc.stdout
    _assert_same_rows(out, reference)
    assert json.loads((out / "summary.json").read_text())["journal"][
        "complete"]


def test_sigterm_stops_in_order_and_says_how_to_resume(
        campaign_file, reference, tmp_path):
    out = tmp_path / "mc"
    proc = _start([campaign_file, "--out", out, "--no-progress"],
                  start_new_session=True)
    try:
        _wait_for_rows(out, 2, proc)
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGTERM, err
    # Its workers went with it.
    assert _group_gone(proc.pid)
    kept = len(_sample_lines(out))
    assert 2 <= kept < N
    resume = f"drake-quad montecarlo {campaign_file} --out {out} --resume"
    assert f"stopped by SIGTERM with {kept} of {N} samples" in err
    assert f"resume with: {resume}" in err
    # The journal is whole and the partial summary is its rows.
    data = (out / JOURNAL_NAME).read_bytes()
    assert data.endswith(b"\n")
    s = json.loads((out / "summary.json").read_text())
    assert (s["journal"]["rows"], s["journal"]["complete"]) == (kept, False)
    assert s["journal"]["resume"] == resume
    proc = subprocess.run(CLI + [str(campaign_file), "--out", str(out),
                                 "--resume", "--no-progress"], cwd=ROOT,
                          env=ENV, capture_output=True, text=True,
                          timeout=WAIT)
    assert proc.returncode == 0, proc.stderr
    _assert_same_rows(out, reference)


def _children(pid) -> list:
    kids = []
    for stat in pathlib.Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            kids.append(int(stat.parent.name))
    return kids


def _pool_workers(pid) -> list:
    """The pool's worker processes under the CLI process ``pid`` (the
    children of its fork server)."""
    out = []
    for kid in _children(pid):
        try:
            cmd = (pathlib.Path("/proc") / str(kid) / "cmdline").read_bytes()
        except OSError:
            continue
        if b"forkserver" in cmd:
            out.extend(_children(kid))
    return out


def test_a_pool_worker_killed_part_way_loses_and_repeats_no_sample(
        campaign_file, reference, tmp_path):
    out = tmp_path / "mc"
    proc = _start([campaign_file, "--out", out, "--no-progress"],
                  start_new_session=True)
    try:
        _wait_for_rows(out, 2, proc)
        workers = _pool_workers(proc.pid)
        assert len(workers) == 2, workers
        os.kill(workers[0], signal.SIGKILL)
        assert len(_sample_lines(out)) < N, "killed before the end"
        _, err = proc.communicate(timeout=WAIT)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 0, err
    _assert_same_rows(out, reference)


def test_a_dask_worker_killed_part_way_loses_and_repeats_no_sample(
        campaign_file, reference, tmp_path):
    from distributed import Client
    dask = shutil.which("dask", path=os.path.dirname(sys.executable))
    sched_file = tmp_path / "scheduler.json"
    procs = [subprocess.Popen(
        [dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
         "--no-dashboard", "--scheduler-file", str(sched_file)],
        cwd=ROOT, env=ENV, stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL)]
    try:
        t = time.monotonic()
        while not sched_file.is_file() and time.monotonic() - t < 120:
            time.sleep(0.2)
        address = json.loads(sched_file.read_text())["address"]
        for k in range(2):
            procs.append(subprocess.Popen(
                [dask, "worker", address, "--nthreads", "1", "--no-nanny",
                 "--no-dashboard", "--name", f"w{k}", "--local-directory",
                 str(tmp_path / f"w{k}")], cwd=ROOT, env=ENV,
                stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with Client(address, timeout=60) as client:
            client.wait_for_workers(2, timeout=300)
        out = tmp_path / "mc"
        killed = []

        def kill_one_part_way():
            # Once rows come in, worker w0 is killed while the scheduler
            # has tasks on it: they must run again on w1.
            try:
                with Client(address, timeout=60) as c:
                    _wait_for_rows(out, 2)
                    victim, = [a for a, w in c.scheduler_info()[
                        "workers"].items() if w["name"] == "w0"]
                    t = time.monotonic()
                    while not c.processing([victim]).get(victim) and \
                            time.monotonic() - t < WAIT:
                        time.sleep(0.02)
                    busy = len(c.processing([victim]).get(victim, ()))
                    procs[1].kill()  # by its process id: SIGKILL
                    killed.append((len(_sample_lines(out)), busy))
            except AssertionError:
                pass

        killer = threading.Thread(target=kill_one_part_way, daemon=True)
        killer.start()
        config = mc.load_montecarlo(campaign_file)
        campaign.run_campaign(config, out, workers=2, scheduler=address,
                              source=str(campaign_file), log=lambda m: 0)
        killer.join(10)
        assert procs[1].wait(10) == -signal.SIGKILL
        assert killed and killed[0][0] < N, "killed before the end"
        assert killed[0][1] >= 1, "w0 had no task when it was killed"
        _assert_same_rows(out, reference)
        assert Journal.read(out).plans[-1]["scheduler"] == address
    finally:
        for p in procs:
            if p.poll() is None:
                p.terminate()
        for p in procs:
            try:
                p.wait(30)
            except subprocess.TimeoutExpired:
                p.kill()


def _limit_file_size(limit):
    def preexec():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    return preexec


def test_a_full_disk_stops_the_campaign_with_the_journal_whole(
        campaign_file, reference, tmp_path):
    # The journal's size after the campaign record, the plan and 4 rows of
    # the reference run, plus a third of a row: the append of the third
    # batch crosses the limit (EFBIG, as ENOSPC on a full disk).
    ref = campaign_file.parent / "reference" / JOURNAL_NAME
    lines = ref.read_bytes().split(b"\n")[:-1]
    samples = [x for x in lines if b'"record":"sample"' in x]
    limit = sum(len(x) + 1 for x in lines if x not in samples) + \
        sum(len(x) + 1 for x in samples[:4]) + len(samples[4]) // 3
    out = tmp_path / "mc"
    proc = subprocess.run(
        CLI + [str(campaign_file), "--out", str(out), "--workers", "0",
               "--no-progress"], cwd=ROOT, env=ENV, capture_output=True,
        text=True, timeout=WAIT, preexec_fn=_limit_file_size(limit))
    assert proc.returncode == 1, proc.stderr
    assert "the disk is full or the file-size limit is reached" in \
        proc.stderr
    assert "the journal holds 4 complete sample rows" in proc.stderr
    assert f"resume with: drake-quad montecarlo {campaign_file} --out " \
        f"{out} --resume" in proc.stderr
    data = (out / JOURNAL_NAME).read_bytes()
    assert data.endswith(b"\n") and len(data) <= limit
    assert sorted(r["index"] for r in _sample_lines(out)) == [0, 1, 2, 3]
    for r in _sample_lines(out):
        assert _row_key(r["row"]) == reference[r["index"]]
    # Space again: the resumed campaign completes it.
    proc = subprocess.run(CLI + [str(campaign_file), "--out", str(out),
                                 "--resume", "--no-progress"], cwd=ROOT,
                          env=ENV, capture_output=True, text=True,
                          timeout=WAIT)
    assert proc.returncode == 0, proc.stderr
    _assert_same_rows(out, reference)


# The process's own peak (VmHWM of its address space): getrusage's
# ru_maxrss would also count the parent's memory at the fork before exec
# (Linux keeps the larger across exec), e.g. a pytest worker's.
_PEAK_RSS = """
import sys
from drake_quad.campaigns import batching, montecarlo as mc
config = mc.load_montecarlo(sys.argv[1])
k = int(sys.argv[2])
samples = [mc.draw_sample(config, mc.sample_seed(config.seed + 1, i))
           for i in range(k)]
batching._RUN_BATCH[config.kind](config, samples)
hwm = [line for line in open("/proc/self/status") if line.startswith("VmHWM")]
print(int(hwm[0].split()[1]) / 1024)
"""


def test_the_memory_estimate_covers_a_flat_field_mission_batch():
    # Peak resident memory of a worker flying a batch of 1 and of 3 flat
    # field missions, each in a fresh process, against the estimate the
    # campaign plans with (the realistic field's figure is measured the
    # same way; its batches take minutes per mission).
    from drake_quad.campaigns import memory
    path = scenario_file("mc_mission_thesis_conditions_imu_aided.yaml")
    config = mc.load_montecarlo(path)
    assert not config.scenario.field.realistic
    peak = {}
    for k in (1, 3):
        proc = subprocess.run(
            [sys.executable, "-c", _PEAK_RSS, str(path), str(k)], cwd=ROOT,
            env=ENV, capture_output=True, text=True, timeout=WAIT)
        assert proc.returncode == 0, proc.stderr
        peak[k] = float(proc.stdout.split()[-1])
        estimate = memory.batch_memory_mb(config, k)
        assert 0.7 * estimate <= peak[k] <= estimate, (k, peak[k], estimate)
    slope = (peak[3] - peak[1]) / 2
    per = memory.PER_SAMPLE_MB["mission_flat"]
    assert 0.5 * per <= slope <= 1.5 * per, slope


def test_the_memory_estimate_covers_a_realistic_field_mission_batch(tmp_path):
    # Peak resident memory (VmHWM, a fresh child process each, every camera
    # rendered once, 2 s flown) of batches of 1 and 3 realistic field
    # missions with the ground textures at 256 px, and of 1 at 1024 px:
    # each under the estimate the campaign plans with, the 1024 - 256 px
    # step within 25 % of the texture model's (34 textures x (1024^2 -
    # 256^2) texels x 10.4 B = 332 MB).
    from drake_quad.campaigns import memory
    from drake_quad.campaigns.mc_schema import with_scenario
    from drake_quad.campaigns.mission_benchmarks import peak_batch_memory
    path = scenario_file("mc_mission_dryden_light_imu_aided.yaml")
    config = mc.load_montecarlo(path)
    assert config.scenario.field.realistic
    fine = with_scenario(config, field=dataclasses.replace(
        config.scenario.field, texture_px=1024))
    fine_path = tmp_path / "fine.yaml"
    fine_path.write_text(yaml.safe_dump(mc.config_to_dict(fine)))
    peak = {}
    for name, p, c, k in (("256x1", path, config, 1), ("256x3", path, config, 3),
                          ("1024x1", fine_path, fine, 1)):
        peak[name] = peak_batch_memory(p, k, 2.0)["flown"]
        estimate = memory.batch_memory_mb(c, k)
        assert 0.6 * estimate <= peak[name] <= estimate, (name, peak, estimate)
    slope = (peak["256x3"] - peak["256x1"]) / 2
    per = memory.per_sample_mb(config)
    assert 0.5 * per <= slope <= 1.2 * per, (slope, per)
    step = peak["1024x1"] - peak["256x1"]
    model = memory.realistic_texture_mb(fine.scenario.field) - \
        memory.realistic_texture_mb(config.scenario.field)
    assert abs(step - model) <= 0.25 * model, (step, model)
