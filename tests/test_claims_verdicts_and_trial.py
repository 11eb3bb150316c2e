"""Figure verdicts from rules (never from the check text), the report's
claims.json walked by an evaluator of its own, and the trial table: the
committed campaign results, a refresh from --campaigns DIR, provenance and
staleness."""

import json
import math

import numpy as np
import pytest

from drake_quad.reproduce import trial, trial_store
from drake_quad.reproduce.claim import Claim, all_rules
from drake_quad.reproduce.report import write_report
from drake_quad.reproduce.solver_outcome import SolverOutcome
from drake_quad.reproduce.trajopt_figures import SOLUTION
from drake_quad.reproduce.verdicts import judge

from claim_rows import walk

def test_figure_verdict_comes_from_the_rule_not_the_text():
    v = {"outcome": SolverOutcome.SOLVED, "final_state_error": 0.0,
         "segment_accuracy_met": True}
    e = {"figure": "Fig 6.60", "rule": SOLUTION, "values": v,
         "check": "casadi_ipopt Solve_Succeeded; final-state error 0.00e+00"}
    assert judge(e)[0] == "agree"
    # The same text with a failed typed outcome disagrees.
    e["values"] = dict(v, outcome=SolverOutcome.LIMIT)
    assert judge(e)[0] == "disagree"
    assert judge({"figure": "Fig 6.60", "check": "Success"})[0] == \
        "not judged"
    assert judge({"figure": "Fig 6.60", "rule": SOLUTION,
                  "values": None})[0] == "not run"


def test_report_rows_are_not_contradicted_by_their_values(tmp_path):
    rules = all_rules()
    rule = rules["bs_drop_kink"]
    good = {"error_before_drop": 0.0, "departure_after_drop": 0.06,
            "late_offset": 0.066}
    claims = [Claim("bs_drop_kink", "6.3.3", "kink", good, "m"),
              Claim("bs_drop_kink", "6.3.3", "kink",
                    dict(good, late_offset=0.001), "m", variant="b"),
              Claim("precision_landing", "7.1", "x", None, "not run")]
    entries = [{"figure": "Fig 6.20", "file": "", "rule": rule,
                "values": good, "claim": "kink", "check": "x"},
               {"figure": "Fig 6.60", "file": "", "rule": SOLUTION,
                "values": {"outcome": SolverOutcome.INFEASIBLE,
                           "final_state_error": 0.0,
                           "segment_accuracy_met": True}}]
    write_report(entries, tmp_path, claims=claims)
    rows, wrong = walk(tmp_path / "claims.json")
    assert [r["verdict"] for r in rows] == ["agree", "partly", "not run",
                                            "agree", "disagree"]
    assert wrong == []
    # A row whose verdict was edited is caught by the walk.
    data = json.loads((tmp_path / "claims.json").read_text())
    data["rows"][1]["verdict"] = "agree"
    (tmp_path / "claims.json").write_text(json.dumps(data))
    assert len(walk(tmp_path / "claims.json")[1]) == 1
    md = (tmp_path / "report.md").read_text()
    assert rule.phrase.location in md and rule.phrase.quote in md


def test_quantile_interval_covers_the_true_p95():
    # Exponential(1): P95 = ln 20. The distribution-free interval must
    # cover it in about 95 % of 400 campaigns of 300 samples.
    rng = np.random.default_rng(7)
    true = math.log(20.0)
    hits = 0
    for _ in range(400):
        lo, hi = trial.quantile_interval(rng.exponential(size=300), 0.95)
        hits += lo <= true <= hi
    assert 0.92 <= hits / 400 <= 0.995


def test_mean_interval_brackets_the_mean():
    x = np.arange(100.0)
    m, lo, hi = trial.mean_interval(x)
    assert m == pytest.approx(49.5) and lo < m < hi
    # Standard error 2.9: the 95 % interval is about +-1.96 SE wide.
    assert (hi - lo) / 2 == pytest.approx(1.96 * np.std(x) / 10, rel=0.15)


def _campaign(d, successes=3, trials=4):
    d.mkdir(parents=True)
    rate = dict(successes=successes, trials=trials,
                rate=successes / trials, ci_low=0.19, ci_high=0.99)
    (d / "summary.json").write_text(json.dumps(dict(
        samples=trials, inside_zone=rate,
        crashes=dict(rate, successes=1, rate=0.25),
        landing_error=dict(count=4, p50=0.05, p95=0.1, max=0.12))))
    (d / "samples.csv").write_text(
        "index,seed,outcome,landing_error,touchdown_speed,extra\n"
        "0,1,success,0.1,0.1,a\n1,2,success,0.1,0.2,b\n"
        "2,3,crash,0.1,nan,c\n3,4,success,0.1,0.3,d\n")


def test_trial_table_prefers_a_refresh_and_falls_back_to_the_store(
        tmp_path):
    store = tmp_path / "store"
    _campaign(tmp_path / "src" / "thesis_landing")
    trial_store.store(tmp_path / "src" / "thesis_landing", "thesis_landing",
                      wall_time=12.0, dest=store)
    stored = store / "thesis_landing"
    assert (stored / "samples.csv").read_text().splitlines()[0] == \
        ",".join(trial_store.COLUMNS)
    prov = trial_store.provenance(stored)
    assert prov["command"].startswith("drake-quad montecarlo diagrams/"
                                      "mc_landing_thesis_conditions_thesis_controller.yaml")
    assert prov["versions"]["drake"] and prov["wall_time_s"] == 12.0
    assert not trial_store.is_stale("thesis_landing", prov)
    table, rows = trial.trial_table(tmp_path / "nothing", store=store)
    assert rows["thesis_landing"]["source"] == "committed results"
    assert rows["thesis_landing"]["speeds"] == [0.1, 0.2, 0.3]
    assert "not run: `drake-quad montecarlo" in table
    _campaign(tmp_path / "refresh" / "thesis_landing", successes=4)
    table, rows = trial.trial_table(tmp_path / "refresh", store=store)
    assert "refreshed" in rows["thesis_landing"]["source"]
    assert "4/4 = 100.0 %" in table
    stale = dict(prov, campaign_sha256="0" * 64)
    assert trial_store.is_stale("thesis_landing", stale)


def test_committed_trial_results_are_the_shipped_campaigns():
    for folder in ("thesis_landing", "imu_landing"):
        d = trial_store.STORE / folder
        prov = trial_store.provenance(d)
        assert prov is not None, folder
        assert not trial_store.is_stale(folder, prov), folder
        s = json.loads((d / "summary.json").read_text())
        assert s["samples"] == sum(1 for _ in open(d / "samples.csv")) - 1
    with pytest.raises(ValueError, match="campaign"):
        trial_store.campaign_file("no_such")
