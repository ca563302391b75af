"""The run over LCM: the robot's watchdog, the message systems, and the two processes."""

import json
import os
import select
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
from pydrake.manipulation import PandaControlMode
from pydrake.systems.analysis import Simulator

from lcm_pair import ROBOT_FIRST, run_pair, start_rmfc
from rmfc.app.lcm_link import wall_utime
from rmfc.app.robot import EXIT_HELD, EXIT_STOPPED
from rmfc.app.robot_protocol import FrankaCommands
from rmfc.app.simulate import metrics, run_result
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.lcm_wire import DefaultChannels
from rmfc.diagrams.over_lcm import MakeLcmController, MakeLcmRobot, StartBumpless
from rmfc.diagrams.rmfc_diagram import MakeRmfcDiagram
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.scenario import load_scenario
from rmfc.systems.lcm.arm_status_receiver import ArmStatusReceiver
from rmfc.systems.lcm.arm_status_sender import ArmStatusSender
from rmfc.systems.lcm.force_torque_receiver import ForceTorqueReceiver
from rmfc.systems.lcm.force_torque_sender import ForceTorqueSender
from rmfc.systems.lcm.joint_gravity import JointGravity
from rmfc.systems.lcm.torque_command_sender import TorqueCommandSender

pytestmark = pytest.mark.serial  # wall-clock timed LCM processes, multicast ports: run alone

#: The paper's path, short (3 x 0.6 s): the joints move at up to 2.5 rad/s, within the
#: Stanford arm's speed limits.
SHORT = """name: short8
payload:
  mass: 8.0
trajectory:
  segment_time: 0.6
  transition_time: 0.1
  settle_time: 0.3
"""


def _port(index: int) -> int:
    """A multicast port of this test run's own, so that parallel runs do not cross-talk."""
    return 21000 + (os.getpid() % 900) * 4 + index


def _url(index: int) -> str:
    return f"udpm://239.241.129.92:{_port(index)}?ttl=0"


def test_the_messages_carry_state_wrench_and_the_echoed_stamp():
    n, dS = 6, 1e-3
    x = np.linspace(-1.0, 1.0, 2 * n)
    sender = ArmStatusSender(n, dS)
    context = sender.CreateDefaultContext()
    context.SetTime(0.0420625)  # a quarter plant step after the sample of 42 ms
    sender.GetInputPort("estimated_state").FixValue(context, x)
    sender.GetInputPort("actuation_applied").FixValue(context, np.arange(n, dtype=float))
    wire = sender.get_output_port().Eval(context)  # encoded, as on the wire
    status = lcmt_panda_status.decode(wire)
    assert status.utime == 42_000 and status.num_joints == n
    assert status.robot_mode == status.kMove  # the mode input not connected
    # the fields Drake's Franka driver fills from FCI in torque control
    assert status.control_mode == status.CONTROL_MODE_TORQUE and status.control_command_success_rate == 1.0
    np.testing.assert_array_equal(status.joint_position_desired, x[:n])  # q_d follows q
    np.testing.assert_array_equal(status.joint_torque_external, np.zeros(n))  # free space, the load known
    sender.GetInputPort("command_success_rate").FixValue(context, [0.97])
    assert lcmt_panda_status.decode(sender.get_output_port().Eval(context)).control_command_success_rate == 0.97
    sender.GetInputPort("state_time").FixValue(context, [0.041])  # a station a tick late says so
    assert lcmt_panda_status.decode(sender.get_output_port().Eval(context)).utime == 41_000
    receiver = ArmStatusReceiver(np.zeros(2 * n), np.full(n, 7.0))
    rcontext = receiver.CreateDefaultContext()
    receiver.get_input_port().FixValue(rcontext, lcmt_panda_status().encode())  # none yet
    np.testing.assert_array_equal(receiver.GetOutputPort("actuation_reported").Eval(rcontext), np.full(n, 7.0))
    receiver.get_input_port().FixValue(rcontext, wire)
    np.testing.assert_array_equal(receiver.GetOutputPort("estimated_state").Eval(rcontext), x)
    # the applied torques travel as joint_torque_desired, for the delay-tolerant estimator
    np.testing.assert_array_equal(receiver.GetOutputPort("actuation_reported").Eval(rcontext), np.arange(n))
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
    wrench.GetInputPort("wrist_wrench").FixValue(wcontext, F)
    encoded = wrench.get_output_port().Eval(wcontext)
    message = lcmt_force_torque.decode(encoded)
    assert message.timestamp == 42_000 and (message.tx, message.fz) == (0.1, 78.5)
    wrench.GetInputPort("wrench_time").FixValue(wcontext, [0.040])  # a station 2 ticks late says so
    assert lcmt_force_torque.decode(wrench.get_output_port().Eval(wcontext)).timestamp == 40_000
    unpack = ForceTorqueReceiver(np.ones(6))
    ucontext = unpack.CreateDefaultContext()
    unpack.get_input_port().FixValue(ucontext, lcmt_force_torque().encode())
    np.testing.assert_array_equal(unpack.GetOutputPort("wrist_wrench").Eval(ucontext), np.ones(6))  # none yet
    unpack.get_input_port().FixValue(ucontext, encoded)
    np.testing.assert_array_equal(unpack.GetOutputPort("wrist_wrench").Eval(ucontext), F)
    assert unpack.GetOutputPort("wrench_time").Eval(ucontext)[0] == pytest.approx(0.042, abs=1e-12)


