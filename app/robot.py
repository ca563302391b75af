"""``rmfc robot``: the station alone, in real time at the sensor rate, on LCM."""

from __future__ import annotations

import dataclasses
import gc
import sys
import time
from typing import Callable, Optional

import numpy as np

from rmfc.scenario import Scenario
from rmfc.diagrams.lcm_wire import COMMAND_TIMEOUT, Channels, TickOffsets
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.app.lcm_link import (
    DEFAULT_URL, Link, LinkFaults, check_interrupt, deferred_interrupts, open_bus, percentiles_ms, pin_cpu,
    request_realtime, wall_utime,
)
from rmfc.app.robot_loop import DirectRobot
from rmfc.app.robot_protocol import RmfcCommands, protocol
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
    cpu: Optional[int] = None  # the core the process is pinned to (None: any)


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


def run_robot(scenario: Scenario, options: RobotOptions, say: Callable = None) -> RobotRun:
    """Runs the station in real time, a tick every dS (every dS / ``options.rate`` of
    wall time): advance dS, publish the status and wrench, take the commands until the
    next deadline. Ends after the path and the settle, counted from the first command's
    stamp s0; or on Ctrl-C, with what ran.
    """
    with deferred_interrupts():
        return _run_robot(scenario, options, say or (lambda line: print(line, file=sys.stderr, flush=True)))


class _RobotLoop:
    """One run of the stand-in robot: its robot (``DirectRobot``: the station's plant
    under a Simulator, its samples and the driver's tick called directly) and links,
    built once, and what its ticks keep. Its protocol (``options.protocol``) is asked,
    never named, in the loop."""

    def __init__(self, scenario: Scenario, options: RobotOptions, say: Callable):
        self.scenario, self.options, self.say = scenario, options, say
        self.bus = open_bus(options.url)
        self.protocol = protocol(options.protocol)
        self.robot = DirectRobot(scenario, options.timeout, options.protocol)
        faults, channels = options.faults, options.channels
        self.status_link = Link(self.bus, channels.status, faults.status, faults.seed, 0)
        self.wrench_link = Link(self.bus, channels.wrench, faults.wrench, faults.seed, 1)
        self.commands = self.protocol.commands(self.robot.n, options.timeout, options.lockstep)
        self.driver_timing = options.timing == "driver"
        self.bus.Subscribe(channels.command, self.commands.handler)

    def _clocks(self) -> None:
        """The tick's period and the run's stamps (us), and what the ticks will keep."""
        scenario = self.scenario
        self.dS = scenario.sensor.period
        self.dS_us = round(self.dS * 1e6)
        self.read = TickOffsets(scenario)[0]
        self.duration_us = round((MakePaulPath(scenario).duration + scenario.trajectory.settle_time) * 1e6)
        self.sent_at, self.slot_ends, self.missed, self.timeouts, self.s0_us = {}, {}, [], 0, None
        self.work = {}  # each tick's work before it waits (s): advance, encode, publish, poll
        self.controller_gone = False
        self.slot = self.dS / self.options.rate  # wall s per tick
        self.slot_end = time.perf_counter() + self.slot
        self.k = 0
        self.servo_us = round(scenario.controller.servo_period * 1e6)
        self.first_stamp_us = (1 - scenario.delays.state_ticks) * self.dS_us  # the first status's
        self.followed = None  # the bytes of the command the driver follows

    def follow(self) -> None:
        """The newest command, if newer: the driver follows it from its next tick."""
        commands = self.commands
        if commands.latest_data is self.followed:
            return
        self.followed = commands.latest_data
        self.robot.follow(self.followed)
        if self.s0_us is None:
            self.s0_us = self.protocol.start_us(commands.latest_stamp, self.servo_us, self.first_stamp_us)

    def _running(self) -> bool:
        return self.s0_us is None or self.k * self.dS_us < self.s0_us + self.duration_us

    def _publish(self) -> int:
        """Advances a tick, sends its wrench and status; returns the status's sample stamp."""
        k, dS_us, robot = self.k, self.dS_us, self.robot
        robot.advance_to(k * self.dS + self.read)
        now = time.perf_counter()
        self.wrench_link.send(robot.wrench(), now)
        status = robot.status()
        stamp_us = (k - self.scenario.delays.state_ticks) * dS_us  # the status's own sample
        wall_us = wall_utime()
        status = self.protocol.stamped(status, wall_us)
        self.commands.status_sent(wall_us, stamp_us, k * dS_us)
        self.status_link.send(status, now)
        self.sent_at[k * dS_us] = now
        return stamp_us

    def _poll_once(self) -> None:
        """The driver's timing: publish, poll once (all that is queued), follow the newest command received."""
        while self.bus.HandleSubscriptions(0) > 0:  # it handles one message a call
            pass
        self.commands.take(self.say)
        if self.commands.latest is not None:
            self.follow()

    def _say_timeouts(self) -> None:
        count = int(self.robot.output("timeouts")[0])
        if count > self.timeouts:
            self.timeouts = count
            self.say(f"rmfc: robot: t = {self.k * self.dS:.3f} s: no command newer than "
                     f"{self.options.timeout * 1e3:g} ms; holding (timeout {count})")

    def _lockstep(self) -> bool:
        """Whether this tick waits for its answer: the controller answers no status past
        the end, nor after the robot stopped."""
        return self.options.lockstep and not self.controller_gone and (
            self.s0_us is None or self.k * self.dS_us < self.s0_us + self.duration_us
            and not self.robot.output("stop")[0]
        )

    def _wait_for_commands(self, stamp_us: int) -> None:
        """Takes the commands until the slot ends (in lock-step, until the answer)."""
        started = self.s0_us is not None  # before the first command, a tick waits only briefly
        lockstep = (stamp_us, LOCKSTEP_WAIT if started else LOCKSTEP_START) if self._lockstep() else None
        answered = _collect(self.bus, (self.status_link, self.wrench_link), self.commands,
                            None if self.driver_timing else self.follow, self.slot_end, self.say, lockstep)
        if not answered and started:
            self.controller_gone = True
            self.say(f"rmfc: robot: t = {self.k * self.dS:.3f} s: no answer for {LOCKSTEP_WAIT:g} s; running on")

    def run(self, wall_start: float) -> None:
        """Ticks until the path and the settle are done; NoController if no command
        comes within ``options.wait``."""
        self._clocks()
        options = self.options
        while self._running():
            check_interrupt()
            self.k += 1
            begin = time.perf_counter()
            stamp_us = self._publish()
            if self.driver_timing:
                self._poll_once()
            self._say_timeouts()
            self.work[self.k * self.dS_us] = time.perf_counter() - begin
            self.slot_ends[self.k * self.dS_us] = self.slot_end
            if time.perf_counter() > self.slot_end:  # the work overran its slot: slip, never burst
                self.missed.append(self.k * self.dS_us)
                self.slot_end = time.perf_counter()
            self._wait_for_commands(stamp_us)
            self.slot_end = (max(self.slot_end + self.slot, time.perf_counter()) if options.lockstep
                             else self.slot_end + self.slot)
            if self.s0_us is None and time.perf_counter() - wall_start > options.wait:
                raise NoController(
                    f"no command on {options.channels.command} within {options.wait:g} s "
                    f"(is `rmfc control` running on {options.url}?)"
                )
        for link in (self.wrench_link, self.status_link):
            link.drain()

    def finish(self, wall_start: float, scheduler: str, interrupted: bool) -> RobotRun:
        """The run as it ended: its lcm record, and its result from the first command on."""
        robot, s0_us, options = self.robot, self.s0_us, self.options
        end_us = self.k * self.dS_us if interrupted or s0_us is None else s0_us + self.duration_us
        lcm = _lcm_record(options, self.status_link, self.wrench_link, self.commands, self.sent_at,
                          self.slot_ends, self.missed, s0_us, end_us, self.dS_us)
        started = s0_us is not None
        lcm["tick_ms"] = percentiles_ms([spent for tick, spent in self.work.items() if started and tick >= s0_us])
        lcm["scheduler"] = scheduler
        lcm["loop"] = robot.name
        lcm["holding_at_end"] = bool(robot.output("holding")[0])
        lcm["timeout_events"] = int(robot.output("timeouts")[0])
        lcm["clamped_ticks"] = int(robot.output("clamped_ticks")[0])
        if s0_us is None:
            return RobotRun(None, lcm, interrupted)
        s0 = s0_us * 1e-6
        result = run_result(self.scenario, robot.diagram, robot.context, wall_start,
                            MakePaulPath(self.scenario).duration, start_time=s0)
        outcome, ended = _outcome(robot, s0, options.timeout)
        if outcome.startswith("held") and self.commands.expired:
            outcome += f" ({self.commands.expired_why()})"
        lcm["outcome"] = outcome
        if ended is not None:  # what follows the stop or the hold is not tracking
            lcm["drift_after_mm"] = _drift_after(result, ended)
            result = tracked_until(result, ended)
        return RobotRun(checked_divergence(result), lcm, interrupted, outcome)


