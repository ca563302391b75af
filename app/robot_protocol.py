"""The link protocols of ``rmfc robot``: how each one's commands are read and aged, how
its statuses are stamped and where its run starts. A protocol is an object, chosen once by
name (``protocol``); the robot's loop asks it and branches on no name."""

from __future__ import annotations

import bisect
import math
import time
from typing import Optional

from drake import lcmt_panda_command
from pydrake.manipulation import PandaControlMode

from rmfc.app.lcm_link import restamped, wall_utime

#: us: a command stamped this far from the robot's clock carries another clock's stamp.
OTHER_CLOCK = 3600e6
#: us: how early an echoed wall-clock stamp may come back and still name its status: a
#: client that carries it through seconds in a double (Drake's PandaCommandSender stamps
#: its context's time) truncates it a microsecond early about a third of the time.
STAMP_SLACK = 10


def _clock_note(age_us: int) -> str:
    return ": its utime is a stamp from another clock" if abs(age_us) > OTHER_CLOCK else ""


class RmfcCommands:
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


class FrankaCommands(RmfcCommands):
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


class RmfcProtocol:
    """rmfc's own (``--protocol rmfc``): a status is stamped with its sample's time, and
    a command echoes the stamp of the status it answers."""

    def commands(self, n: int, timeout: float, lockstep: bool) -> RmfcCommands:
        return RmfcCommands(n, timeout)

    def stamped(self, status: bytes, wall_us: int) -> bytes:
        """The status as sent: already stamped with its sample's time."""
        return status

    def start_us(self, answered_us: int, servo_us: int, first_stamp_us: int) -> int:
        """The run's start: the stamp of the status the first command answers."""
        return answered_us


class FrankaProtocol:
    """Drake's Franka driver's (``--protocol franka``): a status carries the driver's wall
    clock, and a command names no servo tick (``FrankaCommands``)."""

    def commands(self, n: int, timeout: float, lockstep: bool) -> FrankaCommands:
        return FrankaCommands(n, timeout, lockstep)

    def stamped(self, status: bytes, wall_us: int) -> bytes:
        return restamped(status, wall_us)  # its driver stamps a status with its wall clock

    def start_us(self, answered_us: int, servo_us: int, first_stamp_us: int) -> int:
        """The run's start: the servo tick at or before the status the first command
        answers (the controller starts on one; a status was sent there)."""
        return max(answered_us // servo_us * servo_us, first_stamp_us)


#: Each of rmfc.diagrams.lcm_wire.PROTOCOLS by name.
_PROTOCOLS = {"rmfc": RmfcProtocol(), "franka": FrankaProtocol()}


def protocol(name: str):
    """The protocol named ``name`` (``RobotOptions.protocol``)."""
    return _PROTOCOLS[name]
