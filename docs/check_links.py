"""No link of the built manual dangles (``make docs`` runs it after the
build): every relative ``href`` and ``src`` of every HTML page names a file
of the build, and every ``#anchor`` an id of its page.

    python docs/check_links.py docs/_build/html

External links (``http:``, ``https:``, ``mailto:``) are not fetched: the
machines reach no network but the package registries.
"""

from __future__ import annotations

import html.parser
import pathlib
import sys
import urllib.parse


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.links, self.ids = [], set()

    def handle_starttag(self, tag, attrs):
        a = dict(attrs)
        if "id" in a:
            self.ids.add(a["id"])
        if tag == "a" and "name" in a:
            self.ids.add(a["name"])
        for key in ("href", "src"):
            if a.get(key):
                self.links.append(a[key])


def _parse(path: pathlib.Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8", errors="replace"))
    return page


def dangling(root: pathlib.Path) -> list[str]:
    root = root.resolve()
    pages = {p: _parse(p) for p in root.rglob("*.html")}
    bad = []
    for page, parsed in pages.items():
        for link in parsed.links:
            url = urllib.parse.urlparse(link)
            if url.scheme or link.startswith("//") or link.startswith("data:"):
                continue
            target = page if not url.path else \
                (page.parent / urllib.parse.unquote(url.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if not target.exists():
                bad.append(f"{page.relative_to(root)}: {link} (no such file)")
                continue
            if url.fragment and target.suffix == ".html":
                ids = pages[target].ids if target in pages else set()
                if url.fragment not in ids:
                    bad.append(f"{page.relative_to(root)}: {link} (no such "
                               "anchor)")
    return bad


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    root = pathlib.Path(argv[0] if argv else "docs/_build/html")
    if not root.is_dir():
        print(f"check_links: {root} is not a built manual", file=sys.stderr)
        return 2
    bad = dangling(root)
    for b in bad:
        print(f"dangling: {b}", file=sys.stderr)
    n = sum(1 for _ in root.rglob("*.html"))
    print(f"check_links: {n} pages, {len(bad)} dangling links")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