def _run_robot(scenario: Scenario, options: RobotOptions, say: Callable) -> RobotRun:
    wall_start = time.perf_counter()
    pin_cpu(options.cpu)  # first, as the scheduler: LCM's receive thread inherits both
    scheduler = request_realtime()
    loop = _RobotLoop(scenario, options, say)
    gc.disable()  # a collection can take milliseconds: none in the loop
    interrupted = False
    try:
        loop.run(wall_start)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        gc.enable()
    return loop.finish(wall_start, scheduler, interrupted)


def _outcome(robot, s0: float, timeout: float):
    """(the run's outcome, the path time it stopped or began the hold it ended in, or None)."""
    code, when, value, bound = robot.output("stop")
    if code:
        return f"stopped: {REFLEXES[int(code) - 1]} at t = {when - s0:.3f} s ({value:.4g} > {bound:.4g})", when - s0
    if robot.output("holding")[0]:
        since = robot.output("hold_since")[0] - s0
        return f"held: no command newer than {timeout * 1e3:g} ms since t = {since:.3f} s", since
    return "completed", None


def _drift_after(result: RunResult, t_end: float) -> float:
    """How far (mm) the control point moved from where it was at ``t_end`` (path time)."""
    path = MakePaulPath(result.scenario).sample(result.t).p.T  # (3, k)
    p = path + result.p_error
    after = result.t >= t_end - 1e-9
    return float(np.max(np.linalg.norm(p[:, after] - p[:, after][:, :1], axis=0)) * 1e3)


def _collect(bus, links, commands: RmfcCommands, take, slot_end: float, say, lockstep=None) -> bool:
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
        "cpu": options.cpu,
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
