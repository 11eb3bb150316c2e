"""The notebooks run top to bottom (short horizons: DRAKE_QUAD_QUICK=1) and
are committed without outputs."""

import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = pathlib.Path(__file__).resolve().parents[1] / "notebooks"


@pytest.mark.parametrize("name", ["backstepping.ipynb", "adrc.ipynb"])
@pytest.mark.slow
def test_notebook_executes(name, monkeypatch, tmp_path):
    nb = nbformat.read(NOTEBOOKS / name, as_version=4)
    assert all(not c.get("outputs") for c in nb.cells
               if c.cell_type == "code"), "commit notebooks with cleared outputs"
    monkeypatch.setenv("DRAKE_QUAD_QUICK", "1")
    monkeypatch.setenv("DRAKE_QUAD_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    NotebookClient(nb, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(NOTEBOOKS)}}).execute()
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.get("outputs", []))
    assert "Error" not in text
    if name == "adrc.ipynb":
        assert "std(z_hat - z)" in text
    else:
        assert "closed form" in text
