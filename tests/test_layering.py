"""The package's layers: every import (module level or inside a function)
points down a floor, and no modules import each other in a loop; and its
classes' size: none runs over MAX_CLASS_LINES lines.

Read from the source with ``ast`` (nothing is imported), so a function-local
import that would hide a cycle at run time is seen like any other, and a
class defined inside a function (a TemplateSystem's ``Impl``) is measured
like a module-level one.
"""

import ast
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1] / "drake_quad"

# The floors, lowest first; a sub-package may import only lower floors
# (and itself). Same floor = independent of each other.
FLOORS = {
    # Range checks: below the plants, whose parameter dataclasses use them
    # (the module imports nothing from drake_quad).
    "checks": -1,
    "plants": 0,
    "scenario": 1,        # YAML loading, shared sections, deprecated keys
    "control": 2,
    "planning": 3, "vision": 3, "experiments": 3,
    "analysis": 4,        # runs and measures experiments; the run guard
    "mission": 5,
    "campaigns": 6,
    "reproduce": 7,       # the thesis report: composes every floor below
    "cli": 8,
}


def _module_name(path: pathlib.Path, root: pathlib.Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def module_graph(root: pathlib.Path = ROOT) -> dict[str, set[str]]:
    """module -> the drake_quad modules it imports (anywhere in the file).
    ``from pkg import name`` with pkg.name a module counts as pkg.name."""
    files = {_module_name(p, root): p for p in root.rglob("*.py")}
    graph = {m: set() for m in files}
    for mod, path in files.items():
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            targets = []
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                base = node.module
                if node.level:
                    pkg = mod.split(".")
                    if not path.name == "__init__.py":
                        pkg = pkg[:-1]
                    base = ".".join(pkg[:len(pkg) - node.level + 1]
                                    + [node.module])
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    targets.append(sub if sub in files else base)
            for t in targets:
                while t and t not in files:   # a name inside a module
                    t = t.rpartition(".")[0]
                if t and t != mod and t.startswith(root.name):
                    graph[mod].add(t)
    return graph


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module
    (Tarjan), each sorted."""
    index, low, stack, on, out = {}, {}, [], set(), []

    def visit(v):
        index[v] = low[v] = len(index)
        stack.append(v)
        on.add(v)
        for w in graph.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            comp = []
            while True:
                w = stack.pop()
                on.discard(w)
                comp.append(w)
                if w == v:
                    break
            if len(comp) > 1:
                out.append(sorted(comp))
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def _package(mod: str) -> str | None:
    parts = mod.split(".")
    return parts[1] if len(parts) > 1 else None


def upward_arrows(graph: dict[str, set[str]], floors=FLOORS
                  ) -> list[str]:
    """Imports from a sub-package to one on the same or a higher floor
    (other than itself); a sub-package missing from ``floors`` is one."""
    bad = []
    for a, targets in sorted(graph.items()):
        pa = _package(a)
        for b in sorted(targets):
            pb = _package(b)
            if pa is None or pb is None or pa == pb:
                continue
            if pa not in floors or pb not in floors:
                bad.append(f"{a} -> {b}: sub-package without a floor")
            elif floors[pb] >= floors[pa]:
                bad.append(f"{a} (floor {floors[pa]}) -> {b} "
                           f"(floor {floors[pb]})")
    return bad


def test_no_import_cycles():
    assert cycles(module_graph()) == []


def test_no_import_runs_up_a_floor():
    assert upward_arrows(module_graph()) == []


def test_every_sub_package_has_a_floor():
    packages = {p.name for p in ROOT.iterdir()
                if (p / "__init__.py").is_file()}
    assert packages == set(FLOORS)


def test_the_checks_catch_a_cycle_and_an_upward_arrow(tmp_path):
    # A small package with both faults, one of them a function-local
    # import (the kind that hides a cycle at run time).
    pkg = tmp_path / "drake_quad"
    for sub in ("plants", "control"):
        (pkg / sub).mkdir(parents=True)
        (pkg / sub / "__init__.py").write_text("")
    (pkg / "__init__.py").write_text("")
    (pkg / "plants" / "a.py").write_text(
        "def f():\n    from drake_quad.control.b import g\n")
    (pkg / "control" / "b.py").write_text(
        "from drake_quad.plants import a\n\ndef g():\n    pass\n")
    graph = module_graph(pkg)
    assert graph["drake_quad.plants.a"] == {"drake_quad.control.b"}
    assert cycles(graph) == [["drake_quad.control.b",
                              "drake_quad.plants.a"]]
    assert upward_arrows(graph) == [
        "drake_quad.plants.a (floor 0) -> drake_quad.control.b (floor 2)"]


@pytest.mark.parametrize("mod", ["drake_quad.experiments.diagrams",
                                 "drake_quad.mission.diagram"])
def test_closed_loop_factories_sit_above_control(mod):
    graph = module_graph()
    assert any(t.startswith("drake_quad.control") for t in graph[mod])
    assert FLOORS[_package(mod)] > FLOORS["control"]


# [lines] the longest a class may be (from its ``class`` line, decorators
# excluded, to its last line).
MAX_CLASS_LINES = 300


def long_classes(root: pathlib.Path = ROOT,
                 limit: int = MAX_CLASS_LINES) -> dict[str, int]:
    """module.Qualified.Name -> lines of every class longer than ``limit``
    lines (nested in classes or functions too)."""
    out = {}

    def visit(node, prefix):
        for child in ast.iter_child_nodes(node):
            name = prefix
            if isinstance(child, (ast.ClassDef, ast.FunctionDef,
                                  ast.AsyncFunctionDef)):
                name = f"{prefix}.{child.name}"
            if isinstance(child, ast.ClassDef):
                lines = child.end_lineno - child.lineno + 1
                if lines > limit:
                    out[name] = lines
            visit(child, name)

    for path in sorted(root.rglob("*.py")):
        visit(ast.parse(path.read_text(), str(path)),
              _module_name(path, root))
    return out


def test_no_class_runs_over_the_limit():
    assert long_classes() == {}


def test_the_class_check_measures_nested_classes(tmp_path):
    # A 3-line class and a 4-line one inside a function (a TemplateSystem's
    # Impl).
    pkg = tmp_path / "drake_quad"
    pkg.mkdir()
    (pkg / "m.py").write_text(
        "class Short:\n"
        "    a = 1\n"
        "    b = 2\n"
        "\n\n"
        "def Template_(T):\n"
        "    class Impl:\n"
        "        a = 1\n"
        "        b = 2\n"
        "        c = 3\n"
        "    return Impl\n")
    assert long_classes(pkg, limit=3) == {"drake_quad.m.Template_.Impl": 4}
    assert long_classes(pkg, limit=2) == {"drake_quad.m.Short": 3,
                                          "drake_quad.m.Template_.Impl": 4}
    assert long_classes(pkg, limit=4) == {}
