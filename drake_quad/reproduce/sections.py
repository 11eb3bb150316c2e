"""What ``drake-quad reproduce`` assembles: the modules that draw the
figures (each ``reproduce(out_dir, quick) -> list[dict]``, in report order)
and the report's sections after the figures."""

from __future__ import annotations

import pathlib

MODULES = (
    "drake_quad.reproduce.chapter6",
    "drake_quad.reproduce.figures",
    "drake_quad.reproduce.trajopt_figures",
    "drake_quad.reproduce.vision_figures",
)


def coverage_markdown() -> str:
    from drake_quad.reproduce.claims import coverage
    rows = sorted(coverage(), key=lambda x: (x[0].line, x[0].quote))
    lines = ["Every sentence of Sections 6.2-6.6 and 7.1-7.2 with a claim, "
             "and what reads it:", "",
             "| location | thesis phrase | read by |", "|---|---|---|"]
    lines += [f"| {p.location} | \"{p.quote}\" | {by} |" for p, by in rows]
    return "\n".join(lines)


def report_sections(campaigns: pathlib.Path | None):
    """([(heading, markdown)], trial rows): the trial table (from
    ``campaigns`` or the committed results), the deviations and the
    coverage of the thesis's sentences."""
    from drake_quad.reproduce.deviations import deviations_markdown
    from drake_quad.reproduce.trial import trial_section, trial_table
    _, rows = trial_table(campaigns)
    return ([trial_section(campaigns),
             ("Deviations the verdicts rest on", deviations_markdown()),
             ("What reads each thesis sentence", coverage_markdown())], rows)
