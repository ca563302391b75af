"""Both ends of the link built from Drake's own Panda LCM systems, none of rmfc's: a
client that holds a pose against ``rmfc robot``, and a robot with the timing of Drake's
Franka driver for ``rmfc control``.

The client is pydrake's C++ ``PandaStatusReceiver`` and ``PandaCommandSender`` around
a joint PD (Drake's ``PidController``, no integral), the messages through Drake's
``LcmSubscriberSystem`` and ``LcmPublisherSystem`` with their C++ serializers. It
answers each status with a command stamped with the status's ``utime``, as a client of
the real driver must for the driver's ``|now - utime|`` expiry.

The robot is the station's plant and wrist sensor (``MakeArmStation``) behind
``PandaCommandReceiver`` (torques without gravity, to which FCI's gravity is added) and
``PandaStatusSender``, the same C++ serializers, and the driver's loop: each tick it
publishes the status, polls LCM once and follows the newest command, which answers the
previous tick's status at best. It runs in lock-step: each tick also waits for the
command that answers its status, which the next tick's poll then takes, so that the run
is the same on any machine. ``PandaStatusSender`` stamps ``utime`` with its context's
time and leaves ``robot_utime`` 0; the driver fills it with FCI's clock, so the robot
writes the sample's instant there.

``python benchmarks/drake_panda.py`` runs ``rmfc control panda --protocol franka``
against that robot and prints the peak error against the one-process run's.
"""

from __future__ import annotations

import argparse
import dataclasses
import struct
import subprocess
import sys
import time

import numpy as np
from drake import lcmt_force_torque, lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm
from pydrake.manipulation import (
    PandaCommandReceiver, PandaCommandSender, PandaControlMode, PandaStatusReceiver, PandaStatusSender,
)
from pydrake.systems.analysis import Simulator
from pydrake.systems.controllers import PidController
from pydrake.systems.framework import DiagramBuilder, TriggerType
from pydrake.systems.lcm import LcmPublisherSystem, LcmSubscriberSystem
from pydrake.systems.primitives import Adder, ConstantVectorSource, Demultiplexer, LogVectorOutput, Multiplexer

from rmfc.app.simulate import metrics, simulate
from rmfc.diagrams.lcm_wire import TickOffsets
from rmfc.diagrams.station import MakeArmStation
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.scenario import Scenario, load_scenario
from rmfc.schema import read_yaml
from rmfc.systems.lcm.force_torque_sender import ForceTorqueSender
from rmfc.systems.lcm.joint_gravity import JointGravity

STATUS, COMMAND, WRENCH = "PANDA_STATUS", "PANDA_COMMAND", "RMFC_WRENCH"
#: s: how long either end waits for the other before it takes it for gone.
PATIENCE = 2.0
#: s between sending the status again while lock-step waits (a message can be lost).
RESEND = 0.02
#: s each tick waits before the first command: the controller starts on a status whose
#: stamp advances, as on the real driver, whose ticks never wait.
START_WAIT = 0.1
#: Drake's Franka driver's joint PD gains (N m/rad, N m s/rad), for the Panda.
PANDA_KP = (875.0, 1050.0, 1050.0, 875.0, 175.0, 350.0, 87.5)
PANDA_KD = (37.5, 50.0, 37.5, 25.0, 5.0, 3.75, 2.5)


def _publisher(channel: str, lcm_type, lcm):
    return LcmPublisherSystem.Make(channel, lcm_type, lcm, publish_period=0.0,
                                   publish_triggers={TriggerType.kForced}, use_cpp_serializer=True)


class _Raw:
    """The messages of a channel as they arrive, kept encoded."""

    def __init__(self, lcm, channel: str, lcm_type):
        self.messages, self._type = [], lcm_type
        lcm.Subscribe(channel, self.messages.append)

    def newest(self):
        return self._type.decode(self.messages[-1]) if self.messages else None


