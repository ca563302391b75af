"""``rmfc robot``'s direct loop (``app/robot_loop.py``): the station under a Simulator and
the driver's tick called directly, its statuses and wrenches equal to the robot Diagram's
sample by sample, bit for bit, whichever timing the robot follows its commands with."""

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from rmfc.app.lcm_link import restamped, wall_utime
from rmfc.app.robot_loop import DRIVER_OUTPUTS, DirectRobot, PlantStation, SimulatedStation, SimulatorRobot
from rmfc.app.robot_protocol import protocol
from rmfc.diagrams.lcm_wire import COMMAND_TIMEOUT, TickOffsets
from rmfc.diagrams.signal_log import LoggedSignals
from rmfc.scenario import load_scenario
from rmfc.systems.lcm.command_watchdog import REFLEXES
from rmfc.systems.lcm.torque_command_sender import torque_command

CHANNEL = "COMMAND"
TICKS = 260
SILENT = set(range(60, 90))  # no answer for 30 ms, past the timeout: the driver holds, then follows again
LOST = {120}  # one answer lost: the driver follows the previous one a tick longer
JUMP = 200  # this answer jumps its torques: the torque-rate reflex stops the arm


def _answer(status: lcmt_panda_status, hold, k: int, wall_us: int, franka: bool) -> bytes:
    """The controller's command for tick k's status: the torques ``hold`` that held the
    start swaying, so the arm moves (over Drake's Franka protocol without gravity, which
    the driver adds)."""
    tau = hold + 0.2 * np.sin(0.05 * k + np.arange(status.num_joints))
    if k == JUMP:
        tau = tau + 50.0
    data = torque_command(status.utime, tau)
    return restamped(data, wall_us) if franka else data


def _both_robots(scenario, name: str, timing: str):
    """Each robot's (statuses, wrenches) of TICKS ticks, and the robots: both follow the
    same commands, which the controller answers over an in-memory bus as ``rmfc robot``
    takes them (its protocol's commands, in lock-step: the franka ages need no wall clock)."""
    franka = name == "franka"
    robots = [SimulatorRobot(scenario, COMMAND_TIMEOUT, name), DirectRobot(scenario, COMMAND_TIMEOUT, name)]
    link, bus = protocol(name), DrakeLcm("memq://")
    commands = link.commands(robots[0].n, COMMAND_TIMEOUT, True)
    bus.Subscribe(CHANNEL, commands.handler)
    dS, read = scenario.sensor.period, TickOffsets(scenario)[0]
    dS_us = round(dS * 1e6)
    sent = ([], [])
    wall_start_us = wall_utime()  # the franka statuses' stamps: a wall clock, a tick a ms

    def take():
        bus.HandleSubscriptions(0)
        if commands.take(print):
            for robot in robots:
                robot.follow(commands.latest_data)

    for k in range(1, TICKS + 1):
        for robot, out in zip(robots, sent):
            robot.advance_to(k * dS + read)
            out.append((robot.status(), robot.wrench()))
        wall_us = wall_start_us + 1000 * k
        statuses = [link.stamped(status, wall_us) for status, _ in (out[-1] for out in sent)]
        commands.status_sent(wall_us, k * dS_us, k * dS_us)
        if timing == "driver":  # the driver polls once, right after its status: the previous answer
            take()
        status = lcmt_panda_status.decode(statuses[0])
        hold = np.asarray(status.joint_torque_desired) if k == 1 else hold
        if k not in SILENT | LOST:
            bus.Publish(CHANNEL, _answer(status, hold, k, wall_us, franka))
        if timing == "same-tick":
            take()
    return sent, robots


