"""Every example script runs, short, as a user runs it."""

import re
import subprocess
import sys
from pathlib import Path

import numpy as np

from helpers import REPO
from rmfc import load_scenario, metrics, simulate


def _example(name: str, cwd: Path, *args) -> str:
    """The stdout of examples/<name>.py run with ``args`` in ``cwd``; it must succeed."""
    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / f"{name}.py"), *args], cwd=cwd, capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stderr
    return result.stdout


def _final_error(stdout: str) -> str:
    (error,) = re.findall(r"final error (\S+) mm after 0.05 s", stdout)
    return error


def test_quickstart_runs_and_prints_the_final_error_as_metrics_gives_it(tmp_path):
    error = _final_error(_example("quickstart", tmp_path, "0.05"))
    # The norm of the error, as metrics.json's final_error_mm, not its largest axis.
    in_process = metrics(simulate(load_scenario("paper").with_(**{"payload.mass": 8.0}), duration=0.05))
    np.testing.assert_allclose(float(error), in_process["final_error_mm"], atol=1e-4)
    assert (tmp_path / "out" / "quickstart" / "quickstart.png").stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["out"]  # nothing in the folder it ran from


def test_quickstart_writes_its_plot_where_it_is_told(tmp_path):
    stdout = _example("quickstart", tmp_path, "0.05", "--out", "plots")
    assert stdout.splitlines()[-1] == "wrote plots/quickstart.png"
    assert (tmp_path / "plots" / "quickstart.png").stat().st_size > 0
    assert [p.name for p in tmp_path.iterdir()] == ["plots"]


def test_station_and_controller_example_runs_as_a_script(tmp_path):
    # The same 50 ms as the quickstart's, wired by hand: the same error.
    by_hand = _final_error(_example("station_and_controller", tmp_path, "0.05"))
    assert by_hand == _final_error(_example("quickstart", tmp_path, "0.05"))
