"""No dangling reference in the README and the manual's written pages:
every file path they name exists, every ``module.py: Name`` names something
defined in that module, every relative Markdown link and image points at a
file, and the README stays a one-screen front page."""

import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PAGES = [ROOT / "README.md"] + sorted(
    p for p in (ROOT / "docs").glob("*.md"))
# `plants/mixer.py: RotorMixer, rotor_speeds_from_U` or `tests/x.py`
CODE_REF = re.compile(r"`((?:drake_quad/|tests/|docs/|notebooks/)?"
                      r"[\w/]+\.(?:py|yaml|ipynb|md))(?::\s*([^`]*))?`")
LINK = re.compile(r"!?\[[^\]]*\]\(([^)#\s]+)(?:#[^)]*)?\)")


def _resolve(path: str) -> pathlib.Path | None:
    for base in (ROOT, ROOT / "drake_quad", ROOT / "drake_quad" / "scenarios"):
        if (base / path).exists():
            return base / path
    if "/" not in path:  # a bare module name, e.g. `fast.py` after `control/`
        found = sorted((ROOT / "drake_quad").rglob(path))
        return found[0] if found else None
    return None


def _refs():
    for page in PAGES:
        for m in CODE_REF.finditer(page.read_text()):
            yield page, m.group(1), m.group(2)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_named_file_and_name_exists(page):
    bad = []
    for m in CODE_REF.finditer(page.read_text()):
        path, names = m.group(1), m.group(2)
        found = _resolve(path)
        if found is None:
            bad.append(f"{path}: no such file")
            continue
        if names and found.suffix == ".py":
            text = found.read_text()
            for item in names.split("(")[0].split(","):
                m2 = re.match(r"\s*([A-Za-z_][A-Za-z_0-9]*)", item)
                if not m2:
                    continue
                name = m2.group(1)
                if not re.search(rf"\b(def|class) {name}\b"
                                 rf"|^\s*{name}\b\s*[:=]|\b{name}\s*=",
                                 text, re.M):
                    bad.append(f"{path}: {name} is not defined there")
    assert bad == [], f"{page.name}: " + "; ".join(bad)


# Pages written when the manual builds (docs/_ext/generated_pages.py); the
# build itself (sphinx -W) refuses a link to one that is not generated.
GENERATED = "_generated/"


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_every_relative_link_points_at_a_file(page):
    bad = [link for link in LINK.findall(page.read_text())
           if "://" not in link and not link.startswith(GENERATED)
           and not (page.parent / link).exists()]
    assert bad == [], f"{page.name}: {bad}"


def test_the_readme_is_one_screen_with_a_picture():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 150
    assert re.search(r"!\[[^\]]*\]\(docs/images/\w+\.png\)", text)
    assert max(len(line) for line in text.splitlines()) <= 300
