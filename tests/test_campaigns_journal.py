"""The sample journal and the machinery around it, each fault made for
real: torn and cut lines, a file-size limit, resume refused for another
configuration or code, pool workers killed, a sample that raises, a stop
event, the memory a batch may take."""

import json
import os
import pathlib
import subprocess
import sys
import threading
import time

import pytest
import yaml

import pool_tasks
from drake_quad.scenario.catalog import scenario_file
from drake_quad.campaigns import batching, campaign, memory
from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.journal import (
    JOURNAL_NAME, Journal, code_version, config_hash)
from drake_quad.campaigns.runner import CampaignInterrupted, CampaignPool
from drake_quad.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
# A short landing (descent 2 s after the start): each sample < 0.5 s.
SHORT = {"description": "journal test", "seed": 5, "n": 4, "batch_size": 2,
         "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                      "faults": {"turbulence": {}}},
         "draws": {"position_error_max": 0.5},
         "landing": {"duration": 10.0, "transfer_time": 2.0,
                     "descent_start": 2.0}}


def _campaign_file(tmp_path, **changes):
    path = tmp_path / "mc_short.yaml"
    data = json.loads(json.dumps(SHORT))
    for k, v in changes.items():
        data[k] = v
    path.write_text(yaml.safe_dump(data))
    return path


def _journal(folder, config=None):
    config = campaign.resolved_config(
        config or mc.montecarlo_from_dict(SHORT))
    return Journal.create(folder, config_data=mc.config_to_dict(config),
                          source="mc_short.yaml")


def _row(i, err=0.03, outcome="success"):
    return {"index": i, "seed": mc.sample_seed(5, i), "outcome": outcome,
            "failure_reason": "", "landing_error": err,
            "landing_dx": err, "landing_dy": 0.0, "touchdown_speed": 0.1,
            "release_error": float("nan")}


def test_rows_are_whole_lines_a_torn_tail_is_ignored_and_then_cut(tmp_path):
    with _journal(tmp_path) as j:
        j.append_plan([[0, 1], [2, 3]], workers=2)
        assert [r["index"] for r in j.append_rows([_row(1), _row(0)])] \
            == [1, 0]
        # An index already journaled is not written twice.
        assert j.append_rows([_row(0, err=0.5)]) == []
    path = tmp_path / JOURNAL_NAME
    lines = path.read_bytes().split(b"\n")
    assert lines[-1] == b"" and len(lines) == 5  # header, plan, 2 rows
    rec = json.loads(lines[3])
    assert (rec["record"], rec["index"], rec["seed"]) == \
        ("sample", 0, mc.sample_seed(5, 0))
    assert rec["config_hash"] == config_hash(json.loads(lines[0])["config"])
    assert rec["code_version"] == code_version()
    assert rec["row"]["landing_error"] == 0.03  # not the later 0.5
    # A kill in the middle of a write leaves a torn last line: readers
    # ignore it, the next append cuts it off first.
    whole = path.read_bytes()
    with open(path, "ab") as f:
        f.write(b'{"record":"sample","index":2,"se')
    assert sorted(Journal.read(tmp_path).rows) == [0, 1]
    with Journal.open(tmp_path) as j:
        assert path.read_bytes() == whole
        j.append_rows([_row(2)])
    assert sorted(Journal.read(tmp_path).rows) == [0, 1, 2]
    # A damaged line in the middle is an error, not a silent loss.
    text = path.read_bytes().split(b"\n")
    text[2] = b"garbage"
    path.write_bytes(b"\n".join(text))
    with pytest.raises(ValueError, match="line 3 is not a journal record"):
        Journal.read(tmp_path)


_FSIZE_SCRIPT = """
import resource, sys
from drake_quad.campaigns import campaign, montecarlo as mc
from drake_quad.campaigns.journal import Journal, JournalWriteError
config = campaign.resolved_config(mc.montecarlo_from_dict({short!r}))
j = Journal.create(sys.argv[1], config_data=mc.config_to_dict(config),
                   source=None)
j.append_plan([[i] for i in range(100)])
size = j.path.stat().st_size
resource.setrlimit(resource.RLIMIT_FSIZE, (size + 2500, size + 2500))
row = {{"outcome": "success", "landing_error": 0.01, "pad": "x" * 400}}
try:
    for i in range(100):
        j.append_rows([dict(row, index=i, seed=i)])
except JournalWriteError as e:
    print("ERROR", len(j.rows), e)
"""


def test_a_full_disk_leaves_the_journal_whole_up_to_its_last_row(tmp_path):
    # The file-size limit (RLIMIT_FSIZE) stands in for a full disk: the
    # write that crosses it is cut short (EFBIG), as ENOSPC cuts one.
    script = _FSIZE_SCRIPT.format(short=SHORT)
    out = subprocess.run([sys.executable, "-c", script, str(tmp_path)],
                         capture_output=True, text=True, cwd=ROOT,
                         timeout=300)
    assert out.returncode == 0, out.stderr
    line = [x for x in out.stdout.splitlines() if x.startswith("ERROR")][0]
    kept = int(line.split()[1])
    assert "file-size limit" in line and f"holds {kept} complete" in line
    assert 2 <= kept <= 5  # 2500 bytes of ~700-byte lines
    data = (tmp_path / JOURNAL_NAME).read_bytes()
    assert data.endswith(b"\n")
    j = Journal.read(tmp_path)
    assert sorted(j.rows) == list(range(kept))


