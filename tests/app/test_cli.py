"""The rmfc command as a user runs it: exit codes, one-line errors, outputs."""

import json
import socket
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from helpers import REPO, require_module
from rmfc.app import cmd_tools
from rmfc.app.cli import main
from rmfc.controller_config import Osc
from rmfc.diagrams.rmfc_diagram import MakeRmfcDiagram
from rmfc.scenario import Scenario, load_scenario
from rmfc.systems.baselines.operational_space_controller import OperationalSpaceController


def rmfc(*args, cwd):
    return subprocess.run(
        [sys.executable, "-m", "rmfc.app.cli", *args], cwd=cwd, capture_output=True, text=True
    )


def rmfc_here(capsys, monkeypatch, cwd, *args):
    """``rmfc ARGS`` in this process (no interpreter start): (exit code, stdout, stderr)."""
    monkeypatch.chdir(cwd)
    code = main(list(args))
    out, err = capsys.readouterr()
    return code, out, err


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
    "name: tiny\ntrajectory:\n  segment_time: 0.04\n  transition_time: 0.01\n  settle_time: 0.0\n  set_points:\n"
    "    - {name: POSC1, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]}\n"
    "    - {name: POSC2, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]}\n"
)


def _tree(folder: Path) -> dict:
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def test_each_command_writes_its_own_default_folder_so_run_after_paper_is_not_refused(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    paper = tmp_path / "out" / "paper"  # as `make paper` leaves it
    paper.mkdir(parents=True)
    (paper / ".rmfc-owner").write_text("rmfc paper\n")
    (paper / "table.md").write_text("the grid\n")
    before = _tree(paper)
    first = rmfc("run", "tiny.yaml", cwd=tmp_path)
    assert first.returncode == 0, first.stderr
    assert (tmp_path / "out" / "run" / "tiny" / "metrics.json").is_file()
    assert (tmp_path / "out" / "run" / "tiny" / ".rmfc-owner").read_text() == "rmfc run tiny\n"
    assert _tree(paper) == before
    again = rmfc("run", "tiny.yaml", cwd=tmp_path)  # the same command may write there again
    assert again.returncode == 0, again.stderr


def test_run_prints_its_result_in_one_line(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    result = rmfc("run", "tiny.yaml", "--out", "o", cwd=tmp_path)
    record = json.loads((tmp_path / "o" / "metrics.json").read_text())["runs"][0]
    line = next(line for line in result.stdout.splitlines() if line.startswith("rmfc: tiny: peak"))
    assert line == (f"rmfc: tiny: peak {record['peak_error_mm']['norm']:.3f} mm, final "
                    f"{record['final_error_mm']:.3f} mm, tracked; table in o/table.md")


def test_another_commands_folder_is_refused_and_force_replaces_only_what_rmfc_wrote(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "other.yaml").write_text(TINY.replace("name: tiny", "name: other"))
    assert rmfc("run", "tiny.yaml", "--out", "o", "--record", "o/tiny.html", cwd=tmp_path).returncode == 0
    (tmp_path / "o" / "notes.txt").write_text("mine\n")
    before = _tree(tmp_path / "o")
    refused = rmfc("run", "other.yaml", "--out", "o", cwd=tmp_path)
    assert refused.returncode == 2
    assert refused.stderr.strip() == (
        "rmfc: error: o: made by `rmfc run tiny`, not `rmfc run other`; give another --out, or --force"
    )
    assert _tree(tmp_path / "o") == before
    forced = rmfc("run", "other.yaml", "--out", "o", "--force", cwd=tmp_path)
    assert forced.returncode == 0, forced.stderr
    left = _tree(tmp_path / "o")
    assert left["notes.txt"] == b"mine\n"  # not rmfc's: kept
    assert "tiny.html" not in left  # the old run's replay: gone with the rest of its files
    assert json.loads(left["metrics.json"])["runs"][0]["name"] == "other"
    assert left[".rmfc-owner"] == b"rmfc run other\n"
    (tmp_path / "mine").mkdir()
    (tmp_path / "mine" / "notes.txt").write_text("mine\n")
    foreign = rmfc("run", "tiny.yaml", "--out", "mine", cwd=tmp_path)
    assert foreign.returncode == 2 and "mine: holds files rmfc did not write" in foreign.stderr


def test_a_run_that_fails_before_it_writes_leaves_no_folder(tmp_path, capsys, monkeypatch):
    (tmp_path / "tiny.yaml").write_text(TINY)
    code, _, _ = rmfc_here(capsys, monkeypatch, tmp_path, "run", "tiny.yaml", "--out", "o",
                           "--set", "plant.torque_limits=[1, 2]")
    assert code == 2 and not (tmp_path / "o").exists()


@pytest.mark.parametrize("where", ["before", "after"])
def test_debug_shows_the_traceback_and_keeps_the_exit_code(tmp_path, capsys, monkeypatch, where):
    args = ["--debug", "run", "nope.yaml"] if where == "before" else ["run", "nope.yaml", "--debug"]
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, *args)
    assert code == 2 and "Traceback" in err
    assert "ScenarioError: nope.yaml: no such file" in err
    assert err.strip().splitlines()[-1].startswith("rmfc: error: nope.yaml: no such file")
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "run", "nope.yaml")
    assert code == 2 and "Traceback" not in err