def test_over_drakes_franka_protocol_the_status_reports_torques_without_gravity_on_the_robots_clock():
    n, dS = 6, 1e-3
    model = MakeControllerModel(load_scenario("paper_8kg"))
    q = model.q0 + 0.1
    gravity = JointGravity(model.arm.plant)
    gcontext = gravity.CreateDefaultContext()
    gravity.get_input_port().FixValue(gcontext, np.concatenate([q, np.ones(n)]))
    g = gravity.get_output_port().Eval(gcontext)
    np.testing.assert_allclose(g, model.arm.holding_torque(q), rtol=1e-12)  # what holds the arm and load
    sender = ArmStatusSender(n, dS)
    context = sender.CreateDefaultContext()
    context.SetTime(0.0420625)
    sender.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, np.zeros(n)]))
    sender.GetInputPort("actuation_applied").FixValue(context, g + 1.0)
    sender.GetInputPort("actuation_desired").FixValue(context, np.ones(n))  # FCI's tau_J_d: without g
    wire = lcmt_panda_status.decode(sender.get_output_port().Eval(context))
    np.testing.assert_array_equal(wire.joint_torque, g + 1.0)
    np.testing.assert_array_equal(wire.joint_torque_desired, np.ones(n))
    wire.utime = wall_utime()  # as the driver stamps it
    receiver = ArmStatusReceiver(np.zeros(2 * n), clock="robot_utime")
    rcontext = receiver.CreateDefaultContext()
    receiver.get_input_port().FixValue(rcontext, wire.encode())
    assert receiver.GetOutputPort("status_time").Eval(rcontext)[0] == pytest.approx(0.042, abs=1e-12)


def _first_status(protocol):
    """The robot's first status, holding the start before any command."""
    robot = MakeLcmRobot(load_scenario("paper_8kg"), protocol=protocol)
    simulator = Simulator(robot)
    robot.GetInputPort("lcmt_panda_command").FixValue(simulator.get_mutable_context(), lcmt_panda_command().encode())
    simulator.AdvanceTo(1.25e-3)
    return lcmt_panda_status.decode(robot.GetOutputPort("lcmt_panda_status").Eval(simulator.get_context()))


def test_over_drakes_franka_protocol_the_robot_reports_tau_J_d_without_the_gravity_it_holds():
    ours, franka = _first_status("rmfc"), _first_status("franka")
    np.testing.assert_array_equal(franka.joint_torque, ours.joint_torque)  # the hold: about g(q0)
    assert np.linalg.norm(ours.joint_torque) > 10.0
    np.testing.assert_allclose(franka.joint_torque_desired, np.asarray(ours.joint_torque) - _gravity_at(franka),
                               atol=1e-9)
    np.testing.assert_array_equal(ours.joint_torque_desired, ours.joint_torque)
    assert franka.robot_utime == franka.utime == 1000  # the app stamps utime with the wall clock


