"""The run over LCM: the robot's watchdog, the message systems, and the two processes."""

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from conftest import make_arm
from rmfc.app.lcm_pair import ROBOT_FIRST, run_pair, start_rmfc
from rmfc.app.simulate import metrics, simulate
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.scenario import load_scenario
from rmfc.systems.arm_status_receiver import ArmStatusReceiver
from rmfc.systems.arm_status_sender import ArmStatusSender
from rmfc.systems.command_watchdog import CommandWatchdog
from rmfc.systems.force_torque_receiver import ForceTorqueReceiver
from rmfc.systems.force_torque_sender import ForceTorqueSender
from rmfc.systems.torque_command_sender import TorqueCommandSender

SHORT = """name: short8
payload:
  mass: 8.0
trajectory:
  segment_time: 0.3
  transition_time: 0.1
  settle_time: 0.3
"""


def _port(index: int) -> int:
    """A multicast port of this test run's own, so that parallel runs do not cross-talk."""
    return 21000 + (os.getpid() % 900) * 4 + index


def _url(index: int) -> str:
    return f"udpm://239.241.129.92:{_port(index)}?ttl=0"


def _command(utime_us: int, torques) -> lcmt_panda_command:
    message = lcmt_panda_command()
    message.utime = utime_us
    message.num_joint_position = message.num_joint_velocity = 0
    message.num_joint_torque = len(torques)
    message.joint_torque = list(torques)
    return message


@pytest.fixture
def watchdog():
    arm, _ = make_arm(payload_mass=3.0, time_step=2.5e-4)
    n = arm.plant.num_velocities()
    kp, kd, limits = np.full(n, 400.0), np.full(n, 30.0), np.full(n, 150.0)
    q_start = np.linspace(-0.3, 0.4, n)
    dut = CommandWatchdog(arm.plant, 1e-3, 1.25e-4, 5e-3, kp, kd, limits, q_start)
    return dut, arm.plant, kp, kd, q_start


def _tick(dut, context, t, command, x):
    """One periodic update of the watchdog at time t; returns its outputs."""
    context.SetTime(t)
    dut.GetInputPort("lcmt_panda_command").FixValue(context, command.encode())
    dut.GetInputPort("state_estimated").FixValue(context, x)
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    return {name: dut.GetOutputPort(name).Eval(context).copy()
            for name in ("actuation", "timeouts", "clamped_ticks", "holding")}


