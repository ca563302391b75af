"""``rmfc control``: the controller Diagram against a robot's LCM channels, in real time."""

from __future__ import annotations

import dataclasses
import gc
import time
from typing import Callable, Optional

import numpy as np
from drake import lcmt_panda_command

from rmfc.scenario import Scenario
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.lcm_wire import STAMP_FIELD, Channels
from rmfc.diagrams.over_lcm import MakeLcmController
from rmfc.diagrams.rmfc_controller import FusedRefused
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.systems.lcm.arm_status_sender import decode_status
from rmfc.systems.lcm.torque_command_sender import torque_command
from rmfc.app.control_loop import MakeControlLoop
from rmfc.app.guard import BRAKE_TIME, REST, ControlGuard
from rmfc.app.lcm_link import (
    DEFAULT_URL, Link, LinkFaults, check_interrupt, deferred_interrupts, open_bus, percentiles_ms, pin_cpu,
    request_realtime, restamped,
)

#: The controller tick ``rmfc control`` runs unless ``--set controller_tick=stages``.
TICK = "fused"
#: s without a status, once running, after which the robot counts as gone.
SILENCE = 1.0
#: s before the path's end within which a robot that goes silent has simply ended (its
#: last statuses lost): the controller then ends too, without an error.
TAIL = 0.05


class NoRobot(RuntimeError):
    """No status, a stale one, or the robot stopped answering."""


@dataclasses.dataclass
class ControlOptions:
    url: str = DEFAULT_URL
    channels: Channels = dataclasses.field(default_factory=Channels)
    startup_timeout: float = 3.0  # s, for statuses whose stamp advances
    faults: LinkFaults = dataclasses.field(default_factory=LinkFaults)
    protocol: str = "rmfc"  # or franka: Drake's Franka driver's (rmfc.diagrams.lcm_wire.PROTOCOLS)
    cpu: Optional[int] = None  # the core the process is pinned to (None: any)


class _Statuses:
    """Each status's stamp (us, its ``clock`` field: utime, or robot_utime over Drake's
    Franka protocol) and arrival, as LCM hands them over; the first stamp at which the
    robot reported a stop (robot_mode kReflex), and the stamp at which the hold it reports
    now (kIdle) began, or None while it follows."""

    def __init__(self, clock: str = "utime"):
        self.received = []  # (arrival, stamp, num_joints, utime)
        self.reflex_us = self.idle_us = self.latest = None
        self._clock = clock

    def state(self):
        """(q, v) of the newest status."""
        return np.asarray(self.latest.joint_position), np.asarray(self.latest.joint_velocity)

    def handler(self, data: bytes) -> None:  # called from LCM: never raises
        try:
            status = decode_status(data)
        except ValueError:
            return
        stamp = getattr(status, self._clock)
        self.received.append((time.perf_counter(), stamp, status.num_joints, status.utime))
        self.latest = status
        if status.robot_mode == status.kReflex and self.reflex_us is None:
            self.reflex_us = stamp
        idle = status.robot_mode == status.kIdle
        self.idle_us = (stamp if self.idle_us is None else self.idle_us) if idle else None


def _wait_for_start(bus, statuses: _Statuses, options: ControlOptions, servo_us: int, n: int) -> int:
    """The stamp s0 (us) to start at: a status whose stamp advanced, on a servo tick."""
    channel, deadline = options.channels.status, time.perf_counter() + options.startup_timeout
    while time.perf_counter() < deadline:
        check_interrupt()
        bus.HandleSubscriptions(1)
        if statuses.received and statuses.received[-1][2] != n:
            raise NoRobot(f"{channel}: the status has {statuses.received[-1][2]} joints, the scenario's arm {n}")
        stamps = [stamp for _, stamp, _, _ in statuses.received]
        if len(stamps) > 1 and stamps[-1] > stamps[0] and stamps[-1] % servo_us == 0:
            return stamps[-1]
    if not statuses.received:
        raise NoRobot(
            f"no status on {channel} within {options.startup_timeout:g} s "
            f"(is `rmfc robot` running on {options.url}?)"
        )
    raise NoRobot(
        f"{channel}: the status is stale: its stamp stays at {statuses.received[-1][1]} us "
        f"for {options.startup_timeout:g} s"
    )


