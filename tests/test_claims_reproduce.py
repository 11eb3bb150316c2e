"""The whole ``drake-quad reproduce --quick`` path: every one of the 107
figures of Chapters 4-6 is listed beside its thesis caption, every figure
marked regenerated has its file, every claim and figure row carries a
verdict and its threshold, and the campaign section is there."""

import re
import pytest

from drake_quad.reproduce.figure_catalog import FIGURES, ILLUSTRATIONS
from drake_quad.cli import main

VERDICTS = {"agree", "disagree", "partly"}


def _table(md: str, heading: str) -> list[list[str]]:
    part = md.split(f"## {heading}", 1)[1].split("\n## ", 1)[0]
    rows = [r for r in part.splitlines() if r.startswith("| ")]
    # Split on unescaped pipes.
    return [[c.strip() for c in re.split(r"(?<!\\)\|", r)[1:-1]]
            for r in rows[1:]]  # skip the header (the --- row has no "| ")


@pytest.mark.slow
def test_reproduce_quick_lists_every_figure_with_a_verdict(tmp_path):
    assert main(["reproduce", "--quick", "--out", str(tmp_path),
                 "--campaigns", str(tmp_path / "no_campaigns")]) == 0
    md = (tmp_path / "report.md").read_text()
    assert (tmp_path / "report.html").is_file()

    claims = _table(md, "Claims checked by a number")
    assert len(claims) >= 14
    for row in claims:
        section, claim, measured, threshold, verdict = row
        assert verdict.strip("*") in VERDICTS, row
        assert re.search(r"\d", measured), row          # a number
        assert threshold.startswith("agree if"), row
        assert re.match(r"\d\.\d", section), row        # cites a section

    figures = _table(md, f"Figures of Chapters 4-6 ({len(FIGURES)})")
    by_number = {r[0].replace("Fig ", ""): r for r in figures}
    assert len(FIGURES) == 107
    for number, caption in FIGURES:
        row = by_number[number]
        assert row[1] == caption.replace("|", "\\|")
        status = row[2]
        if number in ILLUSTRATIONS:
            assert status == "illustration" and row[5], row
            continue
        assert status == "regenerated", row
        f = re.search(r"\]\(([^)]+)\)", row[3]).group(1)
        assert (tmp_path / f).is_file() and (tmp_path / f).stat().st_size, f
        assert row[6] in VERDICTS, row
        assert row[7].startswith("agree if"), row

    assert "## The thesis's controllers on trial" in md
    assert "not run" in md      # no campaign outputs in this folder