def _gravity(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return -plant.CalcGravityGeneralizedForces(context)


def test_watchdog_holds_the_start_before_the_first_command_uncounted(watchdog):
    dut, plant, kp, kd, q_start = watchdog
    context = dut.CreateDefaultContext()
    q, v = q_start + 0.01, np.full(len(q_start), 0.2)
    out = _tick(dut, context, 0.000125, lcmt_panda_command(), np.concatenate([q, v]))
    np.testing.assert_allclose(out["actuation"], kp * (q_start - q) - kd * v + _gravity(plant, q), atol=1e-9)
    assert out["timeouts"][0] == 0 and out["holding"][0] == 1


def test_a_stale_command_holds_with_pd_and_gravity_once_per_event(watchdog):
    dut, plant, kp, kd, q_start = watchdog
    context = dut.CreateDefaultContext()
    n = len(q_start)
    tau = np.linspace(-5.0, 5.0, n)
    x1 = np.concatenate([q_start, np.zeros(n)])
    fresh = _tick(dut, context, 1.000125, _command(1_000_000, tau), x1)
    np.testing.assert_allclose(fresh["actuation"], tau, rtol=0, atol=0)  # followed as sent
    assert fresh["holding"][0] == 0
    # 6 ms later with no newer command: it holds where the arm was (q1), counted once.
    q1, v1 = q_start + 0.02, np.full(n, 0.1)
    stale = _tick(dut, context, 1.006125, _command(1_000_000, tau), np.concatenate([q1, v1]))
    np.testing.assert_allclose(stale["actuation"], -kd * v1 + _gravity(plant, q1), atol=1e-9)
    q2, v2 = q1 - 0.05, np.full(n, -0.3)
    held = _tick(dut, context, 1.007125, _command(1_000_000, tau), np.concatenate([q2, v2]))
    np.testing.assert_allclose(held["actuation"], kp * (q1 - q2) - kd * v2 + _gravity(plant, q2), atol=1e-9)
    assert stale["timeouts"][0] == held["timeouts"][0] == 1 and held["holding"][0] == 1
    # A command at the timeout's edge (5 ms old) is still followed and ends the hold.
    edge = _tick(dut, context, 1.013, _command(1_008_000, -tau), np.concatenate([q2, v2]))
    np.testing.assert_allclose(edge["actuation"], -tau, rtol=0, atol=0)
    assert edge["holding"][0] == 0 and edge["timeouts"][0] == 1


def test_torques_past_the_limits_are_clamped_and_counted(watchdog):
    dut, _, _, _, q_start = watchdog
    context = dut.CreateDefaultContext()
    n = len(q_start)
    x = np.concatenate([q_start, np.zeros(n)])
    tau = np.full(n, 10.0)
    tau[1], tau[3] = 400.0, -151.0
    out = _tick(dut, context, 0.000125, _command(0, tau), x)
    expected = tau.copy()
    expected[1], expected[3] = 150.0, -150.0
    np.testing.assert_allclose(out["actuation"], expected, rtol=0, atol=0)
    again = _tick(dut, context, 0.001125, _command(1000, np.full(n, 149.0)), x)
    assert out["clamped_ticks"][0] == again["clamped_ticks"][0] == 1


def test_the_messages_carry_state_wrench_and_the_echoed_stamp():
    n, dS = 6, 1e-3
    x = np.linspace(-1.0, 1.0, 2 * n)
    sender = ArmStatusSender(n, dS)
    context = sender.CreateDefaultContext()
    context.SetTime(0.0420625)  # a quarter plant step after the sample of 42 ms
    sender.GetInputPort("state_estimated").FixValue(context, x)
    sender.GetInputPort("actuation_applied").FixValue(context, np.arange(n, dtype=float))
    wire = sender.get_output_port().Eval(context)  # encoded, as on the wire
    status = lcmt_panda_status.decode(wire)
    assert status.utime == 42_000 and status.num_joints == n
    receiver = ArmStatusReceiver(np.zeros(2 * n))
    rcontext = receiver.CreateDefaultContext()
    receiver.get_input_port().FixValue(rcontext, wire)
    np.testing.assert_array_equal(receiver.GetOutputPort("state_estimated").Eval(rcontext), x)
    assert receiver.GetOutputPort("status_time").Eval(rcontext)[0] == pytest.approx(0.042, abs=1e-12)

    command = TorqueCommandSender(n)
    ccontext = command.CreateDefaultContext()
    command.GetInputPort("actuation").FixValue(ccontext, -np.arange(n, dtype=float))
    command.GetInputPort("status_time").FixValue(ccontext, [0.042])
    echoed = lcmt_panda_command.decode(command.get_output_port().Eval(ccontext))
    assert echoed.utime == 42_000 and echoed.num_joint_torque == n
    np.testing.assert_array_equal(echoed.joint_torque, -np.arange(n))

    F = np.array([0.1, -0.2, 0.3, 4.0, -5.0, 78.5])  # [moment; force]
    wrench = ForceTorqueSender(dS)
    wcontext = wrench.CreateDefaultContext()
    wcontext.SetTime(0.0420625)
    wrench.get_input_port().FixValue(wcontext, F)
    encoded = wrench.get_output_port().Eval(wcontext)
    message = lcmt_force_torque.decode(encoded)
    assert message.timestamp == 42_000 and (message.tx, message.fz) == (0.1, 78.5)
    unpack = ForceTorqueReceiver(np.ones(6))
    ucontext = unpack.CreateDefaultContext()
    unpack.get_input_port().FixValue(ucontext, lcmt_force_torque().encode())
    np.testing.assert_array_equal(unpack.get_output_port().Eval(ucontext), np.ones(6))  # none yet
    unpack.get_input_port().FixValue(ucontext, encoded)
    np.testing.assert_array_equal(unpack.get_output_port().Eval(ucontext), F)


def _rmfc(*args):
    return [sys.executable, "-m", "rmfc.app.cli", *args]


def test_the_controller_refuses_to_start_without_a_robot(tmp_path):
    start = time.perf_counter()
    done = subprocess.run(
        _rmfc("control", "paper", "--lcm", _url(0), "--startup-timeout", "1"),
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )
    assert done.returncode == 1
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and "no status on RMFC_STATUS within 1 s" in lines[0], done.stderr
    assert time.perf_counter() - start < 10.0
    assert not list(tmp_path.iterdir())


@pytest.mark.parametrize("text, message", [
    ("command:\n  los: 0.5\n", "command.los: unknown key for ChannelFaults (known: loss, delay_ms, from_message)"),
    ("status:\n  loss: 1.5\n", "status.loss: must be in [0, 1], got 1.5"),
    ("wrench:\n  delay_ms: -2\n", "wrench.delay_ms: must be in [0, 1000] ms, got -2"),
])
def test_a_bad_faults_file_is_refused_in_one_line_with_nothing_written(tmp_path, text, message):
    (tmp_path / "faults.yaml").write_text(text)
    done = subprocess.run(
        _rmfc("robot", "paper", "--faults", "faults.yaml", "--out", "out"),
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )
    assert done.returncode == 2
    assert done.stderr.strip() == f"rmfc: error: faults.yaml: {message}"
    assert not (tmp_path / "out").exists()


def test_the_controller_refuses_a_stale_status(tmp_path):
    bus, stop = DrakeLcm(_url(1)), threading.Event()
    status = lcmt_panda_status()
    status.utime, status.num_joints = 4000, 6
    for name in ("joint_position", "joint_position_desired", "joint_velocity", "joint_velocity_desired",
                 "joint_acceleration_desired", "joint_torque", "joint_torque_desired", "joint_torque_external"):
        setattr(status, name, [0.0] * 6)
    data = status.encode()

    def publish():
        while not stop.is_set():
            bus.Publish("RMFC_STATUS", data)
            time.sleep(1e-3)

    thread = threading.Thread(target=publish, daemon=True)
    thread.start()
    try:
        done = subprocess.run(
            _rmfc("control", "paper", "--lcm", _url(1), "--startup-timeout", "1"),
            cwd=tmp_path, capture_output=True, text=True, timeout=60,
        )
    finally:
        stop.set()
        thread.join()
    assert done.returncode == 1
    assert done.stderr.strip() == (
        "rmfc: error: RMFC_STATUS: the status is stale: its stamp stays at 4000 us for 1 s"
    ), done.stderr


def _run_pair(tmp_path, index, control_args=()):
    (tmp_path / "short8.yaml").write_text(SHORT)
    run = run_pair(Path("short8.yaml"), _url(index), tmp_path, control_args=control_args)
    return run.robot, run.control, run.robot_stderr, run.control_stdout


@pytest.mark.slow
def test_robot_and_controller_over_lcm_track_as_in_one_process(tmp_path):
    run, control, robot_err, control_out = _run_pair(tmp_path, 2)
    lcm, record = run["lcm"], run["runs"][0]
    ticks = lcm["ticks_after_start"]
    assert ticks == 1400  # 0.7 s of motion (1 + 3 x 0.3 s) ... and 0.3 s of settle, at 1 kHz
    assert lcm["commands_answering_ticks_after_start"] + lcm["commands_lost"] == ticks
    assert lcm["commands_lost"] <= 0.05 * ticks, lcm
    assert lcm["status_sent"] == lcm["wrench_sent"] == lcm["ticks"] and lcm["status_dropped"] == 0
    assert 0 < lcm["latency_ms"]["p50"] <= lcm["latency_ms"]["p99"] < lcm["timeout_ms"]
    assert control["status_received"] >= 0.95 * ticks and control["commands_dropped"] == 0
    assert 0 < control["compute_ms"]["p50"] <= control["compute_ms"]["p99"] < 5.0
    assert "compute p50" in control_out
    in_process = metrics(simulate(load_scenario(tmp_path / "short8.yaml")))
    ratio = record["peak_error_mm"]["norm"] / in_process["peak_error_mm"]["norm"]
    assert 0.5 < ratio < 2.0, (record["peak_error_mm"], in_process["peak_error_mm"])
    assert record["final_error_mm"] < 2.0 * in_process["final_error_mm"]
    assert record["sim_s"] == pytest.approx(1.4, abs=2e-3) and not record["diverged"]


@pytest.mark.slow
def test_lost_commands_make_the_robot_count_a_timeout_and_hold(tmp_path):
    (tmp_path / "faults.yaml").write_text("command:\n  loss: 1.0\n  from_message: 100\n")
    run, control, robot_err, _ = _run_pair(tmp_path, 3, control_args=("--faults", "faults.yaml"))
    lcm = run["lcm"]
    assert lcm["timeout_events"] == 1 and lcm["holding_at_end"], lcm
    assert control["commands_sent"] == 100 and 95 <= lcm["commands_received"] <= 100  # a few lost under load
    assert control["commands_dropped"] > 1000
    holds = [line for line in robot_err.splitlines() if "holding" in line]
    assert len(holds) == 1 and "no command newer than 5 ms" in holds[0]
    # It holds where the arm was when the commands stopped, 0.1 s into the path, to the
    # end: the final error is the distance from there to the path's end, within 10 mm.
    path = MakePaulPath(load_scenario(tmp_path / "short8.yaml"))
    held = path.evaluate(0.1)[0].translation() - path.evaluate(path.duration)[0].translation()
    assert run["runs"][0]["final_error_mm"] == pytest.approx(np.linalg.norm(held) * 1e3, abs=10.0)


@pytest.mark.slow
def test_ctrl_c_ends_both_with_their_records(tmp_path):
    (tmp_path / "short8.yaml").write_text(SHORT)
    url = _url(4)
    robot = start_rmfc(["robot", "short8.yaml", "--lcm", url, "--out", "robot", "--wait", "30"], tmp_path)
    time.sleep(ROBOT_FIRST)
    control = start_rmfc(["control", "short8.yaml", "--lcm", url, "--out", "control", "--startup-timeout", "20"],
                         tmp_path)
    while "started" not in control.stdout.readline():
        pass
    time.sleep(0.3)
    for process in (control, robot):
        process.send_signal(signal.SIGINT)
    assert control.wait(timeout=30) == 130 and robot.wait(timeout=30) == 130
    run = json.loads((tmp_path / "robot" / "metrics.json").read_text())
    assert run["interrupted"] and 0 < run["runs"][0]["sim_s"] < 1.4
    assert json.loads((tmp_path / "control" / "control.json").read_text())["interrupted"]
