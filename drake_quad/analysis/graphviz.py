"""Graphviz's ``dot`` for the diagram and automaton pictures, guarded: where
``dot`` is missing (or fails) the SVG is skipped with one warning per
process and the ``.dot`` text is still written by the caller."""

from __future__ import annotations

import functools
import pathlib
import shutil
import subprocess
import warnings


@functools.lru_cache(maxsize=None)
def _warn(reason: str) -> None:
    warnings.warn(f"graphviz's dot {reason}: SVG pictures of diagrams are "
                  "skipped (the .dot files are written; install graphviz, "
                  "e.g. `apt-get install graphviz`, for the SVGs)",
                  RuntimeWarning, stacklevel=3)


def dot_to_svg(dot: str, path: pathlib.Path) -> pathlib.Path | None:
    """Renders Graphviz text ``dot`` to the SVG file ``path``; None (and
    one warning per process) when ``dot`` is missing or fails."""
    exe = shutil.which("dot")
    if exe is None:
        _warn("is not installed")
        return None
    try:
        subprocess.run([exe, "-Tsvg", "-o", str(path)], input=dot.encode(),
                       check=True, capture_output=True)
    except (OSError, subprocess.CalledProcessError) as e:
        _warn(f"failed ({e})")
        return None
    return pathlib.Path(path)


__all__ = ["dot_to_svg"]
