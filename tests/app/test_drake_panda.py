"""Against ends built only from Drake's own Panda LCM systems (benchmarks/drake_panda.py):
a PD client of them drives ``rmfc robot``, and ``rmfc control`` drives a robot of them
with the driver's timing. Both run in lock-step, so a run that tracks is the same on any
machine; one that diverges is not (see the old loop's case below)."""

import json
import os

import numpy as np
import pytest

from drake_panda import run_driver_timed_robot, run_pd_client
from lcm_pair import start_rmfc
from rmfc.app.simulate import metrics, simulate
from rmfc.scenario import load_scenario

pytestmark = pytest.mark.serial  # wall-clock timed LCM processes, multicast ports: run alone

SETTLE = ("--set", "trajectory.settle_time=0.3")  # the Panda's path, a short settle


def _url(index: int) -> str:
    return f"udpm://239.241.129.92:{23000 + (os.getpid() % 900) * 4 + index}?ttl=0"


@pytest.mark.slow
def test_a_pd_client_of_drakes_panda_systems_holds_the_arm_against_rmfc_robot(tmp_path):
    url = _url(0)
    robot = start_rmfc(["robot", "panda", "--protocol", "franka", "--lockstep", "--lcm", url, "--out", "robot",
                        "--wait", "30", *SETTLE], tmp_path)
    client = run_pd_client(url)
    _, stderr = robot.communicate(timeout=120)
    assert robot.returncode == 0, stderr
    run = json.loads((tmp_path / "robot" / "metrics.json").read_text())
    lcm = run["lcm"]
    # Every status after the first command answered, none refused or expired: the client
    # stamps each command with its status's utime through PandaCommandSender's context time.
    assert run["outcome"] == "completed" and lcm["commands_lost"] == 0, lcm
    assert lcm["commands_refused"] == lcm["commands_expired_on_arrival"] == 0, lcm
    assert lcm["ticks_after_start"] == 3700  # 3.4 s of path and 0.3 s of settle, all answered
    assert client["answered"] >= lcm["ticks_after_start"]
    # The driver's gains and FCI's gravity hold the start still: no path reflex on the
    # robot stops a client that does not follow the path.
    np.testing.assert_allclose(client["q_last"], client["q_hold"], atol=1e-4)


@pytest.mark.slow
@pytest.mark.parametrize("sets, code", [
    ((), 0),  # the shipped Panda loop: delay-tolerant, its self-motion held
    # The old loop, with the guard's joint speed at 1 rad/s: its self-motion grows from
    # rounding noise (the robot steps while the controller starts up, a varying number of
    # ticks), so when and on which joint it passes the bound varies from run to run, 0.1 to
    # 1.6 s. Braking from the URDF's 2.2-2.6 rad/s the arm then moved 12 to 142 mm (9 runs);
    # from 1 rad/s, 8 to 24 mm (5 runs), the same bound whenever it is passed.
    (("--set", "controller.estimator=!ForceConvergent {}", "--set", "controller.null_space=!NoNullSpace {}",
      "--set", "guard.max_joint_velocity=1.0"), 4),
])
def test_rmfc_control_against_a_driver_timed_robot_of_drakes_panda_systems(tmp_path, sets, code):
    url = _url(1 + code)
    control = start_rmfc(["control", "panda", "--protocol", "franka", "--lcm", url, "--startup-timeout", "30",
                          *SETTLE, *sets], tmp_path)
    overrides = dict(text.split("=", 1) for text in (*SETTLE, *sets)[1::2])
    scenario = load_scenario("panda").with_(**{k: float(v) if k.endswith(("time", "velocity")) else v for k, v in overrides.items()})
    run = run_driver_timed_robot(scenario, url)
    stdout, stderr = control.communicate(timeout=60)
    assert control.returncode == code, stderr
    summary = stdout.strip().splitlines()[-1]
    if code == 0:
        # Tracks within 2x the one-process run's peak (0.116 mm; from the robot's hold,
        # over the link, 0.015 mm).
        assert summary.endswith("; completed") and run.ended == "completed", summary
        one_process = metrics(simulate(scenario))["peak_error_mm"]["norm"]
        assert np.max(run.p_error) * 1e3 <= 2 * one_process, (np.max(run.p_error), one_process)
    else:
        # The old loop: the Panda's self-motion runs its joints past the guard's speed.
        # The controller stops itself on it, brakes, and says so; it never says completed.
        assert "; stopped: joint_velocity of panda_joint" in summary and "braked to rest" in summary, summary
        assert run.ended.startswith("no answer")
        assert np.max(run.p_error) < 0.05  # within 5 cm of the path, against 1.1 m unchecked