def test_resume_refuses_another_configuration_or_code_naming_it(
        tmp_path, capsys):
    path = _campaign_file(tmp_path)
    out = tmp_path / "mc"
    _journal(out, mc.load_montecarlo(path)).close()
    # Without --resume a journal is never overwritten.
    assert main(["montecarlo", str(path), "--out", str(out)]) == 2
    assert "--resume continues it" in capsys.readouterr().err
    _campaign_file(tmp_path, landing=dict(SHORT["landing"], duration=11.0))
    assert main(["montecarlo", str(path), "--out", str(out),
                 "--resume"]) == 2
    err = capsys.readouterr().err
    assert "montecarlo.landing.duration is 11.0 in this campaign and 10.0 " \
        "in the journal" in err
    # --single changes what a sample flies with (a batch of one).
    _campaign_file(tmp_path)
    assert main(["montecarlo", str(path), "--out", str(out), "--resume",
                 "--single"]) == 2
    assert "montecarlo.batch_size is 1 in this campaign and 2" in \
        capsys.readouterr().err
    # Another code version.
    other = tmp_path / "other"
    config = campaign.resolved_config(mc.load_montecarlo(path))
    Journal.create(other, config_data=mc.config_to_dict(config), source=None,
                   version=dict(code_version(), git_revision="0" * 40)).close()
    assert main(["montecarlo", str(path), "--out", str(other),
                 "--resume"]) == 2
    assert f"code_version.git_revision is {code_version()['git_revision']!r}"\
        f" here and '{'0' * 40}' in the journal" in capsys.readouterr().err


