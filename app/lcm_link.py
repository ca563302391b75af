"""The LCM side of the application: the bus, and each process's sending links with their faults."""

import collections
import contextlib
import dataclasses
import ipaddress
import math
import os
import signal
import struct
import threading
import time
import urllib.parse
from pathlib import Path
from typing import Optional

import numpy as np
from pydrake.lcm import DrakeLcm

from rmfc.scenario import ScenarioError, load_typed

#: Multicast on the loopback interface only (ttl=0): nothing leaves the machine.
DEFAULT_URL = "udpm://239.241.129.92:20185?ttl=0"

MAX_DELAY_MS = 1000.0


@dataclasses.dataclass
class ChannelFaults:
    """Faults of one channel, applied where it is sent."""

    loss: float = 0.0  # probability that a message is dropped
    delay_ms: float = 0.0  # ms added before each message is sent
    from_message: int = 0  # the faults start with this message (0: the first)


@dataclasses.dataclass
class LinkFaults:
    """Faults of the three channels (``--faults FILE``; all off by default). The robot
    applies ``status`` and ``wrench``, the controller ``command``."""

    status: ChannelFaults = dataclasses.field(default_factory=ChannelFaults)
    wrench: ChannelFaults = dataclasses.field(default_factory=ChannelFaults)
    command: ChannelFaults = dataclasses.field(default_factory=ChannelFaults)
    seed: int = 0  # of the loss draws


def load_faults(filename: Optional[Path]) -> LinkFaults:
    """The faults file (strict: unknown keys are errors), or no faults."""
    if filename is None:
        return LinkFaults()
    faults = load_typed(Path(filename), LinkFaults)
    for name in ("status", "wrench", "command"):
        channel = getattr(faults, name)
        if not (math.isfinite(channel.loss) and 0.0 <= channel.loss <= 1.0):
            raise ScenarioError(f"{filename}: {name}.loss: must be in [0, 1], got {channel.loss:g}")
        if not (math.isfinite(channel.delay_ms) and 0.0 <= channel.delay_ms <= MAX_DELAY_MS):
            raise ScenarioError(
                f"{filename}: {name}.delay_ms: must be in [0, {MAX_DELAY_MS:g}] ms, got {channel.delay_ms:g}"
            )
        if channel.from_message < 0:
            raise ScenarioError(f"{filename}: {name}.from_message: must be >= 0, got {channel.from_message}")
    return faults


#: SCHED_FIFO priority the real-time loops ask for, as robot drivers do (libfranka asks 80).
REALTIME_PRIORITY = 10


def request_realtime() -> str:
    """Moves this process to the real-time scheduler if it may (root or CAP_SYS_NICE),
    so that other work on the machine does not delay a 1 ms loop; says which it got.
    The loops sleep while they wait, and Linux keeps 5 % of each core for the rest."""
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(REALTIME_PRIORITY))
    except (PermissionError, AttributeError, OSError) as e:
        return f"SCHED_OTHER ({type(e).__name__}: no real-time priority)"
    return f"SCHED_FIFO {REALTIME_PRIORITY}"


def pin_cpu(cpu: Optional[int]) -> None:
    """Pins this process to core ``cpu`` (None: leaves it where the kernel puts it), so
    that the robot and the controller on one machine do not take each other's core
    between their ticks; a core it may not use is one line that says so."""
    if cpu is None:
        return
    try:
        os.sched_setaffinity(0, {cpu})
    except (OSError, ValueError) as e:
        raise ScenarioError(f"--cpu {cpu}: {e} (this process may use cores "
                            f"{', '.join(map(str, sorted(os.sched_getaffinity(0))))})") from None


_interrupted = threading.Event()


@contextlib.contextmanager
def deferred_interrupts():
    """Within it, Ctrl-C (SIGINT) only sets a flag, raised as KeyboardInterrupt where the
    loop calls ``check_interrupt``: raised inside a Python callback that C++ called (an
    LCM handler, a system's update), it can be lost on its way out."""
    _interrupted.clear()
    previous = signal.signal(signal.SIGINT, lambda *_: _interrupted.set())
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


def check_interrupt() -> None:
    if _interrupted.is_set():
        raise KeyboardInterrupt