def run_pd_client(url: str, num_joints: int = 7, kp=PANDA_KP, kd=PANDA_KD, startup: float = 30.0) -> dict:
    """Holds the first status's pose until the robot goes quiet; returns what it saw."""
    lcm = DrakeLcm(url)
    builder = DiagramBuilder()
    subscriber = builder.AddSystem(LcmSubscriberSystem.Make(STATUS, lcmt_panda_status, lcm, use_cpp_serializer=True))
    receiver = builder.AddSystem(PandaStatusReceiver(num_joints))
    state = builder.AddSystem(Multiplexer([num_joints, num_joints]))
    desired = builder.AddSystem(ConstantVectorSource(np.zeros(2 * num_joints)))
    pd = builder.AddSystem(PidController(np.asarray(kp), np.zeros(num_joints), np.asarray(kd)))
    sender = builder.AddSystem(PandaCommandSender(num_joints, PandaControlMode.kTorque))
    publisher = builder.AddSystem(_publisher(COMMAND, lcmt_panda_command, lcm))
    builder.Connect(subscriber.get_output_port(), receiver.get_input_port())
    builder.Connect(receiver.get_position_measured_output_port(), state.get_input_port(0))
    builder.Connect(receiver.get_velocity_measured_output_port(), state.get_input_port(1))
    builder.Connect(state.get_output_port(), pd.get_input_port_estimated_state())
    builder.Connect(desired.get_output_port(), pd.get_input_port_desired_state())
    builder.Connect(pd.get_output_port_control(), sender.get_torque_input_port())
    builder.Connect(sender.get_output_port(), publisher.get_input_port())
    client = builder.Build()
    statuses = _Raw(lcm, STATUS, lcmt_panda_status)
    deadline = time.monotonic() + startup
    while not statuses.messages:
        if time.monotonic() > deadline:
            raise TimeoutError(f"no status on {STATUS} within {startup:g} s")
        lcm.HandleSubscriptions(10)
    first = statuses.newest()
    simulator = Simulator(client)
    context = simulator.get_mutable_context()
    context.SetTime(first.utime * 1e-6)  # the driver's wall clock: PandaCommandSender stamps with it
    desired.get_mutable_source_value(desired.GetMyMutableContextFromRoot(context)).set_value(
        np.concatenate([first.joint_position, np.zeros(num_joints)]))
    simulator.Initialize()
    answered, last, heard = 0, None, time.monotonic()
    while time.monotonic() - heard < PATIENCE:
        count = len(statuses.messages)
        lcm.HandleSubscriptions(10)
        if len(statuses.messages) == count:
            continue
        heard, status = time.monotonic(), statuses.newest()
        if status.utime != last:  # a new status; the same one again means its answer was lost
            simulator.AdvanceTo(status.utime * 1e-6)
            last, answered = status.utime, answered + 1
        client.ForcedPublish(context)
    return {"q_hold": list(first.joint_position), "answered": answered, "q_last": list(statuses.newest().joint_position)}


@dataclasses.dataclass
class RobotRun:
    """What the driver-timed robot measured, in path time from s0."""

    t: np.ndarray  # (k,) s
    p_error: np.ndarray  # (k,) m, |p_WC - p_WC(path)|
    commands: int  # answers taken
    ended: str  # completed | no answer: <when>


def _robot_diagram(scenario: Scenario, lcm):
    """The station behind Drake's PandaCommandReceiver and PandaStatusSender."""
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeArmStation(scenario))
    plant = station.GetSubsystemByName("plant")
    n = plant.num_velocities()
    subscriber = builder.AddSystem(LcmSubscriberSystem.Make(COMMAND, lcmt_panda_command, lcm, use_cpp_serializer=True))
    receiver = builder.AddSystem(PandaCommandReceiver(n, PandaControlMode.kTorque))
    split = builder.AddSystem(Demultiplexer([n, n]))
    gravity = builder.AddSystem(JointGravity(plant))  # FCI adds it to the torques it is sent
    torque = builder.AddSystem(Adder(2, n))
    status = builder.AddNamedSystem("status", PandaStatusSender(n))
    zeros = builder.AddSystem(ConstantVectorSource(np.zeros(n)))
    wrench = builder.AddNamedSystem("wrench", ForceTorqueSender(scenario.sensor.period))
    builder.Connect(subscriber.get_output_port(), receiver.get_message_input_port())
    builder.Connect(station.GetOutputPort("estimated_state"), split.get_input_port())
    builder.Connect(station.GetOutputPort("estimated_state"), gravity.get_input_port())
    builder.Connect(split.get_output_port(0), receiver.get_position_measured_input_port())
    builder.Connect(receiver.get_commanded_torque_output_port(), torque.get_input_port(0))
    builder.Connect(gravity.get_output_port(), torque.get_input_port(1))
    builder.Connect(torque.get_output_port(), station.GetInputPort("actuation"))
    for name, source in (("position_measured", split.get_output_port(0)), ("position_commanded", split.get_output_port(0)),
                         ("velocity_measured", split.get_output_port(1)), ("velocity_commanded", zeros.get_output_port()),
                         ("acceleration_commanded", zeros.get_output_port()), ("torque_external", zeros.get_output_port()),
                         ("torque_commanded", receiver.get_commanded_torque_output_port()),  # FCI's tau_J_d
                         ("torque_measured", torque.get_output_port())):
        builder.Connect(source, status.GetInputPort(name))
    memq = DrakeLcm("memq://")  # the C++ serializer's bytes, caught to fill robot_utime
    publisher = builder.AddSystem(_publisher(STATUS, lcmt_panda_status, memq))
    builder.Connect(status.get_output_port(), publisher.get_input_port())
    builder.Connect(station.GetOutputPort("wrist_wrench"), wrench.GetInputPort("wrist_wrench"))
    LogVectorOutput(station.GetOutputPort("state"), builder, scenario.sensor.period).set_name("state_log")
    return builder.Build(), memq, plant, publisher


def _with_robot_utime(data: bytes, robot_us: int) -> bytes:
    """An encoded lcmt_panda_status with ``robot_utime`` set: the int64 before the last
    field, the int8 ``control_mode``."""
    stamped = bytearray(data)
    struct.pack_into(">q", stamped, len(stamped) - 9, robot_us)
    return bytes(stamped)


