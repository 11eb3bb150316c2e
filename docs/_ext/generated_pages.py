"""Pages the manual generates at build time (into ``docs/_generated``):
the API reference (one page per sub-package, its modules' docstrings by
autodoc), the command reference (every ``--help``), the scenario reference
(:mod:`scenario_reference`) and the notebooks (copied from ``notebooks/`` to
be executed by myst-nb)."""

from __future__ import annotations

import importlib
import pathlib
import pkgutil
import shutil

import drake_quad

SUBPACKAGES = ("plants", "scenario", "control", "planning", "vision",
               "experiments", "analysis", "mission", "campaigns", "reproduce",
               "cli")


def _modules(package: str) -> list[str]:
    pkg = importlib.import_module(f"drake_quad.{package}")
    names = [pkg.__name__]
    for info in pkgutil.walk_packages(pkg.__path__, pkg.__name__ + "."):
        if info.name.rsplit(".", 1)[-1].startswith("_"):
            continue
        names.append(info.name)
    return sorted(names)


def api_pages(folder: pathlib.Path) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    toc = []
    for sub in SUBPACKAGES:
        lines = [f"drake_quad.{sub}", "=" * (11 + len(sub)), ""]
        for mod in _modules(sub):
            lines += [f".. automodule:: {mod}", "   :members:",
                      "   :show-inheritance:", ""]
        (folder / f"{sub}.rst").write_text("\n".join(lines))
        toc.append(sub)
    index = ["API reference", "=============", "",
             "The package's docstrings, floor by floor (an import only points "
             "down: plants, scenario, control, then planning, vision and "
             "experiments, analysis, mission, campaigns, reproduce, cli). A "
             "system's docstring opens with its port block.", "",
             ".. toctree::", "   :maxdepth: 1", ""]
    index += [f"   {t}" for t in toc]
    (folder / "index.rst").write_text("\n".join(index) + "\n")


def cli_page(path: pathlib.Path) -> None:
    from drake_quad.cli import COMMANDS, build_parser
    parser = build_parser()
    sub = next(a for a in parser._actions if hasattr(a, "choices")
               and isinstance(a.choices, dict))
    lines = ["# Commands", "",
             "Every command is `drake-quad COMMAND`; `drake-quad COMMAND "
             "--help` prints what follows. Exit codes: 0 done, 1 a target or "
             "tolerance missed, 2 bad input (nothing written), 3 a run "
             "stopped by a numerical fault.", "",
             "| command | what it does |", "|---|---|"]
    lines += [f"| [`{n}`](#{n}) | {h} |" for n, (_, h) in COMMANDS.items()]
    lines += ["", "```text", parser.format_help().rstrip(), "```", ""]
    for name in COMMANDS:
        lines += [f"({name})=", f"## {name}", "", "```text",
                  sub.choices[name].format_help().rstrip(), "```", ""]
    path.write_text("\n".join(lines))


def copy_notebooks(src: pathlib.Path, folder: pathlib.Path) -> list[str]:
    folder.mkdir(parents=True, exist_ok=True)
    names = []
    for nb in sorted(src.glob("*.ipynb")):
        shutil.copyfile(nb, folder / nb.name)
        names.append(nb.stem)
    return names


def write_all(docs: pathlib.Path) -> None:
    import scenario_reference
    gen = docs / "_generated"
    if gen.exists():
        shutil.rmtree(gen)
    api_pages(gen / "api")
    cli_page(gen / "cli.md")
    scenario_reference.write_pages(gen / "scenarios")
    names = copy_notebooks(docs.parent / "notebooks", gen / "notebooks")
    lines = ["# Notebooks", "",
             "Executed when the manual is built (short runs: "
             "`DRAKE_QUAD_QUICK=1`, the default of `make docs`; "
             "`make docs QUICK=0` runs them in full). The logic lives in the "
             "package; the notebooks call it.", "",
             "```{toctree}", ":maxdepth: 1", ""] + names + ["```", ""]
    (gen / "notebooks" / "index.md").write_text("\n".join(lines))


__all__ = ["write_all", "drake_quad"]
