"""Sweeps: cross products, resumable runs, recorded failures, local and Dask executors."""

import dataclasses
import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from rmfc.scenario import Scenario, ScenarioError
from rmfc.app.simulate import simulate
from rmfc.app.sweep import execute, expand, load_sweep, make_sweep, run_id

from helpers import require_module

# A short version of the paper's path: its first move alone, in 0.6 s (within the joints'
# speed limits), and a 0.1 s settle.
SHORT = Scenario().with_(
    **{"trajectory.segment_time": 0.6, "trajectory.transition_time": 0.1, "trajectory.settle_time": 0.1,
       "trajectory.set_points": [dataclasses.asdict(p) for p in Scenario().trajectory.set_points[:2]]}
)


def test_expand_is_the_cross_product_crossed_with_variants():
    runs = expand({"payload.mass": [0.0, 8.0], "controller.N": [1, 2]}, [{"sensor.model": "paper"}, {}])
    assert len(runs) == 8
    assert runs[0] == {"payload.mass": 0.0, "controller.N": 1, "sensor.model": "paper"}
    assert len({run_id(SHORT, r) for r in runs}) == 8


def test_a_bad_override_is_refused_before_anything_runs(tmp_path):
    with pytest.raises(ScenarioError, match=r"run \{'controller.N': 3\}.*controller\.N: must be in 1\.\.2"):
        make_sweep("bad", SHORT, [{"controller.N": 1}, {"controller.N": 3}])


def test_sweep_file_unknown_key(tmp_path):
    path = tmp_path / "s.yaml"
    path.write_text("name: x\ngird:\n  controller.N: [1]\n")
    with pytest.raises(ScenarioError, match=r"s\.yaml: gird: unknown key"):
        load_sweep(path)


@pytest.mark.slow
def test_runs_are_written_one_by_one_and_a_restart_skips_them(tmp_path, capsys):
    sweep = make_sweep("resume", SHORT, [{"payload.mass": 8.0, "controller.N": n} for n in (1, 2)])
    first = execute(sweep, tmp_path)
    assert [r["N"] for r in first] == [1, 2]
    assert first[1]["peak_error_mm"]["norm"] < first[0]["peak_error_mm"]["norm"]
    kept = tmp_path / "runs" / f"{run_id(SHORT, sweep.runs[0])}.json"
    stamp = kept.stat().st_mtime_ns
    os.remove(tmp_path / "runs" / f"{run_id(SHORT, sweep.runs[1])}.json")  # as if killed before it
    again = execute(sweep, tmp_path)
    assert "1 of 2 runs already done" in capsys.readouterr().out
    assert kept.stat().st_mtime_ns == stamp
    assert again == first or again[1]["peak_error_mm"] == first[1]["peak_error_mm"]


@pytest.mark.slow
def test_a_failing_run_is_recorded_and_the_sweep_goes_on(tmp_path):
    sweep = make_sweep("fail", SHORT, [{"plant.torque_limits": [1.0, 2.0]}, {"payload.mass": 8.0}])
    bad, good = execute(sweep, tmp_path)
    assert "plant.torque_limits: needs 6 numbers, got 2" in bad["error"]
    assert good["final_error_mm"] < 1.0
    saved = json.loads((tmp_path / "runs" / f"{run_id(SHORT, sweep.runs[0])}.json").read_text())
    assert saved["error"] == bad["error"]


@pytest.mark.slow
def test_process_pool_and_dask_local_cluster_give_the_same_numbers(tmp_path):
    distributed = require_module("distributed")
    runs = [{"payload.mass": m} for m in (3.0, 8.0)]
    pool = execute(make_sweep("pool", SHORT, runs), tmp_path / "pool", workers=2)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True) as cluster:
        dask = execute(make_sweep("dask", SHORT, runs), tmp_path / "dask", scheduler=cluster.scheduler_address)
    for a, b in zip(pool, dask):
        assert a["peak_error_mm"] == b["peak_error_mm"]  # deterministic runs: the same floats


