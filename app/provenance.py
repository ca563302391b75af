"""What a run's folder holds to reproduce the run: the scenario as resolved
(``scenario.yaml``, which ``rmfc run`` loads as it is), the command line and the versions
(``provenance.json``). A sweep's folder holds the sweep file as given and each run's
scenario beside its record (``runs/<id>.yaml``)."""

from __future__ import annotations

import importlib.metadata
import platform
import subprocess
from pathlib import Path

import numpy as np

from rmfc.app.files import write_atomically
from rmfc.app.records import write_json
from rmfc.app.sweep import result_path
from rmfc.scenario import resolve_file
from rmfc.scenario_yaml import scenario_yaml

SCENARIO_FILE = "scenario.yaml"
PROVENANCE_FILE = "provenance.json"
SWEEP_FILE = "sweep.yaml"
HERE = Path(__file__).resolve()


def _git(*args) -> str:
    """git's output in the package's folder; "" if git fails or is missing."""
    try:
        done = subprocess.run(["git", *args], cwd=HERE.parent, capture_output=True, text=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        return ""
    return done.stdout.strip() if done.returncode == 0 else ""


def rmfc_commit() -> str:
    """The commit of the checkout rmfc runs from, ``-dirty`` if its tracked files are
    changed; "unknown" outside a git checkout of rmfc (an installed wheel, even in a venv
    inside some other checkout, has its files untracked) or without git."""
    if not _git("ls-files", "--error-unmatch", HERE.name):
        return "unknown"
    return _git("describe", "--always", "--dirty", "--abbrev=40", "--exclude=*") or "unknown"


def versions() -> dict:
    return {"rmfc": rmfc_commit(), "drake": importlib.metadata.version("drake"),
            "python": platform.python_version(), "numpy": np.__version__}


def write_provenance(out: Path, argv, scenario=None) -> None:
    """provenance.json (``argv``, the command line, and the versions), and the scenario
    as resolved when the command ran one."""
    record = {"argv": list(argv), "versions": versions()}
    write_json(out / PROVENANCE_FILE, record)
    if scenario is not None:
        write_atomically(out / SCENARIO_FILE, scenario_yaml(scenario).encode())


def write_sweep_provenance(out: Path, argv, sweep, sweep_file) -> None:
    """provenance.json, the sweep file as given (a file, or a shipped sweep by name),
    and each run's scenario as resolved (its base after ``--base`` and ``--set``, then its
    overrides) as runs/<id>.yaml."""
    write_provenance(out, argv)
    write_atomically(out / SWEEP_FILE, resolve_file(sweep_file, sweep=True).read_bytes())
    for overrides in sweep.runs:
        path = result_path(out, sweep.base, overrides).with_suffix(".yaml")
        write_atomically(path, scenario_yaml(sweep.base.with_(**overrides)).encode())
