"""``rmfc robot``: the station alone, in real time at the sensor rate, on LCM."""

from __future__ import annotations

import bisect
import dataclasses
import gc
import math
import sys
import time
from typing import Callable, Optional

import numpy as np
from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.manipulation import PandaControlMode
from pydrake.systems.analysis import Simulator

from rmfc.scenario import Scenario
from rmfc.diagrams.lcm_wire import COMMAND_TIMEOUT, Channels, TickOffsets
from rmfc.diagrams.over_lcm import MakeLcmRobot
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.app.lcm_link import (
    DEFAULT_URL, Link, LinkFaults, check_interrupt, deferred_interrupts, open_bus, percentiles_ms, request_realtime,
    restamped, wall_utime,
)
from rmfc.app.simulate import RunResult, checked_divergence, run_result, tracked_until
from rmfc.systems.lcm.command_watchdog import REFLEXES

#: Sleep (s) between polls of the bus while a tick waits for its deadline.
POLL = 50e-6
#: Lock-step: how long (s) a tick waits for the command answering its status before the
#: robot takes the controller for gone and runs on without waiting; how long each tick
#: waits before the first command, so that the controller starts on the robot's tick
#: whatever its start-up costs; and how often (s) it sends the status again meanwhile.
LOCKSTEP_WAIT, LOCKSTEP_START, RESEND = 2.0, 0.1, 0.02

#: Exit codes of ``rmfc robot`` (and ``rmfc control``) for a run that did not complete.
EXIT_STOPPED, EXIT_HELD = 4, 5

#: When the robot follows a command, ``--timing``: ``driver``, as Drake's Franka driver
#: does in each tick of FCI's 1 kHz loop, publishes the status, polls LCM once and follows
#: the newest command received, which answers the previous tick's status at best;
#: ``same-tick`` follows the command that answers a status within that status's own
#: tick, a tick sooner than a driver can (as the controller and station do in one process).
TIMINGS = ("driver", "same-tick")


class NoController(RuntimeError):
    """No command came within the robot's wait."""


@dataclasses.dataclass
class RobotOptions:
    url: str = DEFAULT_URL
    channels: Channels = dataclasses.field(default_factory=Channels)
    timeout: float = COMMAND_TIMEOUT  # s, oldest command the driver follows
    wait: float = 60.0  # s, for the first command
    faults: LinkFaults = dataclasses.field(default_factory=LinkFaults)
    lockstep: bool = False  # each tick waits for the command that answers its status
    rate: float = 1.0  # wall-clock pace: a tick of dS every dS / rate s (1: real time)
    protocol: str = "rmfc"  # or franka: as Drake's Franka driver (rmfc.diagrams.lcm_wire.PROTOCOLS)
    timing: str = "driver"  # or same-tick (TIMINGS)


@dataclasses.dataclass
class RobotRun:
    """What ``run_robot`` returns: the run (None if no command came) and its lcm record."""

    result: Optional[RunResult]
    lcm: dict
    interrupted: bool
    outcome: str = "completed"  # completed | held: <why, when> | stopped: <reflex, when>

    @property
    def exit_code(self) -> int:
        return exit_code(self.outcome, self.interrupted)


def exit_code(outcome: str, interrupted: bool) -> int:
    """0 completed, EXIT_STOPPED, EXIT_HELD (held at the end), 130 interrupted."""
    if interrupted:
        return 130
    return {"stopped": EXIT_STOPPED, "held": EXIT_HELD}.get(outcome.split(":")[0], 0)


#: us: a command stamped this far from the robot's clock carries another clock's stamp.
OTHER_CLOCK = 3600e6
#: us: how early an echoed wall-clock stamp may come back and still name its status: a
#: client that carries it through seconds in a double (Drake's PandaCommandSender stamps
#: its context's time) truncates it a microsecond early about a third of the time.
STAMP_SLACK = 10


def _clock_note(age_us: int) -> str:
    return ": its utime is a stamp from another clock" if abs(age_us) > OTHER_CLOCK else ""


