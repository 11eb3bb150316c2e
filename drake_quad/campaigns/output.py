"""Atomic output folders: a campaign writes into a temporary sibling folder
and renames it into place at the end, so a failed or interrupted run never
leaves a half-written ``--out`` folder."""

from __future__ import annotations

import contextlib
import pathlib
import shutil
import tempfile


@contextlib.contextmanager
def atomic_output_dir(out: pathlib.Path):
    """Yields a temporary folder; on success it replaces ``out``."""
    out = pathlib.Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {out}: exists and is not a folder")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = pathlib.Path(tempfile.mkdtemp(prefix=f".{out.name}.tmp-",
                                        dir=out.parent))
    try:
        yield tmp
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    old = None
    if out.exists():
        old = out.parent / f".{out.name}.old-{tmp.name[-8:]}"
        out.rename(old)
    tmp.rename(out)
    if old is not None:
        shutil.rmtree(old, ignore_errors=True)