@pytest.mark.slow
def test_a_killed_sweep_started_again_skips_what_is_done(tmp_path):
    (tmp_path / "short.yaml").write_text(
        "trajectory:\n  segment_time: 0.6\n  transition_time: 0.1\n  settle_time: 0.1\n"
    )
    (tmp_path / "sweep.yaml").write_text(
        "name: k\nbase: short.yaml\ngrid:\n  payload.mass: [1.0, 3.0, 8.0]\n"
    )
    command = [sys.executable, "-m", "rmfc.app.cli", "sweep", "sweep.yaml", "--out", "out", "--workers", "1"]
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    runs = tmp_path / "out" / "runs"
    deadline = time.time() + 120
    while time.time() < deadline and not list(runs.glob("*.json")):
        time.sleep(0.05)
    process.send_signal(signal.SIGKILL)
    process.wait(timeout=30)
    done = {p.name for p in runs.glob("*.json")}
    assert 1 <= len(done) < 3
    again = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert again.returncode == 0, again.stderr
    assert f"{len(done)} of 3 runs already done, skipped" in again.stdout
    # stderr is no terminal here: a line per finished run, in place of the progress bar
    finished = re.findall(r"^rmfc: k: (\d)/(\d) \S+: peak \d+\.\d+ mm$", again.stderr, flags=re.MULTILINE)
    assert finished == [(str(i), str(3 - len(done))) for i in range(1, 4 - len(done))], again.stderr
    lines = (tmp_path / "out" / "results.jsonl").read_text().splitlines()
    assert [json.loads(line)["load_kg"] for line in lines] == [1.0, 3.0, 8.0]


@pytest.mark.parametrize(
    "text, message",
    [
        ("name: 3\n", r"s\.yaml: name: expected str, got 3"),
        ("grid:\n  controller.N: 1\n", r"s\.yaml: grid: each key needs a non-empty list"),
        ("variants: {controller.N: 1}\n", r"s\.yaml: variants: expected a list of mappings"),
        ("grid:\n  controller.N: [two]\n", r"s\.yaml: run \{'controller.N': 'two'\}.*expected int, got 'two'"),
        ("grid:\n  controler.N: [1]\n", r"s\.yaml: run .*override controler\.N: no such key"),
        ("variants:\n  - {controller.kind: osc, controller.N: 1}\n", r"s\.yaml: run .*controller\.N: no such key for controller kind osc"),
        ("grid:\n  payload.mass: [1.0]\nrun_name: '{s.load}'\n", r"s\.yaml: run_name: '\{s\.load\}': .*load"),
    ],
)
def test_a_sweep_file_is_typed_and_checked_against_the_scenario_schema(tmp_path, text, message):
    path = tmp_path / "s.yaml"
    path.write_text(text)
    with pytest.raises(ScenarioError, match=message):
        load_sweep(path)


def test_the_paper_and_robustness_grids_are_shipped_sweeps():
    paper = load_sweep("paper")
    assert [(o["payload.mass"], o["controller.N"], o["name"]) for o in paper.runs[:3]] == [
        (0.0, 1, "paper_0kg_N1"), (0.0, 2, "paper_0kg_N2"), (1.0, 1, "paper_1kg_N1"),
    ]
    assert len(paper.runs) == 8
    robustness = load_sweep("robustness")
    kinds = [robustness.base.with_(**o).controller.kind for o in robustness.runs]
    assert (kinds.count("rmfc"), kinds.count("osc")) == (28, 28)
    assert all(len(o["name"].split("|")) == 3 for o in robustness.runs)
    assert {robustness.base.with_(**o).payload.mass for o in robustness.runs} == {3.0}


def test_run_ids_tell_controller_kinds_with_equal_fields_apart():
    assert run_id(SHORT, {"controller.kind": "osc"}) != run_id(SHORT, {"controller.kind": "jt_gravity"})


def _children(pid: int) -> list:
    """The worker processes of a pool run by ``pid`` (Linux /proc)."""
    kids = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        kids += [int(k) for k in (task / "children").read_text().split()]
    return [k for k in kids if "spawn_main" in Path(f"/proc/{k}/cmdline").read_text()]