def _numbers(messages) -> dict:
    status = [lcmt_panda_status.decode(s) for s, _ in messages]
    wrench = [lcmt_force_torque.decode(w) for _, w in messages]
    return {
        "utime": np.array([s.utime for s in status]),
        "q": np.array([s.joint_position for s in status]),
        "v": np.array([s.joint_velocity for s in status]),
        "tau": np.array([s.joint_torque for s in status]),
        "tau_desired": np.array([s.joint_torque_desired for s in status]),
        "robot_mode": np.array([s.robot_mode for s in status]),
        "success_rate": np.array([s.control_command_success_rate for s in status]),
        "wrench": np.array([[w.tx, w.ty, w.tz, w.fx, w.fy, w.fz] for w in wrench]),
        "wrench_time": np.array([w.timestamp for w in wrench]),
    }


@pytest.mark.parametrize("name", ["rmfc", "franka"])
@pytest.mark.parametrize("timing", ["driver", "same-tick"])
@pytest.mark.parametrize("scenario, overrides", [
    ("paper_8kg", {}),
    # the samples delayed a tick (the stamps and torques of their instants) and a faulty sensor
    ("panda", {"delays.state_ticks": 1, "delays.wrench_ticks": 1, "sensor.dropout_probability": 0.2,
               "sensor.noise_sigma": [0.01, 0.01, 0.01, 0.1, 0.1, 0.1]}),
])
def test_the_direct_robot_sends_what_the_robot_diagram_does(scenario, overrides, timing, name):
    """Statuses and wrenches, bit for bit, through a hold on a silence, a lost command and
    the torque-rate reflex's stop; the driver's counts and stop the same at the end."""
    (by_diagram, direct), robots = _both_robots(load_scenario(scenario).with_(**overrides), name, timing)
    assert [d == s for d, s in zip(direct, by_diagram)] == [True] * TICKS  # the encoded bytes
    numbers, reference = _numbers(direct), _numbers(by_diagram)
    for key, value in numbers.items():
        np.testing.assert_array_equal(value, reference[key], err_msg=key)
    modes = numbers["robot_mode"]
    assert {lcmt_panda_status.kMove, lcmt_panda_status.kIdle, lcmt_panda_status.kReflex} <= set(modes)
    assert np.ptp(numbers["q"], axis=0).max() > 1e-4  # the arm moved
    for output in DRIVER_OUTPUTS:
        np.testing.assert_array_equal(robots[1].output(output), robots[0].output(output), err_msg=output)
    assert REFLEXES[int(robots[1].output("stop")[0]) - 1] == "torque_rate"
    assert robots[1].output("timeouts")[0] == 1  # the silence, once


@pytest.mark.parametrize("scenario, overrides, station", [
    ("paper_8kg", {}, PlantStation),
    ("panda", {"delays.state_ticks": 1, "delays.wrench_ticks": 1, "sensor.dropout_probability": 0.2}, PlantStation),
    # what the plant alone does not take: the whole station Diagram
    ("paper_8kg", {"sensor.model": "paper"}, SimulatedStation),
    ("paper_8kg", {"delays.actuation_ticks": 1}, SimulatedStation),
])
def test_the_direct_robot_logs_what_the_robot_diagram_does(scenario, overrides, station):
    """The run's logs (``state_log``, ``signals_log``: what ``rmfc robot``'s result is
    read from), sample by sample, bit for bit, and the messages; with the plant alone
    under the Simulator where it can be, else the station."""
    (by_diagram, direct), (reference, robot) = _both_robots(load_scenario(scenario).with_(**overrides), "rmfc", "driver")
    assert type(robot.station) is station
    assert direct == by_diagram
    logs = [r.diagram.GetSubsystemByName("state_log").FindLog(r.context) for r in (reference, robot)]
    np.testing.assert_array_equal(logs[1].sample_times(), logs[0].sample_times())
    np.testing.assert_array_equal(logs[1].data(), logs[0].data())
    (times, signals), (direct_times, direct_signals) = (LoggedSignals(r.diagram, r.context) for r in (reference, robot))
    np.testing.assert_array_equal(direct_times, times)
    assert len(times) == TICKS + 1  # 0 to TICKS dS
    for name in ("actuation", "actuation_applied", "sensor_dropouts"):
        np.testing.assert_array_equal(direct_signals[name], signals[name], err_msg=name)
