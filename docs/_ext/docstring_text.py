"""Docstrings as the package writes them, read as reST by autodoc.

The package's docstrings write absolute values and norms with bars
(``|x - c|``, ``|1 - H(j omega)|``), which reST would read as substitution
references; outside a table row the bars are escaped before autodoc parses
the text, and an inline literal glued to a plural's ``s`` gets the escaped
space reST needs. Google-style ``Args:`` sections are napoleon's.
"""

from __future__ import annotations

import re

_TABLE_ROW = re.compile(r"^\s*[|+].*[|+]\s*$")


def escape_bars(app, what, name, obj, options, lines):
    for i, line in enumerate(lines):
        if "|" in line and not _TABLE_ROW.match(line):
            line = re.sub(r"(?<!\\)\|", r"\\|", line)
        # ``RandomSource``s: an inline literal glued to a plural's s
        lines[i] = re.sub(r"``(\w[^`]*)``(?=[A-Za-z])", r"``\1``\\ ", line)


def setup(app):
    app.connect("autodoc-process-docstring", escape_bars)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
