"""Every example script runs, short, from the repository root."""

import re
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_quickstart_runs_and_holds_the_load_at_the_start(tmp_path):
    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / "quickstart.py"), "0.05"],
        cwd=tmp_path, capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stderr
    (error,) = re.findall(r"final error (\S+) mm", result.stdout)
    # 50 ms in, the 8 kg load has barely left POSC1: well under a millimetre.
    assert float(error) < 0.5
    assert (tmp_path / "quickstart.png").stat().st_size > 0


def test_station_and_controller_example_runs_as_a_script(tmp_path):
    result = subprocess.run(
        [sys.executable, str(REPO / "examples" / "station_and_controller.py"), "0.05"],
        cwd=tmp_path, capture_output=True, text=True,
    )
    assert result.returncode == 0, result.stderr
    (error,) = re.findall(r"final error (\S+) mm after 0.05 s", result.stdout)
    # The same 50 ms as the quickstart's, wired by hand: the same error.
    quick = subprocess.run(
        [sys.executable, str(REPO / "examples" / "quickstart.py"), "0.05"],
        cwd=tmp_path, capture_output=True, text=True,
    )
    (expected,) = re.findall(r"final error (\S+) mm", quick.stdout)
    assert error == expected
