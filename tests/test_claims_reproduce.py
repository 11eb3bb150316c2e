"""The whole ``drake-quad reproduce --quick`` path: every one of the 107
figures of Chapters 4-6 beside its thesis caption, every regenerated figure
with its file and a verdict, every claim row quoting its thesis phrase with
its location, no verdict contradicted by its own values (claims.json walked
by the evaluator of tests/claim_rows.py), every third-person
render showing the vehicle, and the trial table from the committed
results."""

import json
import re

import pytest

from drake_quad.cli import main
from drake_quad.reproduce.figure_catalog import FIGURES, ILLUSTRATIONS
from drake_quad.reproduce.render_figures import (
    CAPSULE_PIXELS, MISSION_VIEWS, VEHICLE_WIDTH_SHARE)
from claim_rows import walk

VERDICTS = {"agree", "disagree", "partly", "not run"}


def _table(md: str, heading: str) -> list[list[str]]:
    part = md.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    rows = [r for r in part.splitlines() if r.startswith("| ")]
    return [[c.strip() for c in re.split(r"(?<!\\)\|", r)[1:-1]]
            for r in rows[1:]]


@pytest.mark.slow
def test_reproduce_quick_lists_every_figure_and_claim_judged(tmp_path):
    assert main(["reproduce", "--quick", "--out", str(tmp_path),
                 "--campaigns", str(tmp_path / "no_campaigns")]) == 0
    md = (tmp_path / "report.md").read_text()
    assert (tmp_path / "report.html").is_file()

    rows, wrong = walk(tmp_path / "claims.json")
    assert wrong == []
    assert sum(r["kind"] == "claim" for r in rows) >= 40

    claims = _table(md, "Claims checked by a number")
    for row in claims:
        section, quote, location, claim, flight, measured, values, \
            threshold, verdict = row
        assert verdict.strip("*") in VERDICTS, row
        assert quote.startswith('"') and len(quote) > 12, row
        assert re.match(r"Section \d\.\d(\.\d)?, pp?\. \d+(-\d+)?, line "
                        r"\d+$", location), row
        assert threshold.startswith("agree if"), row
        if verdict.strip("*") != "not run":
            assert re.search(r"\w+ = \S", values), row

    figures = _table(md, f"Figures of Chapters 4-6 ({len(FIGURES)})")
    by_number = {}
    for r in figures:
        by_number.setdefault(r[0].replace("Fig ", ""), []).append(r)
    assert len(FIGURES) == 107
    for number, caption in FIGURES:
        for row in by_number[number]:
            assert row[1] == caption.replace("|", "\\|")
            if number in ILLUSTRATIONS:
                assert row[2] == "illustration" and row[6], row
                continue
            assert row[2] == "regenerated", row
            f = re.search(r"\]\(([^)]+)\)", row[3]).group(1)
            assert (tmp_path / f).is_file() and (tmp_path / f).stat().st_size
            assert row[8] in VERDICTS, row
            assert row[9].startswith("agree if"), row
    # The landing's figures show both flights, each judged.
    for n in ("6.52", "6.53", "6.54", "6.56"):
        assert {r[5] for r in by_number[n]} == {
            "as written (ESO from F^ = 0)",
            "as the thesis describes (ESO from F^ = -g)"}, n
    assert by_number["5.6"][0][2] == "illustration"

    # Every third-person render shows the vehicle and the capsule.
    figs = {r["key"]: r for r in rows if r["kind"] == "figure"}
    for number, *_ in MISSION_VIEWS:
        v = figs[f"Fig {number}"]["values"]
        assert v["vehicle_width_share"] >= VEHICLE_WIDTH_SHARE, number
        assert v["capsule_pixels"] >= CAPSULE_PIXELS, number

    assert "## The thesis's controllers on trial" in md
    trial_rows = _table(md, "The thesis's controllers on trial")
    landing = [r for r in trial_rows if "retrieval landings" in r[0]]
    assert landing and all(r[2] == "300" for r in landing)
    assert all("committed results" in r[-1] for r in landing)
    assert "## Deviations the verdicts rest on" in md
    assert json.loads((tmp_path / "claims.json").read_text())["rows"]