def run_driver_timed_robot(scenario: Scenario, url: str, startup: float = 30.0) -> RobotRun:
    """Runs the robot in lock-step until the path and the settle have run from the first
    command's status (s0), or the controller stops answering."""
    driver, bus = DrakeLcm(url), DrakeLcm(url)  # the driver's poll, and lock-step's watch
    robot, memq, plant, publisher = _robot_diagram(scenario, driver)
    caught = _Raw(memq, STATUS, lcmt_panda_status)
    answers = _Raw(bus, COMMAND, lcmt_panda_command)
    simulator = Simulator(robot)
    context = simulator.get_mutable_context()
    simulator.Initialize()
    dS_us = round(scenario.sensor.period * 1e6)
    read = TickOffsets(scenario)[0]
    duration_us = round((MakePaulPath(scenario).duration + scenario.trajectory.settle_time) * 1e6)
    robot_us, s0_us, k, ended = {}, None, 0, "completed"
    start = time.monotonic()
    while True:
        k += 1
        simulator.AdvanceTo(k * dS_us * 1e-6 + read)
        publisher.ForcedPublish(publisher.GetMyContextFromRoot(context))
        memq.HandleSubscriptions(0)
        status = _with_robot_utime(caught.messages[-1], k * dS_us)
        utime = lcmt_panda_status.decode(status).utime  # the context's time, as PandaStatusSender has it
        robot_us[utime] = k * dS_us
        wrench = robot.GetSubsystemByName("wrench").get_output_port().Eval(
            robot.GetSubsystemByName("wrench").GetMyContextFromRoot(context))
        bus.Publish(STATUS, status)
        bus.Publish(WRENCH, wrench)
        while driver.HandleSubscriptions(0) > 0:  # the driver polls once, all that is queued (one a call):
            pass  # the subscriber keeps the newest command, which acts from the next step on
        if s0_us is not None and k * dS_us >= s0_us + duration_us:
            break  # the end: the controller answers no status past it
        if not _answered(bus, answers, utime, (status, wrench), PATIENCE if s0_us is not None else START_WAIT):
            if s0_us is not None:
                ended = f"no answer at t = {(k * dS_us - s0_us) * 1e-6:.3f} s"
                break
            if time.monotonic() - start > startup:
                raise TimeoutError(f"no command on {COMMAND} within {startup:g} s")
            continue
        if s0_us is None:  # the path starts at the status the first command answers
            s0_us = robot_us[answers.newest().utime]
    return _errors(scenario, robot, context, plant, s0_us or 0, len(answers.messages), ended)


def _answered(bus, answers: _Raw, utime: int, messages, patience: float) -> bool:
    """Lock-step: waits up to ``patience`` s for the command that answers the status of
    ``utime``, sending the status and wrench again every RESEND s meanwhile."""
    waited = sent = time.monotonic()
    while not answers.messages or answers.newest().utime < utime:
        bus.HandleSubscriptions(1)
        now = time.monotonic()
        if now - waited > patience:
            return False
        if now - sent > RESEND:
            for channel, data in zip((STATUS, WRENCH), messages):
                bus.Publish(channel, data)
            sent = now
    return True


def _errors(scenario: Scenario, robot, context, plant, s0_us: int, commands: int, ended: str) -> RobotRun:
    log = robot.GetSubsystemByName("state_log").FindLog(context)
    t = log.sample_times() - s0_us * 1e-6
    after = t >= -1e-9
    plant_context = plant.CreateDefaultContext()
    frame = plant.GetFrameByName("control_point")
    p = []
    for x in log.data()[: plant.num_positions(), after].T:
        plant.SetPositions(plant_context, x)
        p.append(frame.CalcPoseInWorld(plant_context).translation())
    path = MakePaulPath(scenario).sample(t[after]).p
    return RobotRun(t[after], np.linalg.norm(np.asarray(p) - path, axis=1), commands, ended)


def _main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", nargs="?", default="panda")
    parser.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="passed to rmfc control too")
    parser.add_argument("--lcm", default="udpm://239.241.129.92:20187?ttl=0")
    args = parser.parse_args()
    sets = [a for kv in args.set for a in ("--set", kv)]
    control = subprocess.Popen([sys.executable, "-m", "rmfc.app.cli", "control", args.scenario, "--protocol", "franka",
                                "--lcm", args.lcm, "--startup-timeout", "30", *sets], stdout=subprocess.PIPE, text=True)
    scenario = load_scenario(args.scenario).with_(**{k: read_yaml(v) for k, _, v in (kv.partition("=") for kv in args.set)})
    run = run_driver_timed_robot(scenario, args.lcm)
    out, _ = control.communicate(timeout=60)
    one = metrics(simulate(scenario))["peak_error_mm"]["norm"]
    print(out.strip().splitlines()[-1] if out.strip() else "rmfc control printed nothing")
    print(f"drake_panda: rmfc control exited {control.returncode}; robot: {run.ended}; peak "
          f"{np.max(run.p_error) * 1e3:.3f} mm against {one:.3f} mm in one process ({len(run.t)} samples)")


if __name__ == "__main__":
    _main()
