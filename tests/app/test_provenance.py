"""A run's folder reproduces the run: its scenario.yaml, run again, gives the same
metrics to the bit; provenance.json holds the command line and the versions."""

import importlib.metadata
import json
import subprocess

import numpy as np
import pytest

from rmfc.app import provenance
from rmfc.app.cli import main
from rmfc.app.files import MANIFEST
from rmfc.app.sweep import run_id
from rmfc.scenario import Scenario, load_scenario
from rmfc.scenario_yaml import scenario_yaml
from rmfc.scenarios import shipped_names

# Within the Stanford arm's joint speed limits (tests/app/test_sweep.py's SHORT).
SHORT = {"trajectory.segment_time": 0.6, "trajectory.transition_time": 0.1, "trajectory.settle_time": 0.1}
# A float that a short decimal (%g, 12 digits) would round to 3.
MASS = "2.9999999999999996"


def _short_file(tmp_path):
    path = tmp_path / "short.yaml"
    path.write_text(scenario_yaml(Scenario(name="short").with_(**SHORT)))
    return path


def _runs(folder):
    """metrics.json's runs, without the wall-clock time."""
    runs = json.loads((folder / "metrics.json").read_text())["runs"]
    return [{k: v for k, v in r.items() if k != "wall_s"} for r in runs]


def _listed(folder):
    return set((folder / MANIFEST).read_text().split())


def test_every_shipped_scenario_loads_back_from_its_yaml_as_the_same_scenario(tmp_path):
    # link_8kg's !DelayTolerant subclasses the slot's first kind: Drake's yaml_dump_typed
    # writes it untagged, and it would load as !ForceConvergent.
    for name in shipped_names(False):
        scenario = load_scenario(name).with_(name="1e3")  # a name YAML 1.2 reads as a number
        path = tmp_path / f"{name}.yaml"
        path.write_text(scenario_yaml(scenario))
        assert load_scenario(path) == scenario, name


def test_a_run_made_with_set_and_a_tag_swap_is_reproduced_from_its_scenario_yaml(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    argv = ["run", str(_short_file(tmp_path)), "--out", "first",
            "--set", f"payload.mass={MASS}", "--set", "controller.estimator=!LoadMatched {}"]
    assert main(argv) == 0
    first = tmp_path / "first"
    assert {"scenario.yaml", "provenance.json"} <= _listed(first)
    assert main(["run", "first/scenario.yaml", "--out", "again"]) == 0
    again = _runs(tmp_path / "again")
    assert again == _runs(first)  # every number, bit for bit
    assert again[0]["load_kg"] == float(MASS) and "LoadMatched" in json.dumps(again[0]["blocks"])
    record = json.loads((first / "provenance.json").read_text())
    assert record["argv"] == ["rmfc", *argv]
    assert record["versions"]["drake"] == importlib.metadata.version("drake")
    assert record["versions"]["numpy"] == np.__version__


def test_a_sweep_folder_holds_its_file_and_each_run_reproduces_from_its_yaml(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    sweep = tmp_path / "one.yaml"
    sweep.write_text("base: short.yaml\ngrid:\n  controller.N: [1]\n")
    _short_file(tmp_path)
    assert main(["sweep", "one.yaml", "--out", "swept", "--workers", "1", "--set", f"payload.mass={MASS}"]) == 0
    folder = tmp_path / "swept"
    assert (folder / "sweep.yaml").read_bytes() == sweep.read_bytes()
    base = load_scenario(tmp_path / "short.yaml").with_(**{"payload.mass": float(MASS)})
    run = f"runs/{run_id(base, {'controller.N': 1})}"
    assert {f"{run}.yaml", "sweep.yaml", "provenance.json"} <= _listed(folder)
    assert main(["run", f"swept/{run}.yaml", "--out", "again"]) == 0
    swept = json.loads((folder / f"{run}.json").read_text())
    assert _runs(tmp_path / "again") == [{k: v for k, v in swept.items() if k not in ("wall_s", "overrides")}]


def test_the_commit_is_unknown_for_a_package_that_git_does_not_track(tmp_path, monkeypatch):
    # A wheel installed into a venv inside some other project's checkout: that
    # checkout's commit is not rmfc's.
    git = ["git", "-c", "user.name=t", "-c", "user.email=t@t", "-C", str(tmp_path)]
    subprocess.run([*git, "init", "-q"], check=True)
    subprocess.run([*git, "commit", "-q", "--allow-empty", "-m", "other project"], check=True)
    package = tmp_path / "venv" / "rmfc" / "app"
    package.mkdir(parents=True)
    (package / "provenance.py").write_text("")
    monkeypatch.setattr(provenance, "HERE", package / "provenance.py")
    assert provenance.rmfc_commit() == "unknown"


def test_the_commit_is_the_checkouts_head(monkeypatch):
    head = subprocess.run(["git", "rev-parse", "HEAD"], cwd=provenance.HERE.parent, capture_output=True, text=True)
    if head.returncode:
        pytest.skip("rmfc does not run from a git checkout here")
    assert provenance.rmfc_commit().removesuffix("-dirty") == head.stdout.strip()