class _Commands:
    """The commands that arrive: the newest one, each stamp's first arrival, and those
    that were too old to follow when they arrived (``expired``, the age of the last)."""

    def __init__(self, n: int, timeout: float):
        self._n, self._raw, self._timeout_us = n, [], round(timeout * 1e6)
        self.latest, self.latest_data, self.arrivals, self.rejected, self.duplicates = None, None, {}, 0, 0
        self.latest_stamp = None  # the stamp (us) of the status the newest answers
        self._latest_order = None
        self.expired, self.expired_age_us = 0, None
        self._robot_us = 0  # the robot's time (us) at the last status sent

    def status_sent(self, wall_us: int, stamp_us: int, robot_us: int) -> None:
        self._robot_us = robot_us

    def _age_us(self, command) -> int:
        """How old ``command`` is on arrival (us), as the driver ages it: this protocol's
        echoes a stamp of the robot's clock."""
        return self._robot_us - command.utime

    def expired_why(self) -> Optional[str]:
        """Why commands were not followed on arrival, or None."""
        if not self.expired:
            return None
        return (f"{self.expired} commands were older than {self._timeout_us * 1e-3:g} ms on arrival, the last "
                f"{self.expired_age_us * 1e-6:.6g} s old{_clock_note(self.expired_age_us)}")

    def _accepted(self, command, data: bytes):
        """(the stamp of the status it answers, the command as the driver follows it, its
        bytes, what orders it among the others), or None for one already taken: this
        protocol's command echoes the stamp."""
        if command.utime in self.arrivals:
            return None
        return command.utime, command, data, command.utime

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
            accepted = self._accepted(command, data)
            if accepted is None:
                self.duplicates += 1
                continue
            stamp, command, data, order = accepted
            age = self._age_us(command)
            if age > self._timeout_us:  # the watchdog will not follow it
                if not self.expired:
                    say(f"rmfc: robot: a command was {age * 1e-6:.6g} s old on arrival, past the "
                        f"{self._timeout_us * 1e-3:g} ms it is followed for (counted){_clock_note(age)}")
                self.expired, self.expired_age_us = self.expired + 1, age
            self.arrivals.setdefault(stamp, arrival)
            if self.latest is None or order > self._latest_order:
                self.latest, self.latest_data, self.latest_stamp, newer = command, data, stamp, True
                self._latest_order = order
        self._raw.clear()
        return newer


class _FrankaCommands(_Commands):
    """The commands of Drake's Franka protocol, as the driver follows them.

    Its ``utime`` is on the driver's wall clock: ``rmfc control`` sends the ``utime`` of
    the status it answers, and another client its own clock's now. So it answers the
    newest status sent at or before that stamp (``status_sent`` records each). It ages on
    the wall clock, ``|now - utime|`` as the driver's ``--expire_sec`` has it, from the
    robot's time when it arrives; in lock-step, which waits for each command, it does not
    age, unless its stamp is from another clock (``OTHER_CLOCK``; Drake's
    ``PandaCommandSender`` stamps a Simulator's time), which the driver expires as well.
    Its torques lack gravity, which the watchdog adds, as FCI does."""

    def __init__(self, n: int, timeout: float, lockstep: bool):
        super().__init__(n, timeout)
        self._lockstep, self._taken = lockstep, set()
        self._sent = []  # (wall-clock utime, sample stamp) of each status sent, in order (us)

    def status_sent(self, wall_us: int, stamp_us: int, robot_us: int) -> None:
        self._sent.append((wall_us, stamp_us))
        super().status_sent(wall_us, stamp_us, robot_us)

    def _accepted(self, command, data: bytes):
        if command.utime in self._taken:  # sent again: the same wall-clock stamp
            return None
        self._taken.add(command.utime)
        sent_us = command.utime  # the controller's clock orders its commands
        i = max(bisect.bisect_right(self._sent, (sent_us + STAMP_SLACK, math.inf)) - 1, 0)
        answered = self._sent[i][1] if self._sent else 0
        age = abs(wall_utime() - sent_us)
        command.utime = self._robot_us - (0 if self._lockstep and age <= OTHER_CLOCK else age)
        return answered, command, command.encode(), sent_us


def run_robot(scenario: Scenario, options: RobotOptions, say: Callable = None) -> RobotRun:
    """Runs the station in real time, a tick every dS (every dS / ``options.rate`` of
    wall time): advance dS, publish the status and wrench, take the commands until the
    next deadline. Ends after the path and the settle, counted from the first command's
    stamp s0; or on Ctrl-C, with what ran.
    """
    with deferred_interrupts():
        return _run_robot(scenario, options, say or (lambda line: print(line, file=sys.stderr, flush=True)))