@pytest.mark.parametrize("flags", [["--realtime", "0.5"], ["--hold", "3"]])
def test_meshcat_only_options_are_refused_without_meshcat(tmp_path, capsys, monkeypatch, flags):
    (tmp_path / "tiny.yaml").write_text(TINY)
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "run", "tiny.yaml", "--out", "o", *flags)
    assert code == 2
    assert err.strip() == f"rmfc: error: {flags[0]}: only with --meshcat (they pace and hold the live page)"
    assert not (tmp_path / "o").exists()


def test_set_overrides_keys_on_the_command_line_and_the_record_says_so(tmp_path):
    (tmp_path / "tiny.yaml").write_text(TINY)
    done = rmfc("run", "tiny.yaml", "--out", "o", "--set", "payload.mass=3", "--set", "controller.N=1",
                "--set", "controller.estimator=!LoadMatched {ratio: 0.2}", cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    record = json.loads((tmp_path / "o" / "metrics.json").read_text())
    assert record["set"] == {"payload.mass": "3", "controller.N": "1",
                             "controller.estimator": "!LoadMatched {ratio: 0.2}"}
    run = record["runs"][0]
    assert (run["load_kg"], run["N"], run["controller"]) == (3.0, 1, "rmfc[estimator=LoadMatched]")


@pytest.mark.parametrize("setting, message", [
    ("controller.N=2.7", "tiny.yaml: --set controller.N: expected int, got 2.7"),
    ("controller.N=3", "tiny.yaml with --set: controller.N: must be in 1..2, got 3"),
    ("controller.loop_gain=load_matched", "tiny.yaml: --set controller.loop_gain: an old key; now controller.estimator"),
    ("controller.estimator=!Leaky {}", "tiny.yaml: --set controller.estimator: !Leaky is not one of !ForceConvergent"),
    ("payload.mass", "--set payload.mass: needs KEY=VALUE"),
    ("payload.mas=3", "tiny.yaml: --set payload.mas: no such key"),
    ("controller.servo=!Pid{integral_time: 0.3}",
     "--set controller.servo=!Pid{integral_time: 0.3}: a tag needs a space before '{': `!Pid {`, not `!Pid{`"),
])
def test_a_bad_set_is_one_line_naming_the_key_and_nothing_is_written(tmp_path, capsys, monkeypatch, setting, message):
    (tmp_path / "tiny.yaml").write_text(TINY)
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "run", "tiny.yaml", "--out", "o", "--set", setting)
    assert code == 2
    assert err.strip().startswith(f"rmfc: error: {message}"), err
    assert len(err.strip().splitlines()) == 1 and not (tmp_path / "o").exists()


