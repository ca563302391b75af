"""Every example script runs, short, as a user runs it."""

import re
import subprocess
import sys
from pathlib import Path

from helpers import REPO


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


def test_quickstart_runs_and_holds_the_load_at_the_start(tmp_path):
    error = _final_error(_example("quickstart", tmp_path, "0.05"))
    # 50 ms in, the 8 kg load has barely left POSC1: well under a millimetre.
    assert float(error) < 0.5
    assert (tmp_path / "quickstart.png").stat().st_size > 0


def test_station_and_controller_example_runs_as_a_script(tmp_path):
    # The same 50 ms as the quickstart's, wired by hand: the same error.
    by_hand = _final_error(_example("station_and_controller", tmp_path, "0.05"))
    assert by_hand == _final_error(_example("quickstart", tmp_path, "0.05"))
