"""The reproduce report, as Markdown (report.md, images linked) and HTML
(report.html, images embedded so the file stands alone):

1. the claims of Sections 6.2-6.4 (drake_quad.reproduce.claims), each with
   the number measured, the threshold and the verdict;
2. all 107 figures of Chapters 4-6 (drake_quad.reproduce.figure_catalog)
   beside the thesis caption: regenerated (image, claim, check, verdict,
   threshold), an illustration with nothing to regenerate (and why), or not
   yet regenerated;
3. extra sections (e.g. the thesis-controller campaign table) as Markdown.
"""

from __future__ import annotations

import base64
import html
import pathlib

from drake_quad.reproduce.figure_catalog import (
    FIGURES, ILLUSTRATIONS, figure_status)
from drake_quad.reproduce.verdicts import figure_number, judge


def _cell(s) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def figure_rows(entries: list[dict]) -> list[dict]:
    """One row per catalogue figure (thesis order), then any entry whose
    figure is not in the catalogue. Each row: figure, caption, status,
    file, claim, check, verdict, threshold."""
    by_number = {}
    for e in entries:
        by_number.setdefault(figure_number(e), e)
    produced = {n: e.get("file", "") for n, e in by_number.items()}
    rows = []
    for number, caption in FIGURES:
        e = by_number.get(number, {})
        status = figure_status(number, produced)
        verdict, threshold = judge(e) if status == "regenerated" else ("", "")
        rows.append(dict(
            figure=f"Fig {number}", caption=caption, status=status,
            file=e.get("file", ""), claim=e.get("claim", ""),
            check=(e.get("check", "") if status != "illustration"
                   else ILLUSTRATIONS[number]),
            verdict=verdict, threshold=threshold))
    known = {n for n, _ in FIGURES}
    for n, e in by_number.items():
        if n not in known:
            v, th = judge(e)
            rows.append(dict(figure=e.get("figure", n), caption="(extra)",
                             status="regenerated", file=e.get("file", ""),
                             claim=e.get("claim", ""),
                             check=e.get("check", ""), verdict=v,
                             threshold=th))
    return rows


def _img_html(out_dir, f) -> str:
    p = out_dir / f if f else None
    if p is None or not p.is_file():
        return ""
    mime = "image/svg+xml" if p.suffix == ".svg" else "image/png"
    data = base64.b64encode(p.read_bytes()).decode()
    return f'<img src="data:{mime};base64,{data}" style="max-width:480px">'


def write_report(entries: list[dict], out_dir: pathlib.Path, *,
                 claims=(), extra_sections=(),
                 title: str = "Thesis figures reproduced") -> tuple:
    """Writes report.md and report.html into ``out_dir``; ``claims``:
    reproduce.claims.Claim rows; ``extra_sections``: (heading, markdown)."""
    out_dir = pathlib.Path(out_dir)
    rows = figure_rows(entries)
    counts = {}
    for r in rows[:len(FIGURES)]:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    verdicts = {}
    for c in claims:
        verdicts[c.verdict] = verdicts.get(c.verdict, 0) + 1
    md = [f"# {title}", ""]
    md += ["## Claims checked by a number", "",
           "Verdicts: " + ", ".join(f"{k} {v}" for k, v in
                                    sorted(verdicts.items())), "",
           "| section | claim | measured | threshold | verdict |",
           "|---|---|---|---|---|"]
    md += [f"| {_cell(c.section)} | {_cell(c.claim)} | {_cell(c.measured)} "
           f"| {_cell(c.threshold)} | **{c.verdict}** |" for c in claims]
    md += ["", f"## Figures of Chapters 4-6 ({len(FIGURES)})", "",
           "Status: " + ", ".join(f"{k} {v}" for k, v in
                                  sorted(counts.items())), "",
           "| figure | thesis caption | status | image | claim | check | "
           "verdict | threshold |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        img = f"![{r['figure']}]({r['file']})" if r["file"] else ""
        md.append(f"| {_cell(r['figure'])} | {_cell(r['caption'])} | "
                  f"{r['status']} | {img} | {_cell(r['claim'])} | "
                  f"{_cell(r['check'])} | {r['verdict']} | "
                  f"{_cell(r['threshold'])} |")
    for heading, text in extra_sections:
        md += ["", f"## {heading}", "", text]
    md_path = out_dir / "report.md"
    md_path.write_text("\n".join(md) + "\n")

    e = html.escape
    claim_rows = "".join(
        f"<tr><td>{e(c.section)}</td><td>{e(c.claim)}</td><td>"
        f"{e(c.measured)}</td><td>{e(c.threshold)}</td><td><b>"
        f"{e(c.verdict)}</b></td></tr>" for c in claims)
    fig_rows = "".join(
        f"<tr><td>{e(r['figure'])}</td><td>{e(r['caption'])}</td><td>"
        f"{e(r['status'])}</td><td>{_img_html(out_dir, r['file'])}</td><td>"
        f"{e(str(r['claim']))}</td><td>{e(str(r['check']))}</td><td>"
        f"{e(r['verdict'])}</td><td>{e(r['threshold'])}</td></tr>"
        for r in rows)
    extra = "".join(f"<h2>{e(h)}</h2><pre>{e(t)}</pre>"
                    for h, t in extra_sections)
    html_path = out_dir / "report.html"
    html_path.write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>"
        f"{e(title)}</title><style>td{{vertical-align:top;padding:4px;"
        "border-bottom:1px solid #ccc}}</style></head><body>"
        f"<h1>{e(title)}</h1><h2>Claims checked by a number</h2><table>"
        "<tr><th>section</th><th>claim</th><th>measured</th><th>threshold"
        f"</th><th>verdict</th></tr>{claim_rows}</table>"
        f"<h2>Figures of Chapters 4-6 ({len(FIGURES)})</h2><table><tr>"
        "<th>figure</th><th>caption</th><th>status</th><th>image</th><th>"
        "claim</th><th>check</th><th>verdict</th><th>threshold</th></tr>"
        f"{fig_rows}</table>{extra}</body></html>\n")
    return md_path, html_path
