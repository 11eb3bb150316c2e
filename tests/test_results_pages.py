"""The manual's results pages come from the commands' outputs
(docs/make_results.py): a page whose outputs are missing names the command
that makes them; a page whose outputs exist shows what they hold."""

import importlib.util
import json
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]


def _maker():
    spec = importlib.util.spec_from_file_location(
        "make_results", ROOT / "docs" / "make_results.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_missing_outputs_name_the_commands_that_make_them(tmp_path):
    pages = tmp_path / "pages"
    _maker().write_pages(tmp_path / "out", pages)
    expect = {"reliability": "drake-quad montecarlo mc_landing_dryden_light_imu_aided",
              "detection": "drake-quad vision-campaign",
              "speed": "drake-quad bench",
              "trial": "drake-quad montecarlo mc_landing_thesis_conditions_thesis_controller",
              "claims": "drake-quad reproduce"}
    for name, command in expect.items():
        text = (pages / f"{name}.md").read_text()
        assert "Not measured yet" in text and command in text, name
    index = (pages / "index.md").read_text()
    assert all(name in index for name in expect)


def test_a_bench_output_becomes_the_speed_table(tmp_path):
    out = tmp_path / "out" / "bench"
    out.mkdir(parents=True)
    (out / "bench.json").write_text(json.dumps({
        "machine": {"python": "3.11", "platform": "Linux"}, "quick": True,
        "wall_time_s": 12.0, "errors": [],
        "rows": [{"provider": "plants", "name": "plant derivative",
                  "value": 17.25, "unit": "us", "target": "<= 20"}]}))
    pages = tmp_path / "pages"
    _maker().write_pages(tmp_path / "out", pages)
    text = (pages / "speed.md").read_text()
    assert "| plants | plant derivative | 17.25 | us | <= 20 |" in text
    assert "quick smoke run" in text and "Not measured yet" not in text


def _rate(k, n):
    from drake_quad.campaigns.statistics import clopper_pearson
    lo, hi = clopper_pearson(k, n)
    return {"successes": k, "trials": n, "rate": k / n, "ci_low": lo,
            "ci_high": hi, "confidence": 0.95}


def _summary(k, n, crashes, planned):
    dist = {"count": n, "p50": 0.02, "p95": 0.05, "max": 0.08, "mean": 0.03}
    return {"description": "whole missions", "kind": "mission", "samples": n,
            "base_seed": 7, "success": _rate(k, n),
            "inside_zone": _rate(k, n),
            "crashes": _rate(crashes, n), "landing_error": dist,
            "touchdown_speed": dist,
            "journal": {"rows": n, "planned": planned,
                        "complete": n == planned,
                        "code_version": {"git_revision": "a" * 40,
                                         "git_modified": None}}}


def test_the_reliability_target_gets_a_verdict_per_clause(tmp_path):
    # 998 of 1000 inside (Clopper-Pearson lower bound 99.28 %) meets every
    # clause; 437 of 438 (lower bound 98.7 %) of a partial campaign meets
    # neither the size nor the bound, and 1 crash fails the crash clause.
    base = tmp_path / "out" / "campaigns"
    cases = {"mc_mission_dryden_light_imu_aided": (998, 1000, 0, 1000),
             "mc_mission_default_dryden_light_imu_aided": (437, 438, 1, 1000)}
    for name, args in cases.items():
        (base / name).mkdir(parents=True)
        (base / name / "summary.json").write_text(json.dumps(_summary(*args)))
    pages = tmp_path / "pages"
    _maker().write_pages(tmp_path / "out", pages)
    text = (pages / "reliability.md").read_text()
    short = next(x for x in text.splitlines()
                 if x.startswith("| `mc_mission_dryden_light_imu_aided` | 1000 |"))
    assert short.count(": met") == 4 and "not met" not in short
    default = next(x for x in text.splitlines()
                   if x.startswith("| `mc_mission_default_dryden_light_imu_aided` | 438"))
    assert "n >= 1000: not met" in default and "0 crashes: not met" in default
    assert "lower bound >= 99 %: not met" in default


@pytest.mark.parametrize("p95, worst, verdict", [
    (0.05, 0.08, "P95 <= 0.06: met; max <= 0.09: met"),
    (0.05, 0.101, "P95 <= 0.06: met; max <= 0.09: not met"),
    (0.07, 0.08, "P95 <= 0.06: not met; max <= 0.09: met")])
def test_the_precision_target_gets_a_verdict_per_clause(tmp_path, p95, worst, verdict):
    name = "mc_mission_default_dryden_light_imu_aided"
    s = _summary(1000, 1000, 0, 1000)
    s["landing_error"] = dict(s["landing_error"], p95=p95, max=worst)
    s["landing_error_by_phase"] = {"align_end": s["landing_error"],
                                   "at_1m": s["landing_error"]}
    (tmp_path / "out" / "campaigns" / name).mkdir(parents=True)
    (tmp_path / "out" / "campaigns" / name / "summary.json").write_text(json.dumps(s))
    _maker().write_pages(tmp_path / "out", tmp_path / "pages")
    row = [x for x in (tmp_path / "pages" / "reliability.md").read_text().splitlines()
           if x.startswith(f"| `{name}` | 1000 |") and "P95 <=" in x]
    assert len(row) == 1 and row[0].endswith(f"| {verdict} |")
