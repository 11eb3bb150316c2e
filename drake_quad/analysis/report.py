"""The reproduce report: each figure beside the thesis's claim and the number
that checks it, as Markdown (report.md, images linked) and HTML (report.html,
images embedded so the file stands alone)."""

from __future__ import annotations

import base64
import html
import pathlib


def write_report(entries: list[dict], out_dir: pathlib.Path, *,
                 title: str = "Thesis figures reproduced") -> tuple:
    """Writes report.md and report.html into ``out_dir``."""
    out_dir = pathlib.Path(out_dir)
    md = [f"# {title}", "",
          "Each row: the figure as regenerated, the thesis's claim, and the "
          "number measured on this run that checks it.", "",
          "| figure | image | claim | check |", "|---|---|---|---|"]
    rows = []
    for e in entries:
        f = e.get("file", "")
        img_md = f"![{e['figure']}]({f})" if f else "(not produced)"
        cell = lambda s: str(s).replace("|", "\\|").replace("\n", " ")  # noqa
        md.append(f"| {cell(e['figure'])} | {img_md} | {cell(e['claim'])} "
                  f"| {cell(e['check'])} |")
        img_html = "(not produced)"
        p = out_dir / f if f else None
        if p is not None and p.is_file():
            data = base64.b64encode(p.read_bytes()).decode()
            img_html = (f'<img src="data:image/png;base64,{data}" '
                        f'style="max-width:520px">')
        rows.append(f"<tr><td>{html.escape(e['figure'])}</td><td>{img_html}"
                    f"</td><td>{html.escape(str(e['claim']))}</td>"
                    f"<td>{html.escape(str(e['check']))}</td></tr>")
    md_path = out_dir / "report.md"
    md_path.write_text("\n".join(md) + "\n")
    html_path = out_dir / "report.html"
    html_path.write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>"
        f"{html.escape(title)}</title><style>td{{vertical-align:top;"
        "padding:4px;border-bottom:1px solid #ccc}}</style></head><body>"
        f"<h1>{html.escape(title)}</h1><table><tr><th>figure</th><th>image"
        "</th><th>claim</th><th>check</th></tr>" + "".join(rows)
        + "</table></body></html>\n")
    return md_path, html_path
