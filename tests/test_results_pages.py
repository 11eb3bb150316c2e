"""The manual's results pages come from the commands' outputs
(docs/make_results.py): a page whose outputs are missing names the command
that makes them; a page whose outputs exist shows what they hold."""

import importlib.util
import json
import pathlib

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