def test_set_switches_the_controller_kind_by_its_tag(monkeypatch, capsys):
    built = []

    def keep(scenario):
        built.append((scenario, MakeRmfcDiagram(scenario)))
        return built[-1][1]

    monkeypatch.setattr(cmd_tools, "MakeRmfcDiagram", keep)
    assert main(["check", "paper", "--set", "controller=!Osc {wn: 12}"]) == 0
    assert capsys.readouterr().out == "rmfc: paper: ok (osc, 6 joints)\n"
    ((scenario, diagram),) = built
    assert type(scenario.controller) is Osc
    np.testing.assert_allclose(scenario.controller.wn, 12.0, rtol=0)
    controller = diagram.GetSubsystemByName("controller")
    assert isinstance(controller.GetSubsystemByName("osc"), OperationalSpaceController)
    assert not controller.HasSubsystemNamed("estimator")  # RMFC's force loop, the unmodified scenario's


def test_switching_a_copied_scenario_to_a_baseline_names_every_stale_key_at_once(tmp_path, capsys, monkeypatch):
    (tmp_path / "copy.yaml").write_text(
        "controller: !Osc\n  wn: 12.0\n  N: 1\n  estimator: !LoadMatched {}\n  m_g: 1.0\n")
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "check", "copy.yaml")
    assert code == 2
    assert err.strip() == (
        "rmfc: error: copy.yaml: controller.N, controller.estimator, controller.m_g: unknown keys for Osc "
        "(known: servo_period, wn, load_error, p_SC)")


@pytest.mark.parametrize("name", ["osc", "jt_gravity", "joint_inverse_dynamics"])
def test_each_baseline_ships_a_minimal_scenario(name):
    scenario = load_scenario(name)
    assert scenario.controller.kind == name
    assert scenario.with_(**{"controller.kind": "rmfc"}).trajectory == Scenario().trajectory


@pytest.mark.slow
def test_an_unreachable_dask_scheduler_is_one_line_and_nothing_written(tmp_path):
    require_module("distributed")  # the dask extra: skipped without it, failed under CI=true
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        address = f"tcp://127.0.0.1:{s.getsockname()[1]}"
    result = rmfc("sweep", "paper", "--scheduler", address, "--out", "o", cwd=tmp_path)
    assert result.returncode == 2
    (line,) = result.stderr.strip().splitlines()
    assert line.startswith(f"rmfc: error: --scheduler {address}: no Dask scheduler answers there (")
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("command", [["robot", "paper"], ["control", "paper"], ["paper"], ["check", "paper"],
                                     ["sweep", "ablations"], ["teleop", "paper"]])
def test_every_command_that_takes_a_scenario_takes_set_and_refuses_a_bad_one_in_one_line(tmp_path, capsys, monkeypatch, command):
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, *command, "--set", "controller.N=7")
    assert code == 2
    assert "controller.N: must be in 1..2, got 7" in err and len(err.strip().splitlines()) == 1, err
    assert not (tmp_path / "out").exists()


def test_a_sweep_refuses_to_set_a_key_it_varies(tmp_path, capsys, monkeypatch):
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "sweep", "paper", "--set", "payload.mass=3")
    assert code == 2
    assert err.strip().endswith("--set payload.mass: the sweep varies it; change the sweep instead")


def test_sweep_help_says_how_to_start_a_dask_scheduler(capsys):
    with pytest.raises(SystemExit):
        main(["sweep", "--help"])
    text = " ".join(capsys.readouterr().out.split())
    assert "tcp://127.0.0.1:8786" in text and "dask scheduler" in text and "dask worker" in text


