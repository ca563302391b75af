"""``rmfc robot``: the station alone, in real time at the sensor rate, on LCM."""

from __future__ import annotations

import dataclasses
import gc
import sys
import time
from typing import Callable, Optional

from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.manipulation import PandaControlMode
from pydrake.systems.analysis import Simulator

from rmfc.scenario import Scenario
from rmfc.diagrams.over_lcm import Channels, MakeLcmRobot, TickOffsets
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.app.lcm_link import DEFAULT_URL, Link, LinkFaults, open_bus, percentiles_ms, request_realtime
from rmfc.app.simulate import RunResult, run_result

#: Sleep (s) between polls of the bus while a tick waits for its deadline.
POLL = 50e-6


class NoController(RuntimeError):
    """No command came within the robot's wait."""


@dataclasses.dataclass
class RobotOptions:
    url: str = DEFAULT_URL
    channels: Channels = dataclasses.field(default_factory=Channels)
    timeout: float = 5e-3  # s, oldest command the driver follows
    wait: float = 60.0  # s, for the first command
    faults: LinkFaults = dataclasses.field(default_factory=LinkFaults)


@dataclasses.dataclass
class RobotRun:
    """What ``run_robot`` returns: the run (None if no command came) and its lcm record."""

    result: Optional[RunResult]
    lcm: dict
    interrupted: bool


class _Commands:
    """The commands that arrive: the newest one, and each stamp's first arrival."""

    def __init__(self, n: int):
        self._n, self._raw = n, []
        self.latest, self.latest_data, self.arrivals, self.rejected, self.duplicates = None, None, {}, 0, 0

    def handler(self, data: bytes) -> None:  # called from LCM: never raises
        self._raw.append((time.perf_counter(), data))

    def take(self, say) -> bool:
        """Decodes what arrived; True if there is a newer command."""
        newer = False
        for arrival, data in self._raw:
            try:
                command = lcmt_panda_command.decode(data)
            except ValueError:
                command = None
            if command is None or command.num_joint_torque != self._n or (
                command.control_mode_expected != int(PandaControlMode.kTorque)
            ):
                if not self.rejected:
                    say(f"rmfc: robot: refused a command that is not {self._n} torques (counted)")
                self.rejected += 1
                continue
            if command.utime in self.arrivals:
                self.duplicates += 1
                continue
            self.arrivals[command.utime] = arrival
            if self.latest is None or command.utime > self.latest.utime:
                self.latest, self.latest_data, newer = command, data, True
        self._raw.clear()
        return newer


