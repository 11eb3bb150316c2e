"""notebooks/mission.ipynb runs top to bottom (short retrieval-only mission)."""

import os
import pathlib

import nbformat
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]


def test_mission_notebook_executes():
    path = ROOT / "notebooks" / "mission.ipynb"
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs, "notebook must be committed with cleared outputs"
    os.environ["DRAKE_QUAD_NOTEBOOK_QUICK"] = "1"
    os.environ.setdefault("MPLBACKEND", "Agg")
    try:
        NotebookClient(nb, timeout=300, kernel_name="python3",
                       resources={"metadata": {"path": str(path.parent)}}).execute()
    finally:
        del os.environ["DRAKE_QUAD_NOTEBOOK_QUICK"]
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.outputs)
    assert "True DONE" in text