def check_url(url: str) -> None:
    """Refuses, in one line, an LCM URL that LCM itself would only complain about on
    stderr and then run deaf on: ``udpm://`` needs an IPv4 multicast group, a port and a
    whole ttl; ``memq://`` (one process) is taken as it is."""
    parsed = urllib.parse.urlsplit(url)
    if parsed.scheme == "memq":
        return
    if parsed.scheme != "udpm":
        raise ScenarioError(f"--lcm {url}: not an LCM URL (udpm://GROUP:PORT?ttl=N, or memq://)")
    try:
        group, port = ipaddress.IPv4Address(parsed.hostname or ""), parsed.port
        options = urllib.parse.parse_qs(parsed.query, strict_parsing=bool(parsed.query))
    except ValueError as e:
        raise ScenarioError(f"--lcm {url}: {e}") from None
    if not group.is_multicast:
        raise ScenarioError(f"--lcm {url}: {group} is not a multicast group (224.0.0.0/4)")
    if not port:
        raise ScenarioError(f"--lcm {url}: no port (udpm://{group}:PORT)")
    ttl = options.get("ttl", ["0"])
    if set(options) - {"ttl", "recv_buf_size"} or len(ttl) != 1 or not ttl[0].isdigit():
        raise ScenarioError(f"--lcm {url}: options must be ttl=N (and recv_buf_size=BYTES)")


def open_bus(url: str) -> DrakeLcm:
    """DrakeLcm on ``url``, or one line that says the URL is bad."""
    check_url(url)
    try:
        return DrakeLcm(url)
    except RuntimeError as e:
        raise ScenarioError(f"--lcm {url}: {' '.join(str(e).split())}") from None


class Link:
    """Sends one channel's messages on the bus: from message ``faults.from_message``
    on, each is dropped with probability ``faults.loss`` and otherwise sent
    ``faults.delay_ms`` after it was handed over.

    ``send(data, now)`` hands a message over at wall time ``now`` (s, perf_counter);
    ``flush(now)`` sends those that are due. Counts: ``sent``, ``dropped``.
    """

    def __init__(self, bus: DrakeLcm, channel: str, faults: ChannelFaults, seed: int, index: int):
        self._bus, self.channel = bus, channel
        self._faults = faults
        self._handed = 0
        self._rng = np.random.default_rng([seed, index])
        self._queue = collections.deque()
        self.sent = self.dropped = 0
        self.last = None  # the last message handed over

    def send(self, data: bytes, now: float) -> None:
        self.last = data
        faulty = self._handed >= self._faults.from_message
        self._handed += 1
        if faulty and self._faults.loss and self._rng.random() < self._faults.loss:
            self.dropped += 1
            return
        self._queue.append((now + (self._faults.delay_ms * 1e-3 if faulty else 0.0), data))
        self.flush(now)

    def drain(self) -> None:
        """Sends what is still delayed, each when it is due: the link's tail is not lost."""
        while self._queue:
            time.sleep(max(0.0, self._queue[0][0] - time.perf_counter()))
            self.flush(time.perf_counter())

    def flush(self, now: float) -> None:
        while self._queue and self._queue[0][0] <= now:
            self._bus.Publish(self.channel, self._queue.popleft()[1])
            self.sent += 1


def wall_utime() -> int:
    """Now on the wall clock, in us since the epoch: how Drake's Franka driver stamps."""
    return time.time_ns() // 1000


def restamped(data: bytes, utime: int) -> bytes:
    """An encoded ``lcmt_panda_status`` or ``lcmt_panda_command`` with its ``utime`` set
    (us): the first field, a big-endian int64 after LCM's 8-byte fingerprint. Written in
    place of a decode and an encode, which cost 25 times as much, in every tick."""
    stamped = bytearray(data)
    struct.pack_into(">q", stamped, 8, utime)
    return bytes(stamped)


def percentiles_ms(values) -> dict:
    """p50 and p99 (ms) of durations in s, or None for none."""
    values = np.asarray(values, dtype=float)
    if not values.size:
        return {"p50": None, "p99": None}
    return {"p50": float(np.percentile(values, 50) * 1e3), "p99": float(np.percentile(values, 99) * 1e3)}
