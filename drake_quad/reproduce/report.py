"""The reproduce report: ``report.md`` (images linked), ``report.html``
(images embedded so the file stands alone) and ``claims.json`` (every row's
values, rule and verdict, for a reader who recomputes them):

1. the claims of Sections 6.2-6.6 and 7.1-7.2, each with the thesis phrase
   it reads (quote and location), the values measured, the rule written
   before the run and the verdict that rule gives those values;
2. all 107 figures of Chapters 4-6 beside the thesis caption: regenerated
   (image, claim, check, values, verdict, threshold; one row per flight
   where a claim is flown two ways), an illustration with nothing to
   regenerate (and why), or not yet regenerated;
3. extra sections (the thesis-controller campaign table, the deviations,
   the sentences read without a measurable claim) as Markdown.
"""

from __future__ import annotations

import base64
import enum
import html
import json
import pathlib

from drake_quad.reproduce.figure_catalog import (
    FIGURES, ILLUSTRATIONS, figure_status)
from drake_quad.reproduce.rules import values_text
from drake_quad.reproduce.verdicts import figure_number, judge


def _cell(s) -> str:
    return str(s).replace("|", "\\|").replace("\n", " ")


def _values(entry) -> str:
    rule, values = entry.get("rule"), entry.get("values")
    if rule is None:
        return ""
    if values is None:
        return "not produced here"
    return values_text(values, rule.names)


def figure_rows(entries: list[dict]) -> list[dict]:
    """One row per catalogue figure and flight (thesis order), then any
    entry whose figure is not in the catalogue. Each row: figure, caption,
    status, file, claim, variant, check, values, verdict, threshold."""
    by_number = {}
    for e in entries:
        by_number.setdefault(figure_number(e), []).append(e)
    produced = {n: es[0].get("file", "") for n, es in by_number.items()}
    rows = []

    def row(number, caption, status, e):
        verdict, threshold = judge(e) if status == "regenerated" else ("", "")
        return dict(
            figure=f"Fig {number}", caption=caption, status=status,
            file=e.get("file", ""), claim=e.get("claim", ""),
            variant=e.get("variant", ""),
            check=(e.get("check", "") if status != "illustration"
                   else ILLUSTRATIONS[number]),
            values=_values(e) if status == "regenerated" else "",
            verdict=verdict, threshold=threshold)
    for number, caption in FIGURES:
        status = figure_status(number, produced)
        for e in by_number.get(number, [{}]):
            rows.append(row(number, caption, status, e))
    known = {n for n, _ in FIGURES}
    for n, es in by_number.items():
        if n not in known:
            rows += [row(n, "(extra)", "regenerated", e) for e in es]
    return rows


def _img_html(out_dir, f) -> str:
    p = out_dir / f if f else None
    if p is None or not p.is_file():
        return ""
    mime = "image/svg+xml" if p.suffix == ".svg" else "image/png"
    data = base64.b64encode(p.read_bytes()).decode()
    return f'<img src="data:{mime};base64,{data}" style="max-width:480px">'


def _json_value(v):
    if isinstance(v, enum.Enum):
        return {"enum": type(v).__name__, "name": v.name}
    if isinstance(v, bool):
        return v
    if isinstance(v, (int, float)):
        return float(v) if isinstance(v, float) else int(v)
    return str(v)


def _json_rule(rule) -> dict:
    def b(x):
        return {"value": x.value, "op": x.op, "limit": _json_value(x.limit)}
    return {"agree": [b(x) for x in rule.agree],
            "partly": [[b(x) for x in g] for g in rule.partly],
            "phrase": {"quote": rule.phrase.quote,
                       "location": rule.phrase.location}}


def claims_json(claims, entries) -> dict:
    rows = []
    for c in claims:
        rows.append({"kind": "claim", "key": c.key, "section": c.section,
                     "variant": c.variant, "verdict": c.verdict,
                     "rule": _json_rule(c.rule),
                     "values": (None if c.values is None else
                                {k: _json_value(v) for k, v in
                                 c.values.items()})})
    for e in entries:
        rule = e.get("rule")
        if rule is None:
            continue
        v = e.get("values")
        rows.append({"kind": "figure", "key": e.get("figure", ""),
                     "variant": e.get("variant", ""),
                     "verdict": judge(e)[0], "rule": _json_rule(rule),
                     "values": (None if v is None else
                                {k: _json_value(x) for k, x in v.items()})})
    return {"rows": rows}


