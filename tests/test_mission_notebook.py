"""notebooks/mission.ipynb runs top to bottom (DRAKE_QUAD_QUICK=1: a short
retrieval-only mission) and writes its outputs under DRAKE_QUAD_OUT."""

import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_mission_notebook_executes(tmp_path, monkeypatch):
    path = ROOT / "notebooks" / "mission.ipynb"
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs, "notebook must be committed with cleared outputs"
    monkeypatch.setenv("DRAKE_QUAD_QUICK", "1")
    monkeypatch.setenv("DRAKE_QUAD_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.outputs)
    assert "True DONE" in text
    assert (tmp_path / "notebooks" / "mission" / "mission.json").is_file()
