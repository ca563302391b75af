"""``rmfc control``'s direct loop (``app/control_loop.py``): the fused tick's steps at the
Simulator's instants, its commands equal to the Simulator's sample by sample; and the
Simulator, said so, where the direct loop has no schedule for a block."""

import os
import subprocess
import sys

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm

from rmfc.app.control_loop import DirectLoop, MakeControlLoop, SimulatorLoop, direct_refusal
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.lcm_wire import Channels
from rmfc.diagrams.over_lcm import MakeLcmController
from rmfc.scenario import load_scenario

pytestmark = pytest.mark.serial  # wall-clock timed LCM processes, multicast ports: run alone

S0_US, DS_US = 1_000_000, 1000  # the robot's clock at the start (on a servo tick), its tick
WALL_US = 1_766_000_000_000_000  # a driver's wall clock, the franka status's utime
LOST = {37, 38, 201}  # ticks whose status never arrives: the next one advances over them
NO_WRENCH = {120, 121}  # ticks whose wrench never arrives: the previous one is held


def _status(arm, k: int, franka: bool) -> lcmt_panda_status:
    """Tick k's status: the arm swaying about its start, with the torques that hold it
    and a little more (over Drake's Franka protocol, FCI's: without gravity)."""
    q0, t = arm.q0, k * DS_US * 1e-6
    q = q0 + 0.02 * np.sin(2 * np.pi * 1.3 * t + np.arange(len(q0)))
    v = 0.02 * 2 * np.pi * 1.3 * np.cos(2 * np.pi * 1.3 * t + np.arange(len(q0)))
    tau = 0.5 * np.cos(7 * t + np.arange(len(q0))) + (0.0 if franka else arm.holding_torque(q))
    status = lcmt_panda_status()
    status.num_joints = len(q0)
    status.utime = WALL_US + 37 * k if franka else S0_US + k * DS_US
    status.robot_utime = S0_US + k * DS_US
    status.joint_position, status.joint_velocity = list(q), list(v)
    status.joint_torque = status.joint_torque_desired = list(tau)
    status.joint_position_desired, status.joint_velocity_desired = list(q), list(v)
    status.joint_acceleration_desired, status.joint_torque_external = [0.0] * len(q0), [0.0] * len(q0)
    return status


def _wrench(arm, k: int) -> bytes:
    """Tick k's wrist reading: the load's weight at the start pose and a sway."""
    F = arm.F0 + np.array([0.1, -0.2, 0.05, 1.5, -0.7, 2.0]) * np.sin(9 * k * DS_US * 1e-6 + np.arange(6))
    message = lcmt_force_torque()
    message.timestamp = S0_US + k * DS_US
    message.tx, message.ty, message.tz, message.fx, message.fy, message.fz = F
    return message.encode()


class _Arm:
    """The controller's model of the arm, with its start and the load's weight there."""

    def __init__(self, scenario):
        model = MakeControllerModel(scenario)
        self.model, self.q0 = model.arm, model.q0
        self.F0 = model.arm.gravity_wrench(model.arm.load, model.q0)

    def holding_torque(self, q):
        return self.model.holding_torque(q)


def _both_loops(scenario, protocol: str, ticks: int):
    """The commands of the Simulator loop and of the direct loop, fed the same statuses
    and wrenches over one in-memory bus, as ``rmfc control`` hands them over."""
    bus, channels, franka = DrakeLcm("memq://"), Channels(), protocol == "franka"
    arm = _Arm(scenario)
    simulator = SimulatorLoop(MakeLcmController(scenario, bus, channels, protocol), arm.model)
    direct = MakeControlLoop(MakeLcmController(scenario, bus, channels, protocol), scenario, arm.model, bus,
                             channels, franka)
    assert isinstance(direct, DirectLoop)
    commands = ([], [])
    for k in range(ticks):
        if k in LOST:
            continue
        status = _status(arm, k, franka)
        if k not in NO_WRENCH:
            bus.Publish(channels.wrench, _wrench(arm, k))
        bus.Publish(channels.status, status.encode())
        bus.HandleSubscriptions(0)
        stamp = status.robot_utime
        if k == 0:
            q, tau = np.asarray(status.joint_position), np.asarray(status.joint_torque_desired)
            whole = tau + arm.holding_torque(q) if franka else tau  # as rmfc control starts them
            for loop in (simulator, direct):
                loop.start(stamp, DS_US, q, whole)
        for loop, out in zip((simulator, direct), commands):
            out.append(lcmt_panda_command.decode(loop.command(stamp, status)))
    return commands


@pytest.mark.parametrize("protocol", ["rmfc", "franka"])
@pytest.mark.parametrize("name, overrides", [
    ("paper", {"payload.mass": 0.0}),
    ("paper", {"payload.mass": 8.0}),
    ("link_8kg", {}),  # the compare-add against the wrench in flight, with the aligner
    ("panda", {}),  # the same, with the null-space term, on 7 joints
    ("paper_8kg", {"controller.servo": "!Pid {}"}),  # a servo with an integral
    ("paper_8kg", {"controller.estimator": "!LoadMatched {}"}),  # held samples skipped
])
def test_the_direct_loop_commands_what_the_simulator_does(name, overrides, protocol):
    """The torques the arm is sent, over 0.5 s of statuses (the arm sways on its own, so
    the force loop winds up: every step's arithmetic is in the torques)."""
    scenario = load_scenario(name).with_(**overrides, controller_tick="fused")
    by_simulator, direct = _both_loops(scenario, protocol, 500)
    assert [c.utime for c in direct] == [c.utime for c in by_simulator]
    tau_simulator = np.array([c.joint_torque for c in by_simulator])
    tau_direct = np.array([c.joint_torque for c in direct])
    assert np.ptp(tau_direct, axis=0).min() > 0.1  # the torques move: the force loop works
    np.testing.assert_allclose(tau_direct, tau_simulator, rtol=1e-12, atol=1e-12)
    assert {c.control_mode_expected for c in direct} == {c.control_mode_expected for c in by_simulator}


@pytest.mark.parametrize("overrides, why", [
    ({"controller_tick": "stages"}, "the stage Diagram"),
    ({"controller.tare": "!AtRest {}", "controller_tick": "fused"}, "the fused tick with tare"),
])
def test_a_controller_the_direct_loop_cannot_schedule_runs_under_the_simulator(overrides, why):
    scenario = load_scenario("paper").with_(**overrides)
    diagram = MakeLcmController(scenario, DrakeLcm("memq://"))
    assert direct_refusal(diagram) == why


def test_rmfc_control_says_when_the_simulator_runs_its_tick(tmp_path):
    url = f"udpm://239.241.129.93:{25700 + os.getpid() % 900}?ttl=0"  # no robot on it
    done = subprocess.run(
        [sys.executable, "-m", "rmfc.app.cli", "control", "paper", "--lcm", url, "--startup-timeout", "0.3",
         "--set", "controller.tare=!AtRest {}"],
        cwd=tmp_path, capture_output=True, text=True, timeout=60,
    )
    assert done.returncode == 1 and "no status on RMFC_STATUS" in done.stderr, done.stderr
    assert done.stdout.splitlines()[0] == (
        "rmfc: control: the direct loop does not run the fused tick with tare: the Simulator runs it"), done.stdout
