"""The scenario reference, generated from the typed dataclasses.

For every kind of scenario file (``drake_quad.cli.kinds``) one page: every
field, nested sections included, with its type, unit, default, checked
range and source. Unit and text come from the comment block above the field
(``# [unit] what it is (Table 6.1)``); the source is the thesis reference
found in that text (Eq, Table, Section, Fig) or "project choice"; the range
is recorded by running the kind's own validation on the defaults with the
range checks of :mod:`drake_quad.checks.ranges` watched, so it is the
range the loader enforces.
"""

from __future__ import annotations

import ast
import dataclasses
import importlib
import inspect
import re
import sys
import textwrap
import typing

from drake_quad.checks import ranges as checks

THESIS_REF = re.compile(
    r"\b(Eqs?\.? ?[0-9][0-9.]*(?:[-/][0-9.]+)?|Tables? [0-9][0-9.]*(?:[-/][0-9.]+)?"
    r"|Sections? [0-9][0-9.]*|Figs? [0-9][0-9.]*(?:[-/][0-9.]+)?"
    r"|[0-9]\.[0-9]+(?:\.[0-9]+)?(?= ?[:)]))")
UNIT = re.compile(r"^\s*\[([^\]]*)\]\s*")


def field_comments(cls) -> dict[str, str]:
    """field name -> the comment block just above it in the class body."""
    out = {}
    for klass in reversed(cls.__mro__):
        if not dataclasses.is_dataclass(klass):
            continue
        try:
            source = textwrap.dedent(inspect.getsource(klass))
        except (OSError, TypeError):
            continue
        lines = source.splitlines()
        tree = ast.parse(source)
        body = tree.body[0].body if tree.body else []
        for node in body:
            if not isinstance(node, ast.AnnAssign) or \
                    not isinstance(node.target, ast.Name):
                continue
            block, i = [], node.lineno - 2
            while i >= 0 and lines[i].strip().startswith("#"):
                block.insert(0, lines[i].strip().lstrip("#").strip())
                i -= 1
            trailing = lines[node.lineno - 1].split("#", 1)
            if not block and len(trailing) == 2 and \
                    "=" in trailing[0]:
                block = [trailing[1].strip()]
            out[node.target.id] = " ".join(block)
    return out


def type_text(tp) -> str:
    origin = typing.get_origin(tp)
    args = typing.get_args(tp)
    if origin is typing.Union or (origin is not None and
                                  getattr(origin, "__name__", "") == "UnionType"):
        inner = [a for a in args if a is not type(None)]
        text = " | ".join(type_text(a) for a in inner)
        return f"{text} | null" if len(inner) < len(args) else text
    if origin in (list, typing.List):
        return f"list[{type_text(args[0])}]" if args else "list"
    if origin in (dict, typing.Dict):
        return f"dict[{type_text(args[0])}, {type_text(args[1])}]"
    return getattr(tp, "__name__", str(tp))


def _default(f) -> object:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        return f.default_factory()
    return dataclasses.MISSING


def default_text(value) -> str:
    if value is dataclasses.MISSING:
        return "(required)"
    if dataclasses.is_dataclass(value) or hasattr(value, "__fields__"):
        return "(section)"
    text = repr(value) if not isinstance(value, str) else f'"{value}"'
    text = "null" if value is None else text
    text = {"True": "true", "False": "false"}.get(text, text)
    return text if len(text) <= 48 else text[:45] + "..."


def _inner_schema(tp):
    for t in (tp, *typing.get_args(tp)):
        if dataclasses.is_dataclass(t) or (hasattr(t, "__fields__") and
                                           isinstance(t, type)):
            return t
        for u in typing.get_args(t):
            if dataclasses.is_dataclass(u):
                return u
    return None


def _num(x) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def record_ranges(validate, *args) -> dict[str, str]:
    """Runs ``validate(*args)`` with every ``check_*`` of
    drake_quad.checks.ranges watched; returns field path -> range text."""
    seen: dict[str, str] = {}

    def watch(name, fn):
        def wrapped(path, value, *rest, **kw):
            lo, hi = (rest + (None, None))[:2] if name != "check_choice" \
                else (None, None)
            if name == "check_choice":
                seen.setdefault(path, ", ".join(map(str, rest[0])))
            elif name == "check_vector":
                size, lo, hi = (rest + (None, None, None))[:3]
                seen.setdefault(path, f"{size} values in [{_num(lo)}, "
                                      f"{_num(hi)}]")
            elif isinstance(lo, (int, float)) and isinstance(hi, (int, float)):
                left = "(" if kw.get("lo_open") else "["
                right = ")" if kw.get("hi_open") else "]"
                unit = f" {kw['unit']}" if kw.get("unit") else ""
                seen.setdefault(path, f"{left}{_num(lo)}, {_num(hi)}{right}"
                                      f"{unit}")
            return fn(path, value, *rest, **kw)
        return wrapped

    originals = {n: getattr(checks, n) for n in dir(checks)
                 if n.startswith("check_")}
    patched = []
    for mod in list(sys.modules.values()):
        if not getattr(mod, "__name__", "").startswith("drake_quad"):
            continue
        for n, fn in originals.items():
            if getattr(mod, n, None) is fn:
                setattr(mod, n, watch(n, fn))
                patched.append((mod, n, fn))
    try:
        validate(*args)
    except Exception:  # a default that validation refuses: ranges so far
        pass
    finally:
        for mod, n, fn in patched:
            setattr(mod, n, fn)
    return seen


