"""Walks a reproduce report's claims.json with an evaluator of its own
(written apart from drake_quad.reproduce.rules): every row's verdict must be
what its rule's bounds give its values."""

import json
import math

OPS = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b,
       ">": lambda a, b: a > b, ">=": lambda a, b: a >= b}


def _holds(b, values):
    """An evaluator of claims.json's bounds, written apart from rules.py."""
    v = values[b["value"]]
    lim = b["limit"]
    if b["op"] == "==":
        return v == lim
    if isinstance(v, dict) or isinstance(v, str) or not math.isfinite(v):
        return False
    return OPS[b["op"]](v, lim)


def recompute(row) -> str:
    if row["values"] is None:
        return "not run"
    rule = row["rule"]
    if all(_holds(b, row["values"]) for b in rule["agree"]):
        return "agree"
    if any(all(_holds(b, row["values"]) for b in g) for g in rule["partly"]):
        return "partly"
    return "disagree"


def walk(path):
    """(rows, rows whose verdict their own values contradict)."""
    rows = json.loads(path.read_text())["rows"]
    return rows, [r for r in rows if recompute(r) != r["verdict"]]
