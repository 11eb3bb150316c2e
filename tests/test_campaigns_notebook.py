"""notebooks/campaigns.ipynb runs top to bottom (DRAKE_QUAD_QUICK=1: a
4-sample campaign and the PD tuning)."""

import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_campaigns_notebook_executes(monkeypatch, tmp_path):
    path = ROOT / "notebooks" / "campaigns.ipynb"
    nb = nbformat.read(path, as_version=4)
    for cell in nb.cells:
        if cell.cell_type == "code":
            assert not cell.outputs, "commit the notebook with cleared outputs"
    monkeypatch.setenv("DRAKE_QUAD_QUICK", "1")
    monkeypatch.setenv("DRAKE_QUAD_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.outputs)
    assert "replay identical: True" in text
    assert "bounds met: True" in text
    assert "Clopper-Pearson 95 %" in text