def test_summarise_makes_a_partial_summary_from_the_journal(tmp_path,
                                                            capsys):
    with _journal(tmp_path) as j:
        j.append_plan([[0, 1], [2, 3]], workers=2, batch_size=2)
        j.append_rows([_row(0, 0.03), _row(1, 0.05)])
    assert main(["montecarlo", "--summarise", str(tmp_path)]) == 0
    assert "PARTIAL (2 of 4" in capsys.readouterr().out
    s = json.loads((tmp_path / "summary.json").read_text())
    assert s["journal"]["complete"] is False
    assert (s["journal"]["rows"], s["journal"]["planned"]) == (2, 4)
    assert s["journal"]["resume"] == \
        f"drake-quad montecarlo mc_short.yaml --out {tmp_path} --resume"
    assert s["success"]["successes"] == 2 and s["success"]["trials"] == 2
    assert s["landing_error"]["max"] == 0.05
    assert s["landing_error"]["p50"] == pytest.approx(0.04)
    assert "PARTIAL: 2 not flown yet" in (tmp_path / "summary.md").read_text()
    csv = (tmp_path / "samples.csv").read_text().splitlines()
    assert len(csv) == 3 and csv[1].startswith(f"0,{mc.sample_seed(5, 0)},")
    # No temporary folder is left behind.
    assert [p for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_a_pool_worker_killed_part_way_has_its_tasks_run_again():
    payloads = [{"index": i, "sleep": 0.3} for i in range(12)]
    seen, killed = [], []

    def kill_first_worker(result):
        seen.append(result["index"])
        if not killed:
            killed.append(result["pid"])
            os.kill(result["pid"], 9)  # busy with its next task

    with CampaignPool(workers=2) as pool:
        rows = pool.map(pool_tasks.square_slowly, payloads,
                        on_result=kill_first_worker)
    assert sorted(seen) == list(range(12))  # every task exactly once
    assert [(r["index"], r["value"]) for r in rows] == \
        [(i, i * i) for i in range(12)]
    # The broken pool was replaced: more than the first two workers ran.
    assert len({r["pid"] for r in rows} | set(killed)) > 2


def test_a_task_that_kills_every_worker_it_runs_on_is_a_failure_row():
    payloads = [{"index": i, "sleep": 0.1, "die": i == 3} for i in range(6)]
    with CampaignPool(workers=2) as pool:
        rows = pool.map(pool_tasks.die_on, payloads)
    assert [r["index"] for r in rows] == list(range(6))
    assert rows[3]["failure"].startswith("exception: WorkerDied")
    assert [r["value"] for r in rows if r["index"] != 3] == [0, 1, 4, 16, 25]


def test_a_stop_event_ends_the_map_promptly_and_stops_the_workers():
    stop = threading.Event()
    threading.Timer(1.0, stop.set).start()
    t = time.perf_counter()
    with CampaignPool(workers=2) as pool:
        with pytest.raises(CampaignInterrupted):
            pool.map(pool_tasks.square_slowly,
                     [{"index": i, "sleep": 60.0} for i in range(4)],
                     stop=stop)
    assert time.perf_counter() - t < 20.0  # not the 60 s a task takes


def test_a_sample_that_raises_is_an_error_row_and_the_campaign_goes_on(
        tmp_path, monkeypatch):
    config = mc.montecarlo_from_dict(SHORT)
    bad_seed = mc.sample_seed(5, 1)
    fly = batching._RUN_BATCH["landing"]

    def fly_or_raise(config, samples):
        if any(s["seed"] == bad_seed for s in samples):
            raise RuntimeError("a bug in one sample")
        return fly(config, samples)

    monkeypatch.setitem(batching._RUN_BATCH, "landing", fly_or_raise)
    summary = campaign.run_campaign(config, tmp_path / "mc", workers=0,
                                    source="mc_short.yaml", log=lambda m: 0)
    rows = Journal.read(tmp_path / "mc").sorted_rows()
    assert [r["outcome"] == "error" for r in rows] == \
        [False, True, False, False]
    err = rows[1]
    assert err["seed"] == bad_seed
    assert err["failure_reason"] == "exception: RuntimeError: a bug in one " \
        "sample"
    assert "Traceback" in err["traceback"] and "fly_or_raise" in \
        err["traceback"]
    assert err["replay"] == "drake-quad montecarlo mc_short.yaml " \
        "--replay-index 1"
    # Its batch-mate flew alone and kept its row; the others are normal.
    assert rows[0]["batch_size"] == 1 and rows[2]["batch_size"] == 2
    assert summary["outcomes"]["error"] == 1 and summary["samples"] == 4
    assert summary["errors"] == [{"index": 1, "seed": bad_seed,
                                  "failure": err["failure_reason"],
                                  "replay": err["replay"]}]
    text = (tmp_path / "mc" / "failed" /
            f"0001_seed{bad_seed}_error.txt").read_text()
    assert text.startswith(err["replay"]) and "RuntimeError" in text


def test_a_batch_that_would_not_fit_in_memory_is_split_or_refused(
        tmp_path, monkeypatch):
    config = mc.load_montecarlo(
        scenario_file("mc_mission_dryden_light_imu_aided.yaml"))
    per = memory.per_sample_mb(config)
    share = memory.MEMORY_MARGIN * 4000.0 / 2
    fit = int((share - memory.BASE_MB) // per)
    assert memory.fit_batch_size(config, 256, workers=2,
                                 available=4000.0) == fit
    assert memory.fit_batch_size(config, 2, workers=2,
                                 available=4000.0) == 2
    with pytest.raises(ValueError, match=r"about \d+ MB, and 85 % of the "
                       r"1000 MB available leaves 425 MB per worker"):
        memory.fit_batch_size(config, 16, workers=2, available=1000.0)
    meminfo = tmp_path / "meminfo"
    meminfo.write_text("MemTotal: 24000000 kB\nMemAvailable: 2048000 kB\n")
    assert memory.memory_available_mb(meminfo) == 2000.0
    # The campaign plans its batches to fit before anything flies (a stop
    # set at the start: the plan is written, nothing is flown).
    monkeypatch.setattr(campaign, "memory_available_mb", lambda: 4000.0)
    stop = threading.Event()
    stop.set()
    with pytest.raises(campaign.CampaignStopped):
        campaign.run_campaign(
            mc.montecarlo_from_dict(dict(
                mc.config_to_dict(config), batch_size=64, n=40)),
            tmp_path / "mc", workers=2, stop=stop, log=lambda m: 0)
    plan = Journal.read(tmp_path / "mc").plans[0]
    assert plan["batch_size"] == fit
    assert max(len(t) for t in plan["tasks"]) <= fit
    assert sorted(i for t in plan["tasks"] for i in t) == list(range(40))


def test_sigint_and_sigterm_set_the_stop_event_and_a_second_acts_as_before():
    import signal
    for sig in (signal.SIGINT, signal.SIGTERM):
        before = signal.getsignal(sig)
        with campaign.stop_on_signals() as stop:
            assert signal.getsignal(sig) is not before
            os.kill(os.getpid(), sig)
            time.sleep(0.05)
            assert stop.is_set() and stop.signum == sig
            # A second signal gets the previous handler.
            assert signal.getsignal(sig) is before
        assert signal.getsignal(sig) is before


def test_a_worker_is_replaced_after_its_tasks_per_worker():
    payloads = [{"index": i, "sleep": 0.05} for i in range(6)]
    with CampaignPool(workers=2, tasks_per_worker=1) as pool:
        rows = pool.map(pool_tasks.square_slowly, payloads)
    assert len({r["pid"] for r in rows}) == 6
    with CampaignPool(workers=1) as pool:
        rows = pool.map(pool_tasks.square_slowly, payloads)
    assert len({r["pid"] for r in rows}) == 1
    with pytest.raises(ValueError, match="tasks_per_worker"):
        CampaignPool(workers=1, tasks_per_worker=0)
