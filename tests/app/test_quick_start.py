"""The README's first steps as a new user takes them: the clone line, and every command of
its quick start, each run clean from a fresh folder."""

import json
import re
import shlex
import subprocess
import sys

import pytest

from helpers import REPO

README = (REPO / "README.md").read_text()
# What ends a command that otherwise serves until Ctrl-C: --meshcat holds the page after the
# run, teleop runs until Escape. Any free port, as fast as it goes, then stop.
ENDS = {"--meshcat": ["--port", "0", "--realtime", "0", "--hold", "0"], "teleop": ["--port", "0", "--duration", "0.2"]}


def _quick_start() -> list:
    """The commands of the README's quick start, without their comments."""
    (block,) = re.findall(r"## Quick start\n\n```sh\n(.*?)```", README, flags=re.DOTALL)
    return [shlex.split(line, comments=True) for line in block.splitlines() if line.strip()]


def test_the_readme_clones_into_a_folder_that_cannot_shadow_the_package():
    """A clone named ``rmfc`` is a namespace package from its parent folder, and hides the
    installed one (``cannot import name 'MakeRmfcDiagram' from 'rmfc' (unknown location)``);
    a name that is no identifier can never be imported."""
    (line,) = [line for line in README.splitlines() if line.startswith("git clone ")]
    folder = shlex.split(line, comments=True)[3]
    assert not folder.isidentifier() and f"cd {folder}" in line


@pytest.mark.slow
@pytest.mark.parametrize("command", _quick_start(), ids=" ".join)
def test_every_quick_start_command_runs_clean(tmp_path, command):
    assert command[0] == ".venv/bin/rmfc"
    args = command[1:] + [extra for flag, extras in ENDS.items() if flag in command for extra in extras]
    done = subprocess.run([sys.executable, "-m", "rmfc.app.cli", *args], cwd=tmp_path, capture_output=True,
                          text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    assert "diverged" not in done.stdout + done.stderr
    if args[0] == "run":  # tracked, and the run the command asked for
        (run,) = json.loads((tmp_path / "out" / "run" / "paper" / "metrics.json").read_text())["runs"]
        assert not run["diverged"]
        assert re.search(r"^rmfc: paper: peak \d+\.\d+ mm, final \d+\.\d+ mm, tracked;", done.stdout, flags=re.MULTILINE)
        (setting,) = [args[i + 1] for i, arg in enumerate(args) if arg == "--set"]
        assert (run["load_kg"], run["controller"]) == {
            "payload.mass=8": (8.0, "rmfc"), "controller.estimator=!LoadMatched {}": (0.0, "rmfc[estimator=LoadMatched]"),
        }[setting]
    else:
        assert "rmfc: teleop: stopped at 0.20 s" in done.stdout
