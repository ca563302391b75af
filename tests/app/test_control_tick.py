"""``rmfc control`` and its tick: the stage Diagram, said so, for a block the fused tick has
no step for, and not tried with ``--set controller_tick=stages``. (That it runs the fused
tick by default, tracking as the stage Diagram does, is test_lcm.py's lock-step test.)"""

import os
import subprocess
import sys


def _url() -> str:
    """A multicast port of this test run's own (test_lcm.py's ports are below 24600)."""
    return f"udpm://239.241.129.92:{24700 + os.getpid() % 900}?ttl=0"


def _control_without_robot(tmp_path, *args):
    """``rmfc control`` with no robot on its channels: what it says before it gives up."""
    return subprocess.run(
        [sys.executable, "-m", "rmfc.app.cli", "control", "paper", "--lcm", _url(), "--startup-timeout", "0.3", *args],
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )


def test_a_block_without_a_step_runs_the_stage_diagram_and_says_so(tmp_path):
    osc = ("--set", "controller=!Osc {}")
    done = _control_without_robot(tmp_path, *osc)
    assert done.returncode == 1 and "no status on RMFC_STATUS" in done.stderr, done.stderr
    assert done.stdout.splitlines()[0] == (
        "rmfc: control: controller_tick: fused: controller !Osc has no step the fused tick runs: "
        "running the stage Diagram"), done.stdout
    # Asked for the stage Diagram, it does not try the fused tick.
    done = _control_without_robot(tmp_path, *osc, "--set", "controller_tick=stages")
    assert done.returncode == 1 and "controller_tick" not in done.stdout, done.stdout