def _cell(text: str) -> str:
    return str(text).replace("|", "\\|").replace("\n", " ")


def source_of(text: str) -> str:
    refs = THESIS_REF.findall(text)
    if refs:
        return ", ".join(dict.fromkeys(r.strip() for r in refs))
    if re.search(r"project choice|not in the thesis|beyond the thesis",
                 text, re.I):
        return "project choice"
    return "-"


def field_rows(schema, prefix: str, ranges: dict, rows: list, depth=0,
               instance=None):
    """Appends one row per field of ``schema`` (and of its sections);
    ``instance`` is the schema's default value (where it has one)."""
    if instance is None:
        try:
            instance = schema()
        except Exception:  # a schema without defaults for every field
            instance = None
    hints = typing.get_type_hints(schema)
    comments = field_comments(schema) if dataclasses.is_dataclass(schema) \
        else {}
    fields = dataclasses.fields(schema) if dataclasses.is_dataclass(schema) \
        else list(getattr(schema, "__fields__", ()))
    for f in fields:
        tp = hints.get(f.name, getattr(f, "type", object))
        text = comments.get(f.name, "")
        unit = ""
        m = UNIT.match(text)
        if m:
            unit, text = m.group(1), text[m.end():]
        if not text and not dataclasses.is_dataclass(schema):
            text = f"a field of Drake's `{schema.__name__}`"
        path = f"{prefix}.{f.name}"
        default = getattr(instance, f.name, dataclasses.MISSING) \
            if instance is not None else (
                _default(f) if dataclasses.is_dataclass(schema)
                else dataclasses.MISSING)
        rng = ranges.get(path) or next(
            (v for k, v in ranges.items() if k.startswith(path + "[")), "")
        rows.append((depth, path, type_text(tp), unit, default_text(default),
                     rng or "-", source_of(text), text))
        inner = _inner_schema(tp)
        if inner is not None and depth < 4 and inner is not schema:
            sub = default if isinstance(default, inner) else None
            field_rows(inner, path, ranges, rows, depth + 1, sub)


def kind_page(kind: str, schema, root: str, validate=None) -> str:
    from drake_quad.cli.kinds import KINDS
    command, what = KINDS[kind]
    ranges = {}
    if validate is not None:
        try:
            ranges = record_ranges(validate, schema())
        except Exception:
            ranges = {}
    rows: list = []
    field_rows(schema, root, ranges, rows)
    lines = [f"# {kind} scenarios", "",
             f"{what[0].upper() + what[1:]}; read by `{command} SCENARIO`. "
             f"The format is the dataclass "
             f"`{schema.__module__}.{schema.__qualname__}`: a file sets any "
             "of these fields, the rest keep their defaults; an unknown "
             "field or a value outside its range is refused naming the "
             "field. Shipped files of this kind: "
             "`drake-quad scenarios --kind " + kind + "`.", "",
             "| field | type | unit | default | range | source | meaning |",
             "|---|---|---|---|---|---|---|"]
    for depth, path, tp, unit, default, rng, src, text in rows:
        lines.append(f"| `{path}` | {_cell(tp)} | {_cell(unit) or '-'} | "
                     f"`{_cell(default)}` | {_cell(rng)} | {_cell(src)} | "
                     f"{_cell(text)} |")
    return "\n".join(lines) + "\n"


def _validators():
    """kind -> (root of the error paths, a function validating a schema
    instance)."""
    exp = importlib.import_module("drake_quad.experiments.scenario")
    mis = importlib.import_module("drake_quad.mission.scenario")
    mcs = importlib.import_module("drake_quad.campaigns.mc_schema")
    traj = importlib.import_module("drake_quad.planning.scenario")
    tra = importlib.import_module("drake_quad.planning.transit_scenario")
    tun = importlib.import_module("drake_quad.campaigns.tune_scenario")
    return {"closed-loop": ("scenario", exp.validate),
            "mission": ("mission", mis.validate),
            "montecarlo": ("montecarlo", mcs.validate_montecarlo),
            "trajopt": ("trajopt", traj.to_problem),
            "transit": ("transit", tra.to_settings),
            "tune": ("tune", tun.to_problem)}


def write_pages(folder) -> list:
    """One page per kind and an index into ``folder``; returns the names."""
    from drake_quad.cli.kinds import KINDS, catalogue, schemas
    folder.mkdir(parents=True, exist_ok=True)
    validators = _validators()
    names = []
    for kind, schema in schemas().items():
        root, validate = validators[kind]
        (folder / f"{kind}.md").write_text(
            kind_page(kind, schema, root, validate))
        names.append(kind)
    lines = ["# Scenario reference", "",
             "Every command reads its scenario from a YAML file that is a "
             "typed dataclass, loaded strictly: the defaults, then the file, "
             "then `--scenario-text`. A SCENARIO argument is a file or the "
             "name of a shipped one.", "",
             "| kind | read by | shipped files |", "|---|---|---|"]
    shipped = catalogue()
    for kind in names:
        files = ", ".join(f"`{n}`" for k, n, _ in shipped if k == kind)
        lines.append(f"| [{kind}]({kind}.md) | `{KINDS[kind][0]}` | {files} |")
    lines += ["", "## Shipped scenarios", "",
              "| name | kind | description |", "|---|---|---|"]
    lines += [f"| `{n}` | {k} | {_cell(t)} |" for k, n, t in shipped]
    lines += ["", "```{toctree}", ":hidden:", ""] + names + ["```", ""]
    (folder / "index.md").write_text("\n".join(lines))
    return names