@pytest.mark.parametrize("command", ["robot", "control", "teleop"])
def test_a_contact_task_is_refused_by_the_free_space_commands_in_one_line(tmp_path, capsys, monkeypatch, command):
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, command, "contact")
    assert code == 2
    assert err.strip() == (f"rmfc: error: contact: rmfc {command} runs free-space scenarios only; a contact task "
                           "runs with rmfc run and rmfc sweep (docs/contact.md)")
    assert list(tmp_path.iterdir()) == []


def test_a_key_set_twice_is_refused_in_one_line_and_nothing_is_written(tmp_path, capsys, monkeypatch):
    (tmp_path / "tiny.yaml").write_text(TINY)
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "run", "tiny.yaml", "--out", "o",
                             "--set", "payload.mass=8", "--set", "payload.mass=3")
    assert code == 2
    assert err.strip() == "rmfc: error: --set payload.mass: duplicate key (--set payload.mass=8 and --set payload.mass=3)"
    assert not (tmp_path / "o").exists()


def _listed(folder: Path) -> list:
    return (folder / ".rmfc-files").read_text().splitlines()


def _rmfc_wrote_only_what_it_lists(folder: Path, *not_rmfcs) -> None:
    """Every file in ``folder`` (nested ones too) is listed once in its manifest, but the
    markers and those the user put there."""
    listed = _listed(folder)
    assert len(listed) == len(set(listed)), listed
    assert set(listed) == set(_tree(folder)) - {".rmfc-owner", ".rmfc-files", *not_rmfcs}


def test_a_run_into_its_own_folder_again_leaves_only_its_own_files(tmp_path, capsys, monkeypatch):
    (tmp_path / "tiny.yaml").write_text(TINY)
    out = tmp_path / "o"
    for mass in ("3", "1"):
        code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "run", "tiny.yaml", "--out", "o", "--set", f"payload.mass={mass}")
        assert code == 0, err
        (out / "notes.txt").write_text("mine\n")
    left = _tree(out)
    assert "error_x_1kg.png" in left and "error_x_3kg.png" not in left  # the 3 kg run's figures: gone
    assert json.loads(left["metrics.json"])["runs"][0]["load_kg"] == 1.0
    assert left["notes.txt"] == b"mine\n"  # not rmfc's: kept
    _rmfc_wrote_only_what_it_lists(out, "notes.txt")


def test_a_sweep_resumes_only_its_own_runs_and_force_removes_its_nested_files(tmp_path, capsys, monkeypatch):
    (tmp_path / "tiny.yaml").write_text(TINY)
    (tmp_path / "s.yaml").write_text("name: s\nbase: tiny.yaml\ngrid:\n  payload.mass: [1.0, 3.0]\n")
    out = tmp_path / "o"
    sweep = ("sweep", "s.yaml", "--out", "o", "--workers", "1")

    def runs() -> set:
        return {name for name in _tree(out) if "/" in name}

    assert rmfc_here(capsys, monkeypatch, tmp_path, *sweep)[0] == 0
    first = runs()
    # 2 runs: each its record, its logs and its scenario as resolved
    assert len(first) == 6 and all(name.startswith("runs/") for name in first)
    assert {name.rsplit(".", 1)[1] for name in first} == {"json", "npz", "yaml"}
    _rmfc_wrote_only_what_it_lists(out)
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, *sweep, "--set", "controller.N=1")  # another base
    assert code == 0, err
    second = runs()
    assert len(second) == 6 and not second & first  # the other base's runs: gone
    code, printed, _ = rmfc_here(capsys, monkeypatch, tmp_path, *sweep, "--set", "controller.N=1")
    assert "2 of 2 runs already done, skipped" in printed and runs() == second  # resumed: kept
    _rmfc_wrote_only_what_it_lists(out)
    code, _, err = rmfc_here(capsys, monkeypatch, tmp_path, "run", "tiny.yaml", "--out", "o", "--force")
    assert code == 0, err
    assert not (out / "runs").exists()  # every nested file was rmfc's: removed, with its folder
    _rmfc_wrote_only_what_it_lists(out)
    assert (out / ".rmfc-owner").read_text() == "rmfc run tiny\n"