def _gravity_at(status):
    model = MakeControllerModel(load_scenario("paper_8kg"))  # the same arm and load as the robot's
    return model.arm.holding_torque(np.asarray(status.joint_position))


def _command_for(protocol, status):
    """The command the controller answers ``status`` with (on an in-memory bus), and the
    torques it takes the robot to have applied."""
    bus = DrakeLcm("memq://")
    diagram = MakeLcmController(load_scenario("paper_8kg"), bus, DefaultChannels(protocol), protocol)
    simulator = Simulator(diagram)
    bus.Publish(DefaultChannels(protocol).status, status.encode())
    bus.HandleSubscriptions(0)
    simulator.AdvanceTo(2e-3)
    context, controller = simulator.get_context(), diagram.GetSubsystemByName("controller")
    reported = controller.GetInputPort("actuation_reported").Eval(controller.GetMyContextFromRoot(context))
    return lcmt_panda_command.decode(diagram.GetOutputPort("lcmt_panda_command").Eval(context)), reported


def test_over_drakes_franka_protocol_the_controller_leaves_gravity_out_of_its_command():
    status = _first_status("rmfc")
    ours, ours_reported = _command_for("rmfc", status)
    status.joint_torque_desired = [0.0] * status.num_joints  # FCI's tau_J_d of the same hold
    status.robot_utime, status.utime = status.utime, wall_utime()
    franka, franka_reported = _command_for("franka", status)
    g = _gravity_at(status)
    np.testing.assert_allclose(franka.joint_torque, np.asarray(ours.joint_torque) - g, atol=1e-9)
    np.testing.assert_allclose(franka_reported, g, atol=1e-12)  # what it reads: tau_J_d + g
    np.testing.assert_allclose(ours_reported, status.joint_torque, atol=1e-9)


def _franka_command(torques, utime):
    command = lcmt_panda_command()
    command.utime, command.num_joint_torque, command.joint_torque = utime, len(torques), list(torques)
    command.num_joint_position = command.num_joint_velocity = 0
    command.control_mode_expected = int(PandaControlMode.kTorque)
    return command.encode()


def test_a_franka_command_answers_the_status_it_stamps_and_ages_on_the_wall_clock():
    now = wall_utime()
    lockstep = FrankaCommands(6, 0.02, lockstep=True)
    lockstep.status_sent(now - 3_000, 40_000, 40_000)
    lockstep.status_sent(now - 2_000, 41_000, 41_000)
    lockstep.status_sent(now + 5_000, 42_000, 42_000)
    data = _franka_command(-np.ones(6), now - 2_000)  # rmfc control echoes the status's utime
    lockstep.handler(data)
    lockstep.handler(data)  # sent again: the same stamp
    assert lockstep.take(print) and lockstep.duplicates == 1
    assert lockstep.latest_stamp == 41_000 and set(lockstep.arrivals) == {41_000}
    assert lockstep.latest.utime == 42_000  # lock-step does not age it: the robot's time
    assert lockstep.expired == 0 and lockstep.expired_why() is None
    np.testing.assert_array_equal(lockstep.latest.joint_torque, -np.ones(6))  # the watchdog adds g
    # The driver's age is |now - utime| on its wall clock, taken when the command arrives:
    # this test's own few microseconds between stamping and taking it stay within a tick.
    tick = 1_000
    real_time = FrankaCommands(6, 0.02, lockstep=False)
    real_time.status_sent(now - 40_000, 41_000, 42_000)  # a client on its own clock: the status before
    real_time.handler(_franka_command(np.zeros(6), wall_utime() - 30_000))  # stamped 30 ms ago
    assert real_time.take(print)
    age_us = 42_000 - real_time.latest.utime  # the watchdog's age: t - utime
    assert 30_000 <= age_us < 30_000 + tick, age_us  # so a 20 ms timeout holds the arm
    assert real_time.expired == 1 and "older than 20 ms on arrival" in real_time.expired_why()
    future = FrankaCommands(6, 0.02, lockstep=False)
    future.status_sent(now, 41_000, 42_000)
    future.handler(_franka_command(np.zeros(6), wall_utime() + 30_000))  # as the driver: |now - utime|
    assert future.take(print)
    age_us = 42_000 - future.latest.utime
    assert 30_000 - tick < age_us <= 30_000, age_us
    # Drake's PandaCommandSender stamps a Simulator's time: 5 ms since its start is no
    # wall-clock stamp, and expires even in lock-step, with the reason on record.
    other = FrankaCommands(6, 0.02, lockstep=True)
    other.status_sent(now, 41_000, 42_000)
    other.handler(_franka_command(np.zeros(6), 5_000))
    assert other.take(print) and other.expired == 1
    assert 42_000 - other.latest.utime > 1e15  # decades old: never followed
    assert other.expired_why().endswith("its utime is a stamp from another clock"), other.expired_why()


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