def _run_robot(scenario: Scenario, options: RobotOptions, say: Callable) -> RobotRun:
    wall_start = time.perf_counter()
    scheduler = request_realtime()  # first: LCM's receive thread inherits it
    bus = open_bus(options.url)
    franka = options.protocol == "franka"
    robot = MakeLcmRobot(scenario, options.timeout, protocol=options.protocol)
    n = robot.GetSubsystemByName("station").GetOutputPort("actuation_applied").size()
    faults, channels = options.faults, options.channels
    status_link = Link(bus, channels.status, faults.status, faults.seed, 0)
    wrench_link = Link(bus, channels.wrench, faults.wrench, faults.seed, 1)
    simulator = Simulator(robot)
    context = simulator.get_mutable_context()
    commands = _FrankaCommands(n, options.timeout, options.lockstep) if franka else _Commands(n, options.timeout)
    driver_timing = options.timing == "driver"
    bus.Subscribe(channels.command, commands.handler)
    command_input = robot.GetInputPort("lcmt_panda_command")
    command_input.FixValue(context, AbstractValue.Make(lcmt_panda_command().encode()))
    ports = {name: robot.GetOutputPort(name)
             for name in ("lcmt_panda_status", "lcmt_force_torque", "timeouts", "clamped_ticks", "stop")}
    simulator.Initialize()
    gc.disable()  # a collection can take milliseconds: none in the loop

    dS = scenario.sensor.period
    dS_us = round(dS * 1e6)
    read = TickOffsets(scenario)[0]
    duration_us = round((MakePaulPath(scenario).duration + scenario.trajectory.settle_time) * 1e6)
    sent_at, slot_ends, missed, timeouts, s0_us = {}, {}, [], 0, None
    interrupted = controller_gone = False
    slot = dS / options.rate  # wall s per tick
    slot_end = time.perf_counter() + slot
    k = 0
    servo_us = round(scenario.controller.servo_period * 1e6)
    first_stamp_us = (1 - scenario.delays.state_ticks) * dS_us  # the first status's

    followed = None  # the bytes of the command the driver follows

    def follow():  # the newest command, if newer: the driver follows it from its next tick
        nonlocal s0_us, followed
        if commands.latest_data is followed:
            return
        followed = commands.latest_data
        command_input.FixValue(context, AbstractValue.Make(followed))
        if s0_us is None:  # the controller starts on a servo tick; Franka's command names none
            on_servo_tick = max(commands.latest_stamp // servo_us * servo_us, first_stamp_us)  # a status was sent there
            s0_us = on_servo_tick if franka else commands.latest_stamp

    try:
        while s0_us is None or k * dS_us < s0_us + duration_us:
            check_interrupt()
            k += 1
            simulator.AdvanceTo(k * dS + read)
            now = time.perf_counter()
            wrench_link.send(ports["lcmt_force_torque"].Eval(context), now)
            status = ports["lcmt_panda_status"].Eval(context)
            stamp_us = (k - scenario.delays.state_ticks) * dS_us  # the status's own sample
            wall_us = wall_utime()
            if franka:  # its driver stamps a status with its wall clock
                status = restamped(status, wall_us)
            commands.status_sent(wall_us, stamp_us, k * dS_us)
            status_link.send(status, now)
            sent_at[k * dS_us] = now
            if driver_timing:  # publish, poll once (all that is queued), follow the newest command received
                while bus.HandleSubscriptions(0) > 0:  # it handles one message a call
                    pass
                commands.take(say)
                if commands.latest is not None:
                    follow()
            count = int(ports["timeouts"].Eval(context)[0])
            if count > timeouts:
                timeouts = count
                say(f"rmfc: robot: t = {k * dS:.3f} s: no command newer than {options.timeout * 1e3:g} ms; "
                    f"holding (timeout {count})")
            slot_ends[k * dS_us] = slot_end
            if time.perf_counter() > slot_end:  # the work overran its slot: slip, never burst
                missed.append(k * dS_us)
                slot_end = time.perf_counter()
            # The controller answers no status past the end, nor after the robot stopped.
            lockstep = options.lockstep and not controller_gone and (
                s0_us is None or k * dS_us < s0_us + duration_us and not ports["stop"].Eval(context)[0]
            )
            started = s0_us is not None  # before the first command, a tick waits only briefly
            answered = _collect(bus, (status_link, wrench_link), commands, None if driver_timing else follow, slot_end, say,
                                (stamp_us, LOCKSTEP_WAIT if started else LOCKSTEP_START) if lockstep else None)
            if not answered and started:
                controller_gone = True
                say(f"rmfc: robot: t = {k * dS:.3f} s: no answer for {LOCKSTEP_WAIT:g} s; running on")
            slot_end = max(slot_end + slot, time.perf_counter()) if options.lockstep else slot_end + slot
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
    outcome, ended = _outcome(robot, context, s0, options.timeout)
    if outcome.startswith("held") and commands.expired:
        outcome += f" ({commands.expired_why()})"
    lcm["outcome"] = outcome
    if ended is not None:  # what follows the stop or the hold is not tracking
        lcm["drift_after_mm"] = _drift_after(result, ended)
        result = tracked_until(result, ended)
    return RobotRun(checked_divergence(result), lcm, interrupted, outcome)


def _outcome(robot, context, s0: float, timeout: float):
    """(the run's outcome, the path time it stopped or began the hold it ended in, or None)."""
    code, when, value, bound = robot.GetOutputPort("stop").Eval(context)
    if code:
        return f"stopped: {REFLEXES[int(code) - 1]} at t = {when - s0:.3f} s ({value:.4g} > {bound:.4g})", when - s0
    if robot.GetOutputPort("holding").Eval(context)[0]:
        since = robot.GetOutputPort("hold_since").Eval(context)[0] - s0
        return f"held: no command newer than {timeout * 1e3:g} ms since t = {since:.3f} s", since
    return "completed", None


def _drift_after(result: RunResult, t_end: float) -> float:
    """How far (mm) the control point moved from where it was at ``t_end`` (path time)."""
    path = MakePaulPath(result.scenario).sample(result.t).p.T  # (3, k)
    p = path + result.p_error
    after = result.t >= t_end - 1e-9
    return float(np.max(np.linalg.norm(p[:, after] - p[:, after][:, :1], axis=0)) * 1e3)


def _collect(bus, links, commands: _Commands, take, slot_end: float, say, lockstep=None) -> bool:
    """Takes the commands (``take()`` on each newer one, unless ``take`` is None: the
    driver's timing follows them at the next tick's poll) until the slot ends; in
    lock-step, ``(stamp_us, patience)``, until one answers the status of ``stamp_us``,
    sending each link's last message again every RESEND s meanwhile (a status or its
    answer can be lost), for ``patience`` s after the slot at most. False if lock-step
    got no answer."""
    last_sent = time.perf_counter()
    while True:
        check_interrupt()
        bus.HandleSubscriptions(0)
        now = time.perf_counter()
        for link in links:
            link.flush(now)
        if commands.take(say) and take is not None:
            take()
        if lockstep is None:
            if now >= slot_end:
                return True
            time.sleep(min(POLL, max(0.0, slot_end - now)))
            continue
        stamp_us, patience = lockstep
        if commands.latest is not None and commands.latest_stamp >= stamp_us:
            return True
        if now >= slot_end + patience:
            return False
        if now - last_sent > RESEND:
            for link in links:
                link.send(link.last, now)
            last_sent = now
        time.sleep(POLL)


def _lcm_record(options, status_link, wrench_link, commands, sent_at, slot_ends, missed, s0_us, end_us, dS_us) -> dict:
    """The ``lcm`` section of the robot's metrics.json."""
    after = [] if s0_us is None else list(range(s0_us, end_us, dS_us))
    answered = [s for s in after if s in commands.arrivals]
    latency = [commands.arrivals[s] - sent_at[s] for s in answered if s in sent_at]
    return {
        "url": options.url,
        "channels": dataclasses.asdict(options.channels),
        "protocol": options.protocol,
        "timing": options.timing,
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
        # the longest run of ticks after s0 whose statuses got no command
        "longest_gap_ticks": max((b - a) // dS_us - 1 for a, b in zip(answered, answered[1:])) if len(answered) > 1 else None,
        # arrived within their status's slot: with the driver's timing they act from the
        # next tick's poll on, with the same-tick timing half a plant step after their
        # status, as in one process; the others a tick later
        "commands_in_time": sum(1 for s in answered if commands.arrivals[s] <= slot_ends.get(s, -1.0)),
        "commands_refused": commands.rejected,
        "commands_expired_on_arrival": commands.expired,
        "expired_why": commands.expired_why(),
        "commands_duplicated": commands.duplicates,
        "latency_ms": percentiles_ms(latency),
        "missed_deadlines": len(missed),
        "missed_deadlines_after_start": sum(1 for s in missed if s0_us is not None and s >= s0_us),
    }
