"""The landing loop at width n (campaigns.landing_loop given a list of
loops; kinds.run_landing_batch) against the single loop: a batch gives the
rows of run_landing_sample for the same seeds; a diverged sample is
stopped with its own cause and leaves the others' rows unchanged. (The plant-side blocks at width k against width 1:
tests/test_plants_width.py.)

Tolerance of batch == single: outcome, failure reason, touchdown time and
simulated time identical; landing error, touchdown speed and the logged
altitudes within 1e-9 (the two paths differ only in the summation order
of numpy's matrix products against Drake's, ~1e-16 relative per step).
"""

import dataclasses
import math

import numpy as np
import pytest

from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.kinds import run_landing_batch, run_landing_sample
from drake_quad.campaigns.batching import batch_payloads
from drake_quad.campaigns.landing_loop import (
    MakeLandingLoopDiagram, fly_landing)
from drake_quad.plants.noise import GaussianStreams

TOL = 1e-9
SHORT = {"description": "batch test", "kind": "landing", "seed": 5,
         "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                      "faults": {"turbulence": {}}},
         "draws": {"position_error_max": 1.5, "rotor_limit": [0.9, 1.0]},
         "landing": {"duration": 8.0, "transfer_time": 2.0,
                     "descent_start": 2.0}}


def _config(**kw):
    return mc.montecarlo_from_dict(dict(SHORT, **kw))


def _samples(config, n):
    return [mc.draw_sample(config, mc.sample_seed(config.seed, i))
            for i in range(n)]


def test_noise_streams_do_not_depend_on_the_batch():
    a = GaussianStreams([11, 12, 13], stream=1, size=2)
    b = GaussianStreams([12], stream=1, size=2)
    rows_a = np.stack([a.rows(k) for k in range(1100)])  # > one chunk
    rows_b = np.stack([b.rows(k) for k in range(1100)])
    np.testing.assert_array_equal(rows_a[:, :, 1], rows_b[:, :, 0])
    # Unit Gaussian: mean and std within 4 standard errors.
    v = rows_a.ravel()
    assert abs(v.mean()) < 4 / math.sqrt(v.size)
    assert abs(v.std() - 1.0) < 4 / math.sqrt(2 * v.size)


def _assert_same_row(single, batch):
    for k in ("seed", "outcome", "failure_reason", "touchdown_time",
              "sim_time"):
        assert single[k] == batch[k] or (
            isinstance(single[k], float) and math.isnan(single[k])
            and math.isnan(batch[k])), (k, single[k], batch[k])
    for k in ("landing_error", "landing_dx", "landing_dy",
              "touchdown_speed", "final_altitude", "min_altitude"):
        if k not in single:  # the CSV has no logged altitudes
            continue
        a, b = float(single[k]), float(batch[k])
        assert (math.isnan(a) and math.isnan(b)) or abs(a - b) <= TOL, \
            (k, a, b)


def test_a_batch_gives_the_single_loops_rows_for_the_same_seeds():
    config = _config()
    samples = _samples(config, 5)
    batch = run_landing_batch(config, samples)
    assert [r["batch_size"] for r in batch] == [5] * 5
    for s, b in zip(samples, batch):
        _assert_same_row(run_landing_sample(config, s), b)
    # Every sample landed (the comparison covered touchdowns).
    assert all(math.isfinite(r["touchdown_time"]) for r in batch)


def test_a_diverged_sample_stops_alone_with_its_cause():
    config = _config(n=3)
    loops = [mc.landing_loop_for(config, s) for s in _samples(config, 3)]
    # Sample 1 starts beyond the guard's 50 m envelope.
    far = dataclasses.replace(loops[1], stored_xy=(60.0, 0.0))
    flown = fly_landing([loops[0], far, loops[2]])
    alone = fly_landing(far)["result"]
    assert flown[1]["result"].cause == alone.cause == "diverged_position"
    assert flown[1]["result"].fault_time == alone.fault_time
    for j in (0, 2):
        single = fly_landing(loops[j])
        assert flown[j]["result"].cause is None
        assert flown[j]["touch"]["t"] == single["touch"]["t"]
        assert abs(flown[j]["touch"]["x"] - single["touch"]["x"]) <= TOL
        assert flown[j]["result"].final_time == single["result"].final_time