@pytest.mark.parametrize("command", ["robot", "control"])
@pytest.mark.parametrize("url, message", [
    ("udpm://bogus", "Expected 4 octets in 'bogus'"),
    ("udpm://10.0.0.1:2000?ttl=0", "10.0.0.1 is not a multicast group (224.0.0.0/4)"),
    ("udpm://239.241.129.92?ttl=0", "no port (udpm://239.241.129.92:PORT)"),
    ("tcp://localhost:7000", "not an LCM URL (udpm://GROUP:PORT?ttl=N, or memq://)"),
])
def test_a_bad_lcm_url_is_refused_in_one_line_before_anything_starts(tmp_path, command, url, message):
    done = subprocess.run(_rmfc(command, "paper", "--lcm", url, "--out", "out"), cwd=tmp_path,
                          capture_output=True, text=True, timeout=60)
    assert (done.returncode, done.stdout) == (2, "")
    assert done.stderr.strip() == f"rmfc: error: --lcm {url}: {message}"
    assert not (tmp_path / "out").exists()


def test_a_robot_that_gets_no_command_leaves_no_folder(tmp_path):
    done = subprocess.run(_rmfc("robot", "paper", "--lcm", _url(7), "--out", "out", "--wait", "0.5"),
                          cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert done.returncode == 1 and "no command on RMFC_COMMAND within 0.5 s" in done.stderr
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


def _run_pair(tmp_path, index, text=SHORT, robot_args=("--lockstep",), control_args=()):
    (tmp_path / "short8.yaml").write_text(text)
    run = run_pair(Path("short8.yaml"), _url(index), tmp_path, robot_args=robot_args, control_args=control_args)
    return run


def _from_the_hold(scenario, actuation_ticks=0):
    """The one-process run of ``scenario`` with F_aw(0) what a robot holding the arm at
    rest applies, as over LCM (``StartBumpless``), the torques reaching the plant
    ``actuation_ticks`` late: metrics.json's record, up to the sample at the end itself,
    as the robot logs it."""
    scenario = scenario.with_(**{"delays.actuation_ticks": actuation_ticks})
    diagram = MakeRmfcDiagram(scenario)
    simulator = Simulator(diagram)
    context = simulator.get_mutable_context()
    model = MakeControllerModel(scenario)
    assert StartBumpless(model.arm, diagram, context, model.q0, model.arm.holding_torque(model.q0))
    path = MakePaulPath(scenario)
    simulator.AdvanceTo(path.duration + scenario.trajectory.settle_time + scenario.sensor.period / 2)
    return metrics(run_result(scenario, diagram, context, time.perf_counter(), path.duration))


@pytest.mark.slow
@pytest.mark.parametrize("estimator, timing, index", [
    ("ForceConvergent", "driver", 2), ("DelayTolerant", "driver", 3), ("ForceConvergent", "same-tick", 10),
])
def test_robot_and_controller_in_lockstep_track_as_one_process_from_the_hold(tmp_path, estimator, timing, index):
    text = SHORT + f"controller: !Rmfc\n  estimator: !{estimator} {{}}\n"
    pair = _run_pair(tmp_path, index, text, robot_args=("--lockstep", "--timing", timing))
    lcm, record = pair.robot["lcm"], pair.robot["runs"][0]
    assert pair.codes == (0, 0), (pair.robot["outcome"], pair.robot_stderr)
    assert pair.robot["outcome"] == pair.control["outcome"] == "completed"
    ticks = lcm["ticks_after_start"]
    assert lcm["timing"] == timing
    assert ticks == 2300  # 2 s of motion (0.2 + 3 x 0.6 s) and 0.3 s of settle, at 1 kHz
    assert lcm["commands_answering_ticks_after_start"] + lcm["commands_lost"] == ticks
    # Lock-step: every status from the controller's first on is answered, however loaded
    # the machine (a status or a command that LCM loses is sent again).
    assert lcm["commands_lost"] == 0, lcm
    assert lcm["status_sent"] == lcm["wrench_sent"] >= lcm["ticks"] and lcm["status_dropped"] == 0
    assert "compute p50" in pair.control_stdout
    # rmfc control's default, the fused tick (the delay-tolerant estimator's too)
    assert pair.control["controller_tick"] == "fused"
    # The driver follows a command from the tick after its status, at best: as one process
    # whose torques reach the plant a tick late. The same-tick timing is one process as it is.
    in_process = _from_the_hold(load_scenario(tmp_path / "short8.yaml"), actuation_ticks=int(timing == "driver"))
    np.testing.assert_allclose(record["peak_error_mm"]["norm"], in_process["peak_error_mm"]["norm"], rtol=1e-9)
    np.testing.assert_allclose(record["final_error_mm"], in_process["final_error_mm"], rtol=1e-9)
    assert record["sim_s"] == pytest.approx(2.3, abs=2e-3) and not record["diverged"]


@pytest.mark.slow
def test_over_drakes_franka_protocol_the_pair_tracks_as_over_this_projects(tmp_path):
    franka = ("--protocol", "franka")
    pair = _run_pair(tmp_path, 9, robot_args=("--lockstep", *franka), control_args=franka)
    assert pair.codes == (0, 0), (pair.robot["outcome"], pair.robot_stderr)
    lcm, record = pair.robot["lcm"], pair.robot["runs"][0]
    assert lcm["protocol"] == pair.control["protocol"] == "franka"
    assert (lcm["channels"]["status"], lcm["channels"]["command"]) == ("PANDA_STATUS", "PANDA_COMMAND")
    assert lcm["commands_lost"] == 0 and lcm["ticks_after_start"] == 2300, lcm
    # The controller leaves its model's gravity out and the robot adds its own: with the
    # load known, the arm moves as in one process whose torques reach the plant a tick
    # late, but for the gravity, which FCI adds at the tick it applies the torque, a tick
    # fresher than the controller's model had it (0.2 % apart at the peak here).
    in_process = _from_the_hold(load_scenario(tmp_path / "short8.yaml"), actuation_ticks=1)
    np.testing.assert_allclose(record["peak_error_mm"]["norm"], in_process["peak_error_mm"]["norm"], rtol=5e-3)
    np.testing.assert_allclose(record["final_error_mm"], in_process["final_error_mm"], rtol=5e-3)


@pytest.mark.slow
def test_lost_commands_make_the_robot_hold_then_stop_where_it_was(tmp_path):
    (tmp_path / "faults.yaml").write_text("command:\n  loss: 1.0\n  from_message: 100\n")
    pair = _run_pair(tmp_path, 4, control_args=("--faults", "faults.yaml"))
    lcm = pair.robot["lcm"]
    assert pair.codes == (EXIT_STOPPED, EXIT_STOPPED), pair.robot_stderr
    assert lcm["timeout_events"] == 1 and lcm["holding_at_end"], lcm
    assert pair.control["outcome"].startswith("stopped: the robot reported a reflex")
    assert lcm["commands_received"] == 100
    holds = [line for line in pair.robot_stderr.splitlines() if "holding" in line]
    assert len(holds) == 1 and "no command newer than 20 ms" in holds[0]
    # The 100th command answers the status of path time 0.099 s. The driver's ticks fall
    # an eighth of a millisecond after each sample: it is fresh (20 ms old at most) up to
    # the tick of 0.118 s and stale from 0.119 s on, a hold; 50 ms (reflexes.hold_time)
    # after its last fresh tick, at 0.169 s, a stop where the hold was.
    outcome = pair.robot["outcome"]
    assert outcome.startswith("stopped: command_silence at t = 0.169 s"), outcome
    assert f"; {pair.control['outcome']}" in pair.control_stdout  # each summary line says it
    assert lcm["drift_after_mm"] < 25.0
    record = pair.robot["runs"][0]
    assert record["sim_s"] == pytest.approx(0.169, abs=1e-9) and not record["diverged"]


@pytest.mark.slow
def test_a_run_that_ends_holding_says_so_and_exits_5(tmp_path):
    (tmp_path / "faults.yaml").write_text("command:\n  loss: 1.0\n  from_message: 100\n")
    # a hold never becomes a stop, however long, nor does the controller stop, however far
    # the path moves on from the hold
    text = SHORT + "reflexes:\n  hold_time: 10.0\nguard:\n  max_path_error: 1.0\n"
    pair = _run_pair(tmp_path, 8, text, control_args=("--faults", "faults.yaml"))
    assert pair.codes == (EXIT_HELD, EXIT_HELD), pair.robot_stderr
    # fresh (20 ms old at most) up to the tick of 0.118 s, held from 0.119 s on
    assert pair.robot["outcome"] == "held: no command newer than 20 ms since t = 0.119 s"
    # the first status to report the hold is the next sample
    assert pair.control["outcome"] == "held: the robot reported holding since t = 0.120 s"
    assert pair.robot["runs"][0]["sim_s"] == pytest.approx(0.119, abs=1e-9)
    assert pair.robot["lcm"]["drift_after_mm"] < 25.0


def _wait_until_started(control, timeout=60.0) -> None:
    """Reads the controller's stdout until it says it started; fails with its stderr if
    it ends first or says nothing of the kind within ``timeout`` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        ready, _, _ = select.select([control.stdout], [], [], max(0.0, deadline - time.monotonic()))
        if not ready:
            break
        line = control.stdout.readline()
        if not line:  # it ended before it started
            pytest.fail(f"rmfc control ended with {control.wait()} before it started: {control.stderr.read()}")
        if "started" in line:
            return
    control.kill()
    pytest.fail(f"rmfc control did not start within {timeout:g} s: {control.stderr.read()}")


@pytest.mark.slow
def test_a_killed_controller_leaves_the_arm_stopped_within_25_mm(tmp_path):
    (tmp_path / "short8.yaml").write_text(SHORT)
    url = _url(5)
    robot = start_rmfc(["robot", "short8.yaml", "--lcm", url, "--out", "robot", "--wait", "30", "--lockstep"],
                       tmp_path)
    time.sleep(ROBOT_FIRST)
    control = start_rmfc(["control", "short8.yaml", "--lcm", url, "--startup-timeout", "20"], tmp_path)
    _wait_until_started(control)
    time.sleep(0.5)
    control.kill()
    assert robot.wait(timeout=60) == EXIT_STOPPED
    run = json.loads((tmp_path / "robot" / "metrics.json").read_text())
    # silence stops it 50 ms after the last fresh command (the path is the controller's to watch)
    assert run["outcome"].startswith("stopped: command_silence"), run["outcome"]
    assert run["lcm"]["drift_after_mm"] < 25.0 and not run["runs"][0]["diverged"]


@pytest.mark.slow
def test_a_diverging_force_loop_is_stopped_by_the_robots_reflexes_within_25_mm(tmp_path):
    # The paper's compare-add diverges with 2 ticks of delay (docs/algorithm.md, section
    # 20): here the robot's own station adds 2 ticks to the driver's, so lock-step keeps
    # them exact. The force loop rings within a millimetre of the path; a Panda's own
    # reflexes (the wrench, the torque rate) stop it.
    text = SHORT + "delays:\n  actuation_ticks: 2\n"
    pair = _run_pair(tmp_path, 6, text)
    assert pair.codes == (EXIT_STOPPED, EXIT_STOPPED)
    outcome = pair.robot["outcome"]
    assert outcome.startswith(("stopped: wrench", "stopped: torque_rate")), outcome
    assert pair.control["outcome"].startswith("stopped: the robot reported a reflex")
    record = pair.robot["runs"][0]
    assert record["peak_error_mm"]["norm"] < 25.0 and pair.robot["lcm"]["drift_after_mm"] < 25.0
    assert not record["diverged"]


#: The brake's travel in ``test_a_controller_that_loses_its_path_brakes_and_stops_itself``
#: (mm, lock-step: the same on any machine), committed from its first run.
BRAKE_TRAVEL_MM = 45.3


@pytest.mark.slow
def test_a_controller_that_loses_its_path_brakes_and_stops_itself(tmp_path):
    # A servo far too soft for the path (wn 1 rad/s) lags it by 10 mm within 1.12 s. The
    # controller then sends no more of the path's commands: it brakes the arm (M(q) times
    # -20 v, rate-limited from its last torques) until every joint is below 0.01 rad/s,
    # and goes quiet; the robot holds there, and stops on the silence.
    text = SHORT + "controller: !Rmfc\n  wn: 1.0\nguard:\n  max_path_error: 0.01\n"
    pair = _run_pair(tmp_path, 7, text)
    assert pair.codes == (EXIT_STOPPED, EXIT_STOPPED), pair.control["outcome"]
    outcome = pair.control["outcome"]
    assert outcome.startswith("stopped: path_error at t = 1.120 s (0.01 > 0.01 m); braked to rest in "), outcome
    assert f"; {outcome}" in pair.control_stdout  # the summary line says it; never "completed"
    travel = float(outcome.split(", ")[-1].split(" mm")[0])
    # The brake takes about v/20 s-worth of the control point's speed v (0.9 m/s here)
    np.testing.assert_allclose(travel, BRAKE_TRAVEL_MM, rtol=0.1)
    assert pair.robot["outcome"].startswith("stopped: command_silence"), pair.robot["outcome"]
    assert pair.robot["lcm"]["drift_after_mm"] < 1.0  # and then held where the brake left it


@pytest.mark.slow
def test_an_arm_that_starts_past_the_guard_is_never_commanded_to_move(tmp_path):
    # Every joint within 0.5 rad of a limit counts as past it: the first status breaches,
    # before any command; the arm at rest, the brake ends at once, having sent nothing. The
    # robot holds its start until its wait for a first command runs out.
    (tmp_path / "short8.yaml").write_text(SHORT + "guard:\n  joint_limit_margin: 0.5\n")
    url = _url(11)
    robot = start_rmfc(["robot", "short8.yaml", "--lcm", url, "--out", "robot", "--wait", "3", "--lockstep"],
                       tmp_path)
    time.sleep(ROBOT_FIRST)
    control = subprocess.run(_rmfc("control", "short8.yaml", "--lcm", url, "--startup-timeout", "20"),
                             cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert control.returncode == EXIT_STOPPED, control.stderr
    summary = control.stdout.strip().splitlines()[-1]
    assert "; stopped: joint_limit of joint" in summary and " at t = 0.000 s (q = " in summary, summary
    assert summary.endswith("; braked to rest in 0.000 s, 0.0 mm from where it passed the bound"), summary
    assert "0 commands" in summary
    _, stderr = robot.communicate(timeout=60)
    assert robot.returncode == 1 and "no command on RMFC_COMMAND within 3 s" in stderr, stderr


@pytest.mark.slow
def test_ctrl_c_ends_both_with_their_records(tmp_path):
    (tmp_path / "short8.yaml").write_text(SHORT)
    url = _url(4)
    robot = start_rmfc(["robot", "short8.yaml", "--lcm", url, "--out", "robot", "--wait", "30", "--lockstep"],
                       tmp_path)  # lock-step: no reflex trips on a loaded machine before the Ctrl-C
    time.sleep(ROBOT_FIRST)
    control = start_rmfc(["control", "short8.yaml", "--lcm", url, "--out", "control", "--startup-timeout", "20"],
                         tmp_path)
    _wait_until_started(control)
    time.sleep(0.3)
    for process in (control, robot):
        process.send_signal(signal.SIGINT)
    assert control.wait(timeout=30) == 130 and robot.wait(timeout=30) == 130, robot.stderr.read()
    run = json.loads((tmp_path / "robot" / "metrics.json").read_text())
    assert run["interrupted"] and 0 < run["runs"][0]["sim_s"] < 2.3
    assert json.loads((tmp_path / "control" / "control.json").read_text())["interrupted"]