def run_control(scenario: Scenario, options: ControlOptions, say=print) -> dict:
    """Follows the robot: for each new status, advances the controller to its stamp
    and publishes one command that echoes it. A status past the scenario's ``guard``
    (``ControlGuard``) ends it without a command: the outcome says which bound, when and
    by how much. Returns the controller's record; raises NoRobot when there is no robot
    to follow. Ctrl-C ends it with its record so far.
    """
    with deferred_interrupts():
        return _run_control(scenario, options, say)


def fused_or_stages(command: str, scenario: Scenario, build: Callable, say):
    """(scenario, ``build(scenario)``); if the fused tick has no step for a block, the stage
    Diagram instead, said in one line first: a real-time command runs either."""
    try:
        return scenario, build(scenario)
    except FusedRefused as refused:
        say(f"rmfc: {command}: controller_tick: fused: {refused.reason}: running the stage Diagram")
        scenario = scenario.with_(controller_tick="stages")
        return scenario, build(scenario)


def _run_control(scenario: Scenario, options: ControlOptions, say) -> dict:
    pin_cpu(options.cpu)  # first, as the scheduler: LCM's receive thread inherits both
    scheduler = request_realtime()
    bus = open_bus(options.url)
    franka = options.protocol == "franka"
    scenario, diagram = fused_or_stages(
        "control", scenario, lambda s: MakeLcmController(s, bus, options.channels, options.protocol),
        lambda line: say(line, flush=True))
    statuses = _Statuses(STAMP_FIELD[options.protocol])
    bus.Subscribe(options.channels.status, statuses.handler)
    link = Link(bus, options.channels.command, options.faults.command, options.faults.seed, 2)
    n = diagram.GetSubsystemByName("controller").GetOutputPort("actuation").size()
    servo_us, dS_us = (round(p * 1e6) for p in (scenario.controller.servo_period, scenario.sensor.period))
    end_us = round((MakePaulPath(scenario).duration + scenario.trajectory.settle_time) * 1e6)
    arm = MakeControllerModel(scenario).arm  # for the bumpless start and the guard: built before it
    loop = MakeControlLoop(diagram, scenario, arm, bus, options.channels, franka)
    if loop.name == "simulator":  # the steps called directly have no schedule for a block here
        say(f"rmfc: control: the direct loop does not run {loop.why}: the Simulator runs it", flush=True)
    record = {"url": options.url, "channels": dataclasses.asdict(options.channels), "protocol": options.protocol,
              "faults": dataclasses.asdict(options.faults), "scheduler": scheduler, "cpu": options.cpu,
              "controller_tick": scenario.controller_tick, "loop": loop.name}
    compute, gaps, interrupted, s0_us = [], 0, False, None
    guard, breach = ControlGuard(scenario, arm), None
    try:
        s0_us = _wait_for_start(bus, statuses, options, servo_us, n)
        (q, _), tau = statuses.state(), np.asarray(statuses.latest.joint_torque_desired)
        loop.start(s0_us, dS_us, q, tau + arm.holding_torque(q) if franka else tau)  # FCI's tau_J_d: no g
        gc.disable()  # a collection can take milliseconds: none in the loop
        say(f"rmfc: control: started at the robot's t = {s0_us * 1e-6:.3f} s", flush=True)
        last_us, arrival, seen = s0_us - dS_us, statuses.received[-1][0], len(statuses.received)
        while last_us + dS_us < s0_us + end_us and statuses.reflex_us is None:
            check_interrupt()
            newest = statuses.received[-1]
            if newest[1] > last_us:
                arrival, stamp = newest[0], newest[1]
                breach = guard.breach((stamp - s0_us) * 1e-6, *statuses.state())
                if breach:  # the path's commands end here: the guard brakes the arm
                    breach += "; " + _brake(bus, statuses, link, guard, franka, stamp - 1)
                    break
                gaps += (stamp - last_us) // dS_us - 1 if last_us >= s0_us else 0
                command = loop.command(stamp, statuses.latest)
                if franka:  # the status's utime, the driver's own clock: it expires on the loop's age
                    command = restamped(command, newest[3])
                now = time.perf_counter()
                link.send(command, now)
                compute.append(now - arrival)
                last_us = stamp
            elif len(statuses.received) > seen and newest[1] == last_us:  # sent again: its answer was lost
                link.send(link.last, time.perf_counter())
            bus.HandleSubscriptions(1)
            link.flush(time.perf_counter())
            if time.perf_counter() - statuses.received[-1][0] > SILENCE:  # nothing heard at all
                if last_us >= s0_us + end_us - round(TAIL * 1e6):
                    break
                raise NoRobot(
                    f"no status on {options.channels.status} for {SILENCE:g} s: the robot stopped at "
                    f"path time {(last_us - s0_us) * 1e-6:.3f} s"
                )
            seen = len(statuses.received)
    except KeyboardInterrupt:
        interrupted = True
    finally:
        gc.enable()
    record |= {
        "outcome": f"stopped: {breach}" if breach else _outcome(statuses, s0_us),
        "start_stamp_s": None if s0_us is None else s0_us * 1e-6,
        "status_received": 0 if s0_us is None else sum(1 for r in statuses.received if r[1] >= s0_us),
        "status_lost": int(gaps),
        "commands_sent": link.sent,
        "commands_dropped": link.dropped,
        "compute_ms": percentiles_ms(compute),
        "interrupted": interrupted,
    }
    return record


