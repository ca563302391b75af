"""Divergence stops a run with exit 3; a killed run never leaves half a result file."""

import json
import signal
import subprocess
import sys
import time

import pytest

from rmfc.app.cli import main

# The paper's first move alone, at 8 kg.
SHORT = (
    "trajectory:\n  segment_time: 0.6\n  transition_time: 0.1\n  settle_time: 0.1\n  set_points:\n"
    "    - {name: POSC1, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]}\n"
    "    - {name: POSC2, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]}\n"
    "payload:\n  mass: 8.0\n"
)


def test_diverging_run_exits_3_with_its_reason_and_keeps_its_log(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    # A 0.2 mm bound: the no-load arm sags past it in its first few hundredths of a second.
    (tmp_path / "tight.yaml").write_text("name: tight\nmonitor:\n  max_position_error: 0.0002\n")
    assert main(["run", "tight.yaml", "--out", "out"]) == 3
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert line.startswith("rmfc: tight: diverged at t = ")
    assert "control-point error 0.2 mm (bound 0.2 mm)" in line
    (run,) = json.loads((tmp_path / "out" / "metrics.json").read_text())["runs"]
    assert run["diverged"] is True and run["diverged_reason"] in line
    assert 0 < run["sim_s"] < 0.1  # stopped early, its log up to then kept
    # The bound is checked at each sample of the log (every 1 ms), and the log ends at the
    # first sample past it: the sag grows about 0.01 mm a sample there.
    assert 0.2 < run["peak_error_mm"]["norm"] < 0.23


@pytest.mark.slow
def test_killing_a_run_leaves_the_old_the_new_or_no_metrics_never_half(tmp_path):
    (tmp_path / "short.yaml").write_text(SHORT)
    command = [sys.executable, "-m", "rmfc.app.cli", "run", "short.yaml", "--out", "out"]
    start = time.perf_counter()
    subprocess.run(command, cwd=tmp_path, check=True, capture_output=True)
    total = time.perf_counter() - start
    new = json.loads((tmp_path / "out" / "metrics.json").read_text())
    old = {"runs": [], "marker": "old"}
    for fraction in (0.3, 0.6, 0.8, 0.9, 0.95, 0.99):
        (tmp_path / "out" / "metrics.json").write_text(json.dumps(old))
        process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        time.sleep(fraction * total)
        process.send_signal(signal.SIGKILL)
        process.wait(timeout=30)
        path = tmp_path / "out" / "metrics.json"
        if not path.exists():  # killed after the run removed the old run's files, before it wrote its own
            continue
        data = json.loads(path.read_text())  # a half-written file would not parse
        assert data == old or data["runs"][0]["peak_error_mm"] == new["runs"][0]["peak_error_mm"]
