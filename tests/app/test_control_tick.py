"""``rmfc control`` and its tick: the stage Diagram, said so, for a block the fused tick has
no step for, and not tried with ``controller_tick: stages``; a baseline's fused tick under
the Simulator. (That it runs the fused tick by default, tracking as the stage Diagram does,
is test_lcm.py's lock-step test.)"""

import functools
import os
import subprocess
import sys

import pytest

from rmfc import Scenario
from rmfc.app import control
from rmfc.diagrams import over_lcm
from rmfc.systems.stages.force_convergent_estimator import ForceConvergentEstimator

pytestmark = pytest.mark.serial  # wall-clock timed LCM processes, multicast ports: run alone


def _url() -> str:
    """A multicast port of this test run's own (test_lcm.py's ports are below 24600)."""
    return f"udpm://239.241.129.92:{24700 + os.getpid() % 900}?ttl=0"


def _control_without_robot(tmp_path, *args):
    """``rmfc control`` with no robot on its channels: what it says before it gives up."""
    return subprocess.run(
        [sys.executable, "-m", "rmfc.app.cli", "control", "paper", "--lcm", _url(), "--startup-timeout", "0.3", *args],
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )


class _Own(ForceConvergentEstimator):
    """A user's estimator: the paper's, in a LeafSystem of its own (no step the fused tick runs)."""


def _own(a):
    return _Own(a.controller.servo_period, a.sensor_period, a.controller.N, a.initial_F_S_gravity,
                compute_offset=a.compute_offset)


@pytest.mark.parametrize("tick", ["fused", "stages"])
def test_a_block_without_a_step_runs_the_stage_diagram_and_says_so(monkeypatch, tick):
    """In process, the controller built with ``blocks=`` (``rmfc control`` has no flag for
    them), with no robot on its in-memory bus."""
    monkeypatch.setattr(over_lcm, "MakeController", functools.partial(over_lcm.MakeController,
                                                                      blocks={"estimator": _own}))
    monkeypatch.setattr(control, "request_realtime", lambda: "SCHED_OTHER")  # pytest itself stays as it is
    said = []
    with pytest.raises(control.NoRobot, match="no status on RMFC_STATUS"):
        control.run_control(Scenario().with_(controller_tick=tick), control.ControlOptions("memq://", startup_timeout=0.3),
                            lambda line, flush=False: said.append(line))
    if tick == "fused":
        assert said[0] == ("rmfc: control: controller_tick: fused: blocks['estimator'] (test_control_tick._Own) "
                           "has no step the fused tick runs: running the stage Diagram"), said
    else:  # asked for the stage Diagram, it does not try the fused tick
        assert not any("controller_tick" in line for line in said), said
    assert said[-1] == "rmfc: control: the direct loop does not run the stage Diagram: the Simulator runs it", said


def test_a_baseline_runs_its_fused_tick_under_the_simulator(tmp_path):
    done = _control_without_robot(tmp_path, "--set", "controller=!Osc {}")
    assert done.returncode == 1 and "no status on RMFC_STATUS" in done.stderr, done.stderr
    assert done.stdout.splitlines()[0] == (
        "rmfc: control: the direct loop does not run a baseline's fused tick (OscStep): the Simulator runs it"), done.stdout
