"""Monte Carlo campaign: per-sample CSV with seeds, summary consistent with
the rows, exact replay, sampling ranges, perturbed plant parameters."""

import csv
import dataclasses
import json
import math

import numpy as np
import pytest
import yaml

from drake_quad.campaigns import mc_legacy
from drake_quad.campaigns import montecarlo as mc
from drake_quad.campaigns.statistics import clopper_pearson
from drake_quad.cli import main

SHORT = {"description": "test", "seed": 5, "n": 4,
         "scenario": {"landing_beta": 2.0, "landing_c": 4.0,
                      "faults": {"turbulence": {}}},
         "draws": {"position_error_max": 0.5},
         "landing": {"duration": 10.0, "transfer_time": 2.0,
                     "descent_start": 2.0}}


def test_campaign_cli_writes_rows_summary_plots_and_replays(tmp_path):
    scenario = tmp_path / "mc_short.yaml"
    scenario.write_text(yaml.safe_dump(SHORT))
    out = tmp_path / "mc"
    assert main(["montecarlo", str(scenario), "--n", "4", "--out", str(out),
                 "--no-progress"]) == 0
    with open(out / "samples.csv") as f:
        rows = list(csv.DictReader(f))
    assert [int(r["index"]) for r in rows] == [0, 1, 2, 3]
    assert [int(r["seed"]) for r in rows] == [mc.sample_seed(5, i)
                                              for i in range(4)]
    summary = json.loads((out / "summary.json").read_text())
    k = sum(r["outcome"] == "success" for r in rows)
    assert summary["success"]["successes"] == k
    lo, hi = clopper_pearson(k, 4)
    assert summary["success"]["ci_low"] == pytest.approx(lo)
    assert summary["success"]["ci_high"] == pytest.approx(hi)
    errs = [float(r["landing_error"]) for r in rows]
    finite = [e for e in errs if math.isfinite(e)]
    assert summary["landing_error"]["max"] == pytest.approx(max(finite))
    for r in rows:
        # The outcome follows from the recorded numbers.
        if r["outcome"] == "success":
            assert float(r["landing_error"]) <= 0.12
        if r["outcome"] == "miss":
            assert float(r["landing_error"]) > 0.12
    for name in ("histograms.png", "landing_scatter.png", "summary.md",
                 "config.json"):
        assert (out / name).stat().st_size > 100
    # No temporary folders are left beside the output.
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []

    # Replay sample 2 by seed and by index: the single loop gives the row
    # the batched campaign wrote (to tests/test_campaigns_landing_batch's
    # tolerance, 1e-9).
    seed = int(rows[2]["seed"])
    for flag, value in (("--replay", seed), ("--replay-index", 2)):
        rep_out = tmp_path / f"replay{flag}"
        assert main(["montecarlo", str(scenario), flag, str(value),
                     "--out", str(rep_out)]) == 0
        rep = json.loads((rep_out / "replay.json").read_text())
        assert rep["seed"] == seed
        assert rep["outcome"] == rows[2]["outcome"]
        if math.isfinite(errs[2]):
            assert rep["landing_error"] == pytest.approx(
                float(rows[2]["landing_error"]), abs=1e-9, rel=0)
            assert rep["touchdown_time"] == float(rows[2]["touchdown_time"])


def test_samples_respect_their_ranges():
    config = mc.montecarlo_from_dict({"draws": {"rotor_limit": [0.9, 1.0]}})
    draws = [mc.draw_sample(config, mc.sample_seed(0, i)) for i in range(300)]
    r = np.hypot([d["eps_x"] for d in draws], [d["eps_y"] for d in draws])
    assert r.max() <= 1.5 and r.max() > 1.3
    # Uniform in the disc: P(r < 1.5/sqrt 2) = 1/2 (binomial sd 0.029).
    assert abs(np.mean(r < 1.5 / math.sqrt(2)) - 0.5) < 0.12
    m = np.array([d["mass_factor"] for d in draws])
    assert m.min() >= 0.9 and m.max() <= 1.1
    w = np.array([d["rotor_limit_factor"] for d in draws])
    assert w.min() >= 0.9 and w.max() <= 1.0
    assert len({d["seed"] for d in draws}) == 300


def test_mass_and_inertia_factors_reach_the_plant_parameters():
    from drake_quad.plants.quadrotor import P, PlantConfig, QuadrotorPlant
    plant = QuadrotorPlant(PlantConfig(model="B", payload_attached=False))
    sample = {"mass_factor": 1.1, "inertia_factor_x": 0.9,
              "inertia_factor_y": 1.05, "inertia_factor_z": 0.95}
    p0 = plant.config().parameter_vector()
    p = mc.perturbed_parameters(plant, sample)
    for s in ("0", "1"):
        assert p[P["m" + s]] == pytest.approx(1.1 * p0[P["m" + s]])
        assert p[P["Ixx" + s]] == pytest.approx(0.9 * p0[P["Ixx" + s]])
        assert p[P["Iyy" + s]] == pytest.approx(1.05 * p0[P["Iyy" + s]])
        assert p[P["Izz" + s]] == pytest.approx(0.95 * p0[P["Izz" + s]])
    assert p[P["g"]] == p0[P["g"]]


def test_mission_fault_payload_heavier_ends_done_through_the_campaign_runner():
    # The real mission (drake_quad.mission): the capsule weighs 2.5x what
    # the controllers were told (m-bar 2.3 kg instead of 2.0 kg).
    config = mc.load_montecarlo("diagrams/mc_mission_faults.yaml")
    config = dataclasses.replace(config, faults=["payload_heavier"])
    rows = mc.campaign_payloads(config)
    assert [r["fault"] for r in rows] == ["payload_heavier"]
    row = mc.sample_task(rows[0])
    assert row["expected_final_mode"] == "DONE"
    assert row["final_mode"] == "DONE" and row["fault_ok"]
    assert row["outcome"] == "success"
    assert row["landing_error"] <= 0.12


def test_fault_names_are_validated():
    with pytest.raises(ValueError, match=r"faults\[0\]"):
        mc.montecarlo_from_dict({"kind": "faults", "faults": ["gremlins"],
                                 "scenario": dict(mc_legacy.CAMPAIGN_RUN)})
    for name, fault in mc.FAULTS.items():
        assert fault.expected_final_mode in ("DONE", "ABORTED"), name


def test_a_campaign_extends_by_first_index_with_the_same_seeds():
    config = mc.montecarlo_from_dict({"seed": 11, "n": 5})
    whole = mc.campaign_payloads(config)
    tail = mc.campaign_payloads(config, n=2, start=3)
    assert [(p["index"], p["seed"]) for p in tail] == \
        [(p["index"], p["seed"]) for p in whole[3:]]
