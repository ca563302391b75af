"""The rmfc command as a user runs it: exit codes, one-line errors, outputs."""

import json
import socket
import subprocess
import sys
from pathlib import Path

import pytest

from helpers import REPO


def rmfc(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "rmfc.app.cli", *args], cwd=cwd, capture_output=True, text=True
    )


def test_the_printed_posc3_is_refused_with_one_line_and_nothing_written(tmp_path):
    text = (REPO / "scenarios" / "paper.yaml").read_text()
    bad = text.replace(
        "rows: [[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 4]]",
        "rows: [[0, 1, 0, 30], [-0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 4]]",
    )
    assert bad != text
    (tmp_path / "posc3.yaml").write_text(bad)
    result = rmfc("run", "posc3.yaml", "--out", "out", cwd=tmp_path)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("rmfc: error: posc3.yaml: trajectory.set_points[2] (POSC3)")
    assert "not a rotation" in lines[0]
    assert not (tmp_path / "out").exists()


def test_unknown_key_names_file_and_key(tmp_path):
    (tmp_path / "typo.yaml").write_text("controller:\n  wm: 10\n")
    result = rmfc("run", "typo.yaml", cwd=tmp_path)
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith("rmfc: error: typo.yaml: controller.wm: unknown key for Rmfc (known: servo_period, wn, ")
    assert " wn, " in line


def test_missing_file_is_refused(tmp_path):
    result = rmfc("run", "nope.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.strip().startswith("rmfc: error: nope.yaml: no such file, nor a shipped scenario (chain12, ")


@pytest.mark.slow
def test_run_writes_metrics_table_and_figures(tmp_path):
    (tmp_path / "short.yaml").write_text(
        "name: short\npayload:\n  mass: 8.0\ntrajectory:\n  settle_time: 0.2\n"
    )
    result = rmfc("run", "short.yaml", "--out", "res", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    (run,) = json.loads((tmp_path / "res" / "metrics.json").read_text())["runs"]
    assert (run["load_kg"], run["N"], run["sensor"], run["controller"]) == (8.0, 2, "physical", "rmfc")
    assert set(run["peak_error_mm"]) == {"x", "y", "z", "norm"}
    assert run["peak_error_mm"]["norm"] >= max(run["peak_error_mm"][k] for k in "xyz")
    assert 0 < run["force_tracking_rms_ratio"] < 1
    assert abs(run["sim_s"] - 3.6) < 2e-3
    for name in ("table.md", "force_convergence.png", "error_x_8kg.png", "error_z_8kg.png"):
        assert (tmp_path / "res" / name).stat().st_size > 0


def test_run_of_a_baseline_writes_its_report_without_a_force_loop(tmp_path):
    (tmp_path / "osc.yaml").write_text("name: osc\ncontroller: !Osc {}\ntrajectory:\n  settle_time: 0.1\n")
    result = rmfc("run", "osc.yaml", "--out", "res", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    (run,) = json.loads((tmp_path / "res" / "metrics.json").read_text())["runs"]
    assert (run["controller"], run["N"], run["force_tracking_rms_ratio"]) == ("osc", None, None)
    row = (tmp_path / "res" / "table.md").read_text().splitlines()[2]
    assert row.startswith("| no load | osc | physical |") and row.endswith("| - |")
    assert not (tmp_path / "res" / "force_convergence.png").exists()
    assert (tmp_path / "res" / "error_x_noload.png").stat().st_size > 0


TINY = (
    "name: tiny\ntrajectory:\n  segment_time: 0.02\n  transition_time: 0.01\n  settle_time: 0.0\n  set_points:\n"
    "    - {name: POSC1, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]}\n"
    "    - {name: POSC2, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]}\n"
)


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_run_writes_to_out_slash_its_name_and_refuses_another_commands_folder(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    assert rmfc("run", "tiny.yaml", cwd=tmp_path).returncode == 0
    assert (tmp_path / "out" / "tiny" / "metrics.json").is_file()
    assert (tmp_path / "out" / "tiny" / ".rmfc-owner").read_text() == "rmfc run tiny\n"
    again = rmfc("run", "tiny.yaml", cwd=tmp_path)  # the same command may write there again
    assert again.returncode == 0, again.stderr
    paper = tmp_path / "out" / "paper"  # as `make paper` leaves it
    paper.mkdir()
    (paper / ".rmfc-owner").write_text("rmfc paper\n")
    (paper / "table.md").write_text("the grid\n")
    before = _tree(paper)
    refused = rmfc("run", "paper", cwd=tmp_path)
    assert refused.returncode == 2
    assert refused.stderr.strip() == (
        "rmfc: error: out/paper: made by `rmfc paper`, not `rmfc run paper`; give another --out, or --force"
    )
    assert _tree(paper) == before
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine\n")
    foreign = rmfc("run", "tiny.yaml", "--out", "mine", cwd=tmp_path)
    assert foreign.returncode == 2 and "mine: holds files rmfc did not write" in foreign.stderr
    forced = rmfc("run", "tiny.yaml", "--out", "mine", "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    assert (tmp_path / "mine" / "notes.txt").read_text() == "mine\n"  # --force adds, never deletes


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_is_accepted_anywhere_on_the_command_line(tmp_path, where):
    args = ["--debug", "run", "nope.yaml"] if where == "before" else ["run", "nope.yaml", "--debug"]
    result = rmfc(*args, cwd=tmp_path)
    assert result.returncode == 1 and "Traceback" in result.stderr  # the ScenarioError, raised
    assert "ScenarioError: nope.yaml: no such file" in result.stderr
    plain = rmfc("run", "nope.yaml", cwd=tmp_path)
    assert plain.returncode == 2 and "Traceback" not in plain.stderr


@pytest.mark.slow
def test_an_unreachable_dask_scheduler_is_one_line_and_nothing_written(tmp_path):
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    result = rmfc("sweep", "paper", "--scheduler", address, "--out", "o", cwd=tmp_path)
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"rmfc: error: --scheduler {address}: no Dask scheduler answers there (")
    assert not (tmp_path / "o").exists()
