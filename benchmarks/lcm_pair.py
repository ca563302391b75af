"""``rmfc robot`` and ``rmfc control`` as two processes on one machine, for tests and benchmarks."""

from __future__ import annotations

import dataclasses
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

from rmfc.app.robot import EXIT_HELD, EXIT_STOPPED

#: Between starting the robot and the controller (s): the robot is up first, as on hardware.
ROBOT_FIRST = 0.5


def start_rmfc(args, cwd) -> subprocess.Popen:
    """``rmfc ARGS`` as a child, with SIGINT at its default (a background shell starts
    its jobs with it ignored) so that Ctrl-C reaches it."""
    return subprocess.Popen(
        [sys.executable, "-m", "rmfc.app.cli", *map(str, args)], cwd=cwd,
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL),
    )


@dataclasses.dataclass
class PairRun:
    robot: dict  # the robot's metrics.json
    control: dict  # the controller's control.json
    robot_stderr: str
    control_stdout: str
    codes: tuple = (0, 0)  # the exit codes of (robot, control)


class PairFailed(RuntimeError):
    """Either process ended with a non-zero exit code."""


#: The exit codes a run may end with and still have written its records: completed,
#: diverged (the robot's record says so), a reflex's stop, a hold at the end.
RECORDED = (0, 3, EXIT_STOPPED, EXIT_HELD)


def pair_cores() -> tuple:
    """(the robot's core, the controller's): two of the cores this process may use, each
    end on its own (``--cpu``); () on a machine with fewer."""
    cores = sorted(os.sched_getaffinity(0))
    return tuple(cores[:2]) if len(cores) >= 2 else ()


def run_pair(scenario: Path, url: str, folder: Path, robot_args=(), control_args=(), timeout=120.0,
             cores=()) -> PairRun:
    """Runs the robot (out ``folder``/robot) and then the controller (``folder``/control)
    on ``url``, each pinned to its core of ``cores`` (``pair_cores``; () leaves them to
    the kernel), and waits for both. Raises PairFailed for an exit code other than
    ``RECORDED``'s."""
    common = [scenario, "--lcm", url]
    pinned = [("--cpu", core) for core in cores] or [(), ()]
    robot = start_rmfc(["robot", *common, "--out", folder / "robot", "--force", "--wait", 30, *pinned[0],
                        *robot_args], folder)
    time.sleep(ROBOT_FIRST)
    control = start_rmfc(["control", *common, "--out", folder / "control", "--force", "--startup-timeout", 20,
                          *pinned[1], *control_args], folder)
    c_out, c_err = control.communicate(timeout=timeout)
    r_out, r_err = robot.communicate(timeout=timeout)
    for name, process, err in (("control", control, c_err), ("robot", robot, r_err)):
        if process.returncode not in RECORDED:
            raise PairFailed(f"rmfc {name} exited with {process.returncode}: {err.strip()}")
    return PairRun(
        json.loads((folder / "robot" / "metrics.json").read_text()),
        json.loads((folder / "control" / "control.json").read_text()),
        r_err, c_out, (robot.returncode, control.returncode),
    )
