"""The notebooks run headless, short, as part of the tests."""

import os
import re
import shutil
import subprocess
import sys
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


def _outputs(nb) -> str:
    return "".join(o.get("text", "") for cell in nb.cells if cell.cell_type == "code" for o in cell.outputs)


def test_swap_a_block_notebook_tabulates_the_three_runs(monkeypatch):
    monkeypatch.setenv("RMFC_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(REPO / "notebooks" / "swap_a_block.ipynb", as_version=4)
    NotebookClient(nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(REPO / "notebooks")}}).execute()
    rows = dict(re.findall(r"^\| ([^|]+?) \| rmfc\S* \| (\d+\.\d+) \|", _outputs(nb), flags=re.MULTILINE))
    # References: this notebook, short (0.5 s, 1 kg), on the committed code (peak norms in mm).
    reference = {"paper (ForceConvergent)": 0.8006, "tag: LoadMatched": 0.3732, "block: HalfStepEstimator": 1.6481}
    assert set(rows) == set(reference)
    np.testing.assert_allclose([float(rows[k]) for k in reference], list(reference.values()), rtol=0.10)


def test_real_arm_notebook_runs_with_the_documented_command_and_keeps_its_outputs(tmp_path):
    """docs/meshcat.md's command, headless, on a copy of the notebook: the executed copy
    beside it holds the run's outputs."""
    command = "jupyter execute notebooks/real_arm.ipynb --output real_arm.out.ipynb"
    assert f"`.venv/bin/{command}`" in " ".join((REPO / "docs" / "meshcat.md").read_text().split())
    (tmp_path / "notebooks").mkdir()
    shutil.copy(REPO / "notebooks" / "real_arm.ipynb", tmp_path / "notebooks")
    done = subprocess.run(
        [str(Path(sys.executable).parent / "jupyter"), *command.split()[1:]],
        cwd=tmp_path, capture_output=True, text=True, timeout=300,
        env={**os.environ, "RMFC_NOTEBOOK_SHORT": "1", "MPLBACKEND": "Agg"},
    )
    assert done.returncode == 0, done.stderr
    executed = nbformat.read(tmp_path / "notebooks" / "real_arm.out.ipynb", as_version=4)
    (peak,) = re.findall(r"panda: rmfc\S*, peak (\d+\.\d+) mm", _outputs(executed))  # labelled by its blocks
    np.testing.assert_allclose(float(peak), 0.116, rtol=0.10)  # this notebook, short (0.3 s), on the committed code
