"""notebooks/vision.ipynb runs top to bottom (short mode) and writes the vision figures."""

import pathlib

import nbformat
import pytest
from nbclient import NotebookClient

ROOT = pathlib.Path(__file__).resolve().parents[1]


@pytest.mark.slow
def test_vision_notebook_executes(tmp_path, monkeypatch):
    nb = nbformat.read(ROOT / "notebooks" / "vision.ipynb", as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), \
        "commit the notebook with cleared outputs"
    monkeypatch.setenv("DRAKE_QUAD_QUICK", "1")
    monkeypatch.setenv("DRAKE_QUAD_OUT", str(tmp_path))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    NotebookClient(nb, timeout=180, kernel_name="python3",
                   resources={"metadata": {"path": str(ROOT)}}).execute()
    out = tmp_path / "notebooks" / "vision"
    for name in ("fig_5_15_camera_view.png", "fig_5_16_pixel_values.png",
                 "fig_5_17_rgb_channels.png", "fig_5_18_segmentation_tilted.png",
                 "fig_5_19_segmentation_level.png", "fig_5_20_vector.png",
                 "calibration/intrinsics.json", "calibration/views.png",
                 "field_frame.png"):
        assert (out / name).stat().st_size > 1000, name
    text = "".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                   for o in c.get("outputs", []))
    assert "Fig 5.20" in text and "valid [1.]" in text
