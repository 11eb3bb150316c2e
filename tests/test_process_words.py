"""The software speaks only of itself: no tracked text file (code, tests,
notebooks, scenario comments, README, manual) names issue numbers, work
sessions or rounds, branches, commit hashes, people or one-off scripts, nor
cites notes that are not in the repository.

The patterns are written so that this file does not match them itself
(``iss[u]e``: the bracket keeps the word whole only in the text scanned)."""

import pathlib
import re
import subprocess

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]

PATTERNS = {
    "an issue number": r"\b[Ii]ss[u]es?\s*#?\d+|(?<![\w/])#\d{1,4}\b(?!-)",
    "a work session": r"\b[Ss]ess[i]ons?\b",
    "a round of work": r"\b(this|last|earlier|previous|next|first|second|"
                       r"third|fourth|fifth) ro[u]nd\b|\bro[u]nds? of work\b",
    "a branch": r"\b(on|this|that|other) bra[n]ch\b|\bbra[n]ch(es)? [`'\"]"
                r"|\bon ma[i]n\b|\bma[i]n's\b|\bmerged? (with|into) ma[i]n\b"
                r"|\bat ma[i]n\b|\bthe \w+ bra[n]ch\b",
    "a commit hash": r"\b(?=[0-9a-f]*[a-f])(?=[0-9a-f]*[0-9])[0-9a-f]{7,40}\b",
    "a one-off script": r"\bone-of[f]\b",
    "a person": r"\b(engine[e]rs?|the le[a]d|revie[w]ers?)\b",
    "notes outside the repository": r"THESIS_NO[T]ES|DRAKE_NO[T]ES",
    "the history of the code": r"\bprevio[u]sly\b|\bforme[r]ly\b"
                               r"|\bbefore (this|these) chan[g]es?\b",
}
TEXT = (".py", ".md", ".txt", ".yaml", ".yml", ".toml", ".ipynb", ".cfg",
        ".rst", ".html", ".css", "Makefile", "run", ".sh")


def tracked_text_files() -> list[pathlib.Path]:
    try:
        out = subprocess.run(["git", "ls-files"], cwd=ROOT, check=True,
                             capture_output=True, text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        pytest.skip("not a git checkout")
    me = pathlib.Path(__file__).resolve()
    files = [ROOT / f for f in out.splitlines() if f.endswith(TEXT)]
    return [f for f in files if f.is_file() and f.resolve() != me]


def findings(path: pathlib.Path, root: pathlib.Path = ROOT) -> list[str]:
    found = []
    for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(),
                             1):
        if path.suffix == ".ipynb" and re.match(r'\s*"id": "\w+",?$', line):
            continue  # a notebook cell's id
        for what, pattern in PATTERNS.items():
            m = re.search(pattern, line)
            if m:
                found.append(f"{path.relative_to(root)}:{i}: {what} "
                             f"({m.group(0)!r})")
    return found


def test_no_tracked_file_speaks_of_how_it_was_made():
    found = [f for p in tracked_text_files() for f in findings(p)]
    assert found == [], "\n".join(found)


@pytest.mark.parametrize("line, what", [
    ("Target (iss" "ue 7): 99 %", "an issue number"),
    ("measured in the fifth sess" "ion", "a work session"),
    ("the batchspeed bra" "nch timed it", "a branch"),
    ("run at c8463" "82 on the machine", "a commit hash"),
    ("a one-o" "ff script, not kept", "a one-off script"),
    ("other engin" "eers' load", "a person"),
    ("see THESIS_NO" "TES item 4", "notes outside the repository"),
])
def test_the_check_finds_each_kind(tmp_path, line, what):
    f = tmp_path / "x.md"
    f.write_text(f"fine text\n{line}\n")
    assert [what in x for x in findings(f, tmp_path)] == [True]


def test_the_check_leaves_ordinary_words_alone(tmp_path):
    f = tmp_path / "x.md"
    f.write_text("a guard's branch, round-off error, seed 3046945095, "
                 "colour #1f77b4, Drake's RobotLocomotion/drake#10190, "
                 "a rounded value, 2 rounds of search, the main loop\n")
    assert findings(f, tmp_path) == []