def write_report(entries: list[dict], out_dir: pathlib.Path, *,
                 claims=(), extra_sections=(),
                 title: str = "Thesis figures reproduced") -> tuple:
    """Writes report.md, report.html and claims.json into ``out_dir``;
    ``claims``: reproduce.claim.Claim rows; ``extra_sections``: (heading,
    markdown)."""
    out_dir = pathlib.Path(out_dir)
    rows = figure_rows(entries)
    counts, seen = {}, set()
    for r in rows:
        if r["figure"] in seen or r["caption"] == "(extra)":
            continue
        seen.add(r["figure"])
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    verdicts = {}
    for c in claims:
        verdicts[c.verdict] = verdicts.get(c.verdict, 0) + 1
    md = [f"# {title}", ""]
    md += ["## Claims checked by a number", "",
           "Verdicts: " + ", ".join(f"{k} {v}" for k, v in
                                    sorted(verdicts.items())), "",
           "Each rule (threshold) was written before the run beside the "
           "thesis phrase it reads; the verdict is that rule applied to the "
           "values in the 'values judged' column (claims.json holds them "
           "at full precision).", "",
           "| section | thesis phrase | location | claim | flight | measured "
           "| values judged | threshold | verdict |",
           "|---|---|---|---|---|---|---|---|---|"]
    md += [f"| {_cell(c.section)} | \"{_cell(c.phrase.quote)}\" | "
           f"{_cell(c.phrase.location)} | {_cell(c.claim)} | "
           f"{_cell(c.variant)} | {_cell(c.measured)} | "
           f"{_cell(c.values_text())} | {_cell(c.threshold)} | "
           f"**{c.verdict}** |" for c in claims]
    md += ["", f"## Figures of Chapters 4-6 ({len(FIGURES)})", "",
           "Status: " + ", ".join(f"{k} {v}" for k, v in
                                  sorted(counts.items())), "",
           "| figure | thesis caption | status | image | claim | flight | "
           "check | values judged | verdict | threshold |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        img = f"![{r['figure']}]({r['file']})" if r["file"] else ""
        md.append(f"| {_cell(r['figure'])} | {_cell(r['caption'])} | "
                  f"{r['status']} | {img} | {_cell(r['claim'])} | "
                  f"{_cell(r['variant'])} | {_cell(r['check'])} | "
                  f"{_cell(r['values'])} | {r['verdict']} | "
                  f"{_cell(r['threshold'])} |")
    for heading, text in extra_sections:
        md += ["", f"## {heading}", "", text]
    md_path = out_dir / "report.md"
    md_path.write_text("\n".join(md) + "\n")
    (out_dir / "claims.json").write_text(json.dumps(
        claims_json(claims, entries), indent=1) + "\n")

    e = html.escape
    claim_rows = "".join(
        f"<tr><td>{e(c.section)}</td><td>&ldquo;{e(c.phrase.quote)}&rdquo;"
        f"<br><small>{e(c.phrase.location)}</small></td><td>{e(c.claim)}"
        f"</td><td>{e(c.variant)}</td><td>{e(c.measured)}</td><td>"
        f"{e(c.values_text())}</td><td>{e(c.threshold)}</td><td><b>"
        f"{e(c.verdict)}</b></td></tr>" for c in claims)
    fig_rows = "".join(
        f"<tr><td>{e(r['figure'])}</td><td>{e(r['caption'])}</td><td>"
        f"{e(r['status'])}</td><td>{_img_html(out_dir, r['file'])}</td><td>"
        f"{e(str(r['claim']))}</td><td>{e(r['variant'])}</td><td>"
        f"{e(str(r['check']))}</td><td>{e(r['values'])}</td><td>"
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
        "<tr><th>section</th><th>thesis phrase</th><th>claim</th><th>flight"
        "</th><th>measured</th><th>values judged</th><th>threshold</th><th>"
        f"verdict</th></tr>{claim_rows}</table>"
        f"<h2>Figures of Chapters 4-6 ({len(FIGURES)})</h2><table><tr>"
        "<th>figure</th><th>caption</th><th>status</th><th>image</th><th>"
        "claim</th><th>flight</th><th>check</th><th>values judged</th><th>"
        "verdict</th><th>threshold</th></tr>"
        f"{fig_rows}</table>{extra}</body></html>\n")
    return md_path, html_path