def _valid_jsonl(path: Path) -> list:
    """Every line of results.jsonl parsed; it must never be half-written."""
    return [json.loads(line) for line in path.read_text().splitlines()] if path.exists() else []


LONG_SWEEP = """name: long
base: tiny.yaml
grid:
  payload.mass: [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0, 4.5, 5.0, 5.5, 6.0, 6.5, 7.0, 7.5, 8.0, 8.5, 9.0, 9.5, 10.0]
  controller.N: [1, 2]
  sensor.seed: [0, 1, 2, 3, 4]
"""


@pytest.mark.slow
def test_a_200_run_sweep_survives_a_killed_worker_and_finishes_on_restart(tmp_path):
    (tmp_path / "tiny.yaml").write_text(
        "trajectory:\n  segment_time: 0.04\n  transition_time: 0.01\n  settle_time: 0.0\n  set_points:\n"
        "    - {name: POSC1, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]}\n"
        "    - {name: POSC2, rows: [[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]}\n"
    )
    (tmp_path / "long.yaml").write_text(LONG_SWEEP)
    command = [sys.executable, "-m", "rmfc.app.cli", "sweep", "long.yaml", "--out", "out", "--workers", "2"]
    results, runs = tmp_path / "out" / "results.jsonl", tmp_path / "out" / "runs"
    process = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 300
    while time.time() < deadline and len(_valid_jsonl(results)) < 60:
        time.sleep(0.02)
    os.kill(_children(process.pid)[0], signal.SIGKILL)
    out, err = process.communicate(timeout=120)
    assert process.returncode == 1, err
    (line,) = [line for line in err.splitlines() if "a worker process died" in line]
    done = int(re.search(r"; (\d+) of 200 runs are done and saved: run the same command again", line)[1])
    saved = {p.stem: p.stat().st_mtime_ns for p in runs.glob("*.json")}
    assert 60 <= done == len(saved) == len(_valid_jsonl(results)) < 200
    again = subprocess.Popen(command, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    while again.poll() is None:  # valid JSON lines at every look, only ever more of them
        assert len(_valid_jsonl(results)) >= done
        time.sleep(0.02)
    out, err = again.communicate(timeout=60)
    assert again.returncode == 0, err
    assert f"{done} of 200 runs already done, skipped" in out
    records = _valid_jsonl(results)
    assert len(records) == 200 and len({json.dumps(r["overrides"], sort_keys=True) for r in records}) == 200
    assert all("error" not in r for r in records)
    assert {p.stem: p.stat().st_mtime_ns for p in runs.glob("*.json") if p.stem in saved} == saved  # none redone


class _FailsOnce:
    """A simulate_fn whose first call for a 3 kg run raises (a flaky run); it counts calls."""

    def __init__(self):
        self.calls = []

    def __call__(self, scenario):
        self.calls.append(scenario.payload.mass)
        if scenario.payload.mass == 3.0 and self.calls.count(3.0) == 1:
            raise RuntimeError("flaky")
        return simulate(scenario, duration=0.02)


def test_a_failed_run_is_run_again_on_the_next_execute_and_a_done_one_is_not(tmp_path):
    sweep = make_sweep("retry", SHORT, [{"payload.mass": m} for m in (1.0, 3.0)])
    flaky = _FailsOnce()
    first = execute(sweep, tmp_path, simulate_fn=flaky)
    assert "error" in first[1] and "error" not in first[0]
    again = execute(sweep, tmp_path, simulate_fn=flaky)
    assert flaky.calls == [1.0, 3.0, 3.0]  # the failed run again, the done one not
    assert "error" not in again[1]
    assert again[0] == first[0]


def test_a_run_id_depends_on_the_base_scenario_so_another_base_never_reuses_a_result():
    overrides = {"controller.N": 1}
    assert run_id(SHORT, overrides) != run_id(SHORT.with_(**{"payload.mass": 3.0}), overrides)
    assert run_id(SHORT, overrides) == run_id(SHORT.with_(), overrides)