def test_batches_cover_the_campaign_and_bad_sizes_are_named():
    config = _config(n=10, batch_size=4)
    payloads = mc.campaign_payloads(config)
    batches = batch_payloads(config, payloads, workers=2)
    sizes = [len(b["samples"]) for b in batches]
    # ceil(10 / 4) = 3 batches, rounded up to a multiple of the workers.
    assert sizes == [2, 3, 3, 2] and max(sizes) <= config.batch_size
    assert [p["index"] for b in batches for p in b["samples"]] == \
        list(range(10))
    # Fewer samples than the batch size: still one batch per worker.
    assert [len(b["samples"]) for b in batch_payloads(
        _config(n=6), mc.campaign_payloads(_config(n=6)), workers=2)] == \
        [3, 3]
    for bad in (0, 2000, 1.5):
        with pytest.raises(ValueError, match=r"montecarlo\.batch_size"):
            _config(batch_size=bad)
    loops = [mc.landing_loop_for(config, s) for s in _samples(config, 2)]
    loops[1] = dataclasses.replace(loops[1], duration=9.0)
    with pytest.raises(ValueError, match=r"loops\[1\]\.duration"):
        fly_landing(loops)


@pytest.mark.slow
def test_the_cli_flies_batches_by_default_and_single_on_request(tmp_path):
    import csv

    import yaml

    from drake_quad.cli import main
    scenario = tmp_path / "mc_batch.yaml"
    scenario.write_text(yaml.safe_dump(dict(SHORT, n=3, batch_size=2)))
    tables = {}
    for name, flags in (("batch", []), ("single", ["--single"])):
        out = tmp_path / name
        assert main(["montecarlo", str(scenario), "--out", str(out),
                     "--workers", "0", "--no-progress", *flags]) == 0
        with open(out / "samples.csv") as f:
            tables[name] = list(csv.DictReader(f))
    assert [r["index"] for r in tables["batch"]] == ["0", "1", "2"]
    text = ("seed", "outcome", "failure_reason")
    numbers = ("touchdown_time", "sim_time", "landing_error", "landing_dx",
               "landing_dy", "touchdown_speed")

    def parsed(row):
        return {k: row[k] if k in text else float(row[k])
                for k in text + numbers}
    for b, s in zip(tables["batch"], tables["single"]):
        _assert_same_row(parsed(s), parsed(b))


def test_one_factory_gives_the_single_diagram_for_one_loop():
    config = _config(n=2)
    loops = [mc.landing_loop_for(config, s) for s in _samples(config, 2)]
    single, h1 = MakeLandingLoopDiagram(loops[0])
    names = {s.get_name() for s in single.GetSystems()}
    assert "state_log" in names and "log" in h1
    assert not names & {"sample_frozen", "z_broadcast"}
    assert h1["plant"].n == 1
    batch, h2 = MakeLandingLoopDiagram(loops)
    names = {s.get_name() for s in batch.GetSystems()}
    assert {"sample_frozen", "z_broadcast"} <= names
    assert "state_log" not in names and h2["plant"].n == 2
    # A list of one loop flies the single diagram: the same row exactly.
    alone, listed = fly_landing(loops[0]), fly_landing(loops[:1])[0]
    assert listed["touch"] == alone["touch"]
    assert listed["result"] == alone["result"]
    assert listed["final_altitude"] == alone["final_altitude"]
    with pytest.raises(ValueError, match="loop_or_list"):
        MakeLandingLoopDiagram({"loop": loops[0]})
    with pytest.raises(ValueError, match=r"loops\[1\]\.sections\.landing_c"):
        MakeLandingLoopDiagram([loops[0], dataclasses.replace(
            loops[1], sections=dataclasses.replace(loops[1].sections,
                                                   landing_c=5.0))])
