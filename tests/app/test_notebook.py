"""The notebook runs headless, short, as part of the tests."""

import re
from pathlib import Path

import numpy as np

import nbformat
from nbclient import NotebookClient

from helpers import REPO

NOTEBOOK = REPO / "notebooks" / "paper.ipynb"


def test_paper_notebook_runs_short(monkeypatch):
    monkeypatch.setenv("RMFC_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    NotebookClient(nb, timeout=120, kernel_name="python3").execute()
    outputs = "".join(
        o.get("text", "") for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs
    )
    # F_gw of the 3 kg cube plus the 0.5 kg hand is their weight.
    (force,) = re.findall(r"\|force\| = (\S+)", outputs)
    np.testing.assert_allclose(float(force), 3.5 * 9.81, rtol=1e-6)