def run_robot(scenario: Scenario, options: RobotOptions, say: Callable = None) -> RobotRun:
    """Runs the station in real time, a tick every dS: advance dS, publish the status
    and wrench, take the commands until the next deadline. Ends after the path and the
    settle, counted from the first command's stamp s0; or on Ctrl-C, with what ran.
    """
    say = say or (lambda line: print(line, file=sys.stderr, flush=True))
    wall_start = time.perf_counter()
    scheduler = request_realtime()  # first: LCM's receive thread inherits it
    bus = open_bus(options.url)
    robot = MakeLcmRobot(scenario, options.timeout)
    n = robot.GetSubsystemByName("station").GetOutputPort("actuation_applied").size()
    faults, channels = options.faults, options.channels
    status_link = Link(bus, channels.status, faults.status, faults.seed, 0)
    wrench_link = Link(bus, channels.wrench, faults.wrench, faults.seed, 1)
    commands = _Commands(n)
    bus.Subscribe(channels.command, commands.handler)
    simulator = Simulator(robot)
    context = simulator.get_mutable_context()
    command_input = robot.GetInputPort("lcmt_panda_command")
    command_input.FixValue(context, AbstractValue.Make(lcmt_panda_command().encode()))
    ports = {name: robot.GetOutputPort(name) for name in ("lcmt_panda_status", "lcmt_force_torque", "timeouts", "clamped_ticks")}
    simulator.Initialize()
    gc.disable()  # a collection can take milliseconds: none in the loop

    dS = scenario.sensor.period
    dS_us = round(dS * 1e6)
    read = TickOffsets(scenario)[0]
    duration_us = round((MakePaulPath(scenario).duration + scenario.trajectory.settle_time) * 1e6)
    sent_at, slot_ends, missed, timeouts, s0_us = {}, {}, [], 0, None
    interrupted = False
    slot_end = time.perf_counter() + dS
    k = 0
    try:
        while s0_us is None or k * dS_us < s0_us + duration_us:
            k += 1
            simulator.AdvanceTo(k * dS + read)
            now = time.perf_counter()
            wrench_link.send(ports["lcmt_force_torque"].Eval(context), now)
            status_link.send(ports["lcmt_panda_status"].Eval(context), now)
            sent_at[k * dS_us] = now
            count = int(ports["timeouts"].Eval(context)[0])
            if count > timeouts:
                timeouts = count
                say(f"rmfc: robot: t = {k * dS:.3f} s: no command newer than {options.timeout * 1e3:g} ms; "
                    f"holding (timeout {count})")
            slot_ends[k * dS_us] = slot_end
            if time.perf_counter() > slot_end:  # the work overran its slot: slip, never burst
                missed.append(k * dS_us)
                slot_end = time.perf_counter()
            while True:  # take the commands until the slot ends
                bus.HandleSubscriptions(0)
                now = time.perf_counter()
                status_link.flush(now)
                wrench_link.flush(now)
                if now >= slot_end:
                    break
                time.sleep(min(POLL, slot_end - now))
            slot_end += dS
            if commands.take(say):
                command_input.FixValue(context, AbstractValue.Make(commands.latest_data))
                if s0_us is None:
                    s0_us = commands.latest.utime
            if s0_us is None and time.perf_counter() - wall_start > options.wait:
                raise NoController(
                    f"no command on {channels.command} within {options.wait:g} s "
                    f"(is `rmfc control` running on {options.url}?)"
                )
        for link in (wrench_link, status_link):
            link.drain()
    except KeyboardInterrupt:
        interrupted = True
    finally:
        gc.enable()
    end_us = k * dS_us if interrupted or s0_us is None else s0_us + duration_us
    lcm = _lcm_record(options, status_link, wrench_link, commands, sent_at, slot_ends, missed, s0_us, end_us, dS_us)
    lcm["scheduler"] = scheduler
    lcm["holding_at_end"] = bool(robot.GetOutputPort("holding").Eval(context)[0])
    lcm["timeout_events"] = int(ports["timeouts"].Eval(context)[0])
    lcm["clamped_ticks"] = int(ports["clamped_ticks"].Eval(context)[0])
    if s0_us is None:
        return RobotRun(None, lcm, interrupted)
    s0 = s0_us * 1e-6
    result = run_result(scenario, robot, context, wall_start, MakePaulPath(scenario).duration, start_time=s0)
    return RobotRun(result, lcm, interrupted)


def _lcm_record(options, status_link, wrench_link, commands, sent_at, slot_ends, missed, s0_us, end_us, dS_us) -> dict:
    """The ``lcm`` section of the robot's metrics.json."""
    after = [] if s0_us is None else list(range(s0_us, end_us, dS_us))
    answered = [s for s in after if s in commands.arrivals]
    latency = [commands.arrivals[s] - sent_at[s] for s in answered if s in sent_at]
    return {
        "url": options.url,
        "channels": dataclasses.asdict(options.channels),
        "faults": dataclasses.asdict(options.faults),
        "timeout_ms": options.timeout * 1e3,
        "start_stamp_s": None if s0_us is None else s0_us * 1e-6,
        "ticks": len(sent_at),
        "ticks_after_start": len(after),
        "status_sent": status_link.sent,
        "status_dropped": status_link.dropped,
        "wrench_sent": wrench_link.sent,
        "wrench_dropped": wrench_link.dropped,
        "commands_received": len(commands.arrivals),
        "commands_answering_ticks_after_start": len(answered),
        "commands_lost": len(after) - len(answered),
        # arrived within their status's slot: they act half a plant step after it, as in
        # one process; the others act a tick later
        "commands_in_time": sum(1 for s in answered if commands.arrivals[s] <= slot_ends.get(s, -1.0)),
        "commands_refused": commands.rejected,
        "commands_duplicated": commands.duplicates,
        "latency_ms": percentiles_ms(latency),
        "missed_deadlines": len(missed),
        "missed_deadlines_after_start": sum(1 for s in missed if s0_us is not None and s >= s0_us),
    }
