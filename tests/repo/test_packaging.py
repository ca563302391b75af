"""`pip install .` (not editable) ships the models and every scenario; shipped
scenarios run by name from any folder."""

import json
import os
import platform
import shutil
import subprocess
import sys
import sysconfig
import zipfile
from importlib.metadata import version
from pathlib import Path

import pytest

from helpers import REPO
NOT_SOURCE = shutil.ignore_patterns(".venv", ".git", "out", "build", "*.egg-info", "__pycache__", ".pytest_cache")


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    """(the wheel built from a copy of the source, a fresh venv with it installed).

    ``pip install .`` into a fresh venv, not editable. Only its dependencies come from the
    test's own environment (a .pth line, which adds the folder but not its .pth hooks, so
    the editable rmfc there stays out): the test needs no download of drake.
    """
    root = tmp_path_factory.mktemp("packaging")
    shutil.copytree(REPO, root / "src", ignore=NOT_SOURCE)
    subprocess.run([sys.executable, "-m", "venv", str(root / "venv")], check=True)
    python = root / "venv" / "bin" / "python"
    site = subprocess.run(
        [str(python), "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
        check=True, capture_output=True, text=True,
    ).stdout.strip()
    (Path(site) / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    pip = [str(python), "-m", "pip", "-q", "--disable-pip-version-check"]
    subprocess.run(pip + ["install", "--no-deps", str(root / "src")], check=True)
    subprocess.run(pip + ["wheel", "--no-deps", str(root / "src"), "-w", str(root / "dist")], check=True)
    (wheel,) = (root / "dist").glob("rmfc-*.whl")
    return wheel, root / "venv" / "bin", Path(site)


def test_the_wheel_declares_its_license_as_an_spdx_expression_and_ships_its_file(installed):
    """setuptools >= 77's form: the TOML table it deprecates warned through every install."""
    wheel, _, _ = installed
    with zipfile.ZipFile(wheel) as archive:
        (metadata,) = [n for n in archive.namelist() if n.endswith(".dist-info/METADATA")]
        headers = archive.read(metadata).decode().split("\n\n")[0].splitlines()
        assert archive.read(metadata.replace("METADATA", "licenses/LICENSE")) == (REPO / "LICENSE").read_bytes()
    assert "License-Expression: BSD-3-Clause" in headers and "License-File: LICENSE" in headers


def test_make_says_in_one_line_which_python_and_drake_it_runs_on():
    """`make paper` and `make test` print it first (their `versions` prerequisite); here on
    this interpreter's venv, which -o keeps make from reinstalling."""
    venv = Path(sys.prefix)
    done = subprocess.run(["make", "-s", "-o", f"{venv}/.installed", f"VENV={venv}", "versions"],
                          cwd=REPO, capture_output=True, text=True, check=True)
    assert done.stdout == f"rmfc: Python {platform.python_version()}, drake {version('drake')}\n"


def _shipped(folder: Path) -> set:
    return {path.relative_to(REPO).as_posix() for path in folder.glob("*.yaml")}


def test_the_wheel_holds_every_model_and_shipped_scenario(installed):
    wheel, _, _ = installed
    names = set(zipfile.ZipFile(wheel).namelist())
    expected = {f"rmfc/models/{p.name}" for p in (REPO / "models").iterdir() if p.suffix in (".urdf", ".xml")}
    expected |= {f"rmfc/{p}" for p in _shipped(REPO / "scenarios") | _shipped(REPO / "scenarios" / "sweeps")}
    assert len(expected) > 15
    assert expected <= names, sorted(expected - names)


def _run_installed(bin_dir: Path, cwd: Path, command: str, *args):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    return subprocess.run([str(bin_dir / command), *args], cwd=cwd, env=env, capture_output=True, text=True)


def test_every_shipped_scenario_and_sweep_loads_by_name_from_the_installed_package(installed, tmp_path):
    _, bin_dir, site = installed
    script = (
        "import rmfc\n"
        "from rmfc.scenarios import shipped_names\n"
        "from rmfc.scenario import load_scenario\n"
        "from rmfc.app.sweep import load_sweep\n"
        "assert rmfc.__file__.startswith(%r), rmfc.__file__\n"
        "print(sorted((n, load_scenario(n).name) for n in shipped_names()))\n"
        "print(sorted((n, len(load_sweep(n).runs)) for n in shipped_names(sweep=True)))\n"
    ) % str(site)
    done = _run_installed(bin_dir, tmp_path, "python", "-c", script)
    assert done.returncode == 0, done.stderr
    scenarios, sweeps = (eval(line) for line in done.stdout.splitlines())
    assert {n for n, _ in scenarios} == {Path(p).stem for p in _shipped(REPO / "scenarios")}
    assert dict(sweeps)["paper"] == 8 and dict(sweeps)["robustness"] == 56


@pytest.mark.slow
def test_rmfc_run_paper_runs_the_shipped_scenario_from_any_folder(installed, tmp_path):
    _, bin_dir, _ = installed
    done = _run_installed(bin_dir, tmp_path, "rmfc", "run", "paper", "--out", "res")
    assert done.returncode == 0, done.stderr
    (run,) = json.loads((tmp_path / "res" / "metrics.json").read_text())["runs"]
    # The paper's no-load N = 2 run: 8.3316 mm final in the committed paper table.
    assert run["name"] == "paper"
    assert abs(run["final_error_mm"] - 8.3316) < 1e-4


@pytest.mark.parametrize("runs, expected", [(True, "python3.12 -m venv .venv"), (False, "python3 -m venv .venv")])
def test_make_takes_the_newest_python_of_312_or_later_that_runs_else_python3(tmp_path, runs, expected):
    """A python3.12 on PATH that runs is taken; one that does not (a pyenv shim of another
    version) is skipped for python3."""
    fake = tmp_path / "python3.12"
    fake.write_text(f"#!/bin/sh\nexit {0 if runs else 1}\n")
    fake.chmod(0o755)
    # No other python3.1x on PATH, and none of the outer make's variables (under `make test`
    # this runs inside make, whose MAKEFLAGS would print "Entering directory").
    env = {k: v for k, v in os.environ.items() if not k.startswith("MAKE") and k != "PYTHON"}
    done = subprocess.run(["make", "--no-print-directory", "-n", "-B", ".venv/.installed"], cwd=REPO,
                          capture_output=True, text=True, env={**env, "PATH": f"{tmp_path}:/usr/bin:/bin"})
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[0] == expected