def _brake(bus, statuses: _Statuses, link: Link, guard: ControlGuard, franka: bool, last_us: int) -> str:
    """Answers each status newer than ``last_us`` with the guard's brake, until the arm
    is at rest (``REST``), ``BRAKE_TIME`` has passed, or the robot stopped it; then
    sends nothing more, so that the driver holds the arm (or damps it, as Drake's Franka
    driver does) once the last command goes stale. Says what it did, and how far (mm)
    the control point moved from where the bound was passed."""
    # the torques the brake starts from: the last command's, or, before any, those the robot
    # reports it applies (in the protocol's own terms: FCI's without gravity)
    last = lcmt_panda_command.decode(link.last).joint_torque if link.last else statuses.latest.joint_torque_desired
    start_us, torque = None, np.asarray(last)
    p_breach = guard.position(statuses.state()[0])

    def moved() -> str:
        return f"{np.linalg.norm(guard.position(statuses.state()[0]) - p_breach) * 1e3:.1f} mm from where it passed the bound"

    while True:
        check_interrupt()
        newest = statuses.received[-1]
        if statuses.reflex_us is not None:
            return f"the robot then reported a reflex, {moved()}"
        if newest[1] > last_us:
            start_us = newest[1] if start_us is None else start_us
            q, v = statuses.state()
            speed, elapsed = float(np.max(np.abs(v))), (newest[1] - start_us) * 1e-6
            if speed < REST:
                return f"braked to rest in {elapsed:.3f} s, {moved()}"
            if elapsed >= BRAKE_TIME:
                return f"braked for {elapsed:.3f} s, still at {speed:.3g} rad/s, {moved()}"
            utime = newest[3] if franka else newest[1]  # as the path's commands are stamped
            torque = guard.brake(q, v, not franka, torque)
            link.send(torque_command(utime, torque), time.perf_counter())
            last_us = newest[1]
        bus.HandleSubscriptions(1)
        link.flush(time.perf_counter())
        if time.perf_counter() - statuses.received[-1][0] > SILENCE:
            return "the robot then went quiet"


def _outcome(statuses: _Statuses, s0_us) -> str:
    """What the robot's statuses say of the run: completed, held or stopped (path time)."""
    if s0_us is not None and statuses.reflex_us is not None:
        return f"stopped: the robot reported a reflex at t = {(statuses.reflex_us - s0_us) * 1e-6:.3f} s"
    if s0_us is not None and statuses.idle_us is not None:  # holding at the end
        since = max(statuses.idle_us, s0_us) - s0_us
        return f"held: the robot reported holding since t = {since * 1e-6:.3f} s"
    return "completed"
