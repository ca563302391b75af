"""The LCM side of the application: the bus, and each process's sending links with their faults."""

from __future__ import annotations

import collections
import dataclasses
import math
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
    return faults


def open_bus(url: str) -> DrakeLcm:
    """DrakeLcm on ``url``, or one line that says the URL is bad."""
    try:
        return DrakeLcm(url)
    except RuntimeError as e:
        raise ScenarioError(f"--lcm {url}: {' '.join(str(e).split())}") from None


class Link:
    """Sends one channel's messages on the bus: each is dropped with probability
    ``faults.loss`` and otherwise sent ``faults.delay_ms`` after it was handed over.

    ``send(data, now)`` hands a message over at wall time ``now`` (s, perf_counter);
    ``flush(now)`` sends those that are due. Counts: ``sent``, ``dropped``.
    """

    def __init__(self, bus: DrakeLcm, channel: str, faults: ChannelFaults, seed: int, index: int):
        self._bus, self.channel = bus, channel
        self._loss, self._delay = faults.loss, faults.delay_ms * 1e-3
        self._rng = np.random.default_rng([seed, index])
        self._queue = collections.deque()
        self.sent = self.dropped = 0

    def send(self, data: bytes, now: float) -> None:
        if self._loss and self._rng.random() < self._loss:
            self.dropped += 1
            return
        self._queue.append((now + self._delay, data))
        self.flush(now)

    def flush(self, now: float) -> None:
        while self._queue and self._queue[0][0] <= now:
            self._bus.Publish(self.channel, self._queue.popleft()[1])
            self.sent += 1


def percentiles_ms(values) -> dict:
    """p50 and p99 (ms) of durations in s, or None for none."""
    values = np.asarray(values, dtype=float)
    if not values.size:
        return {"p50": None, "p99": None}
    return {"p50": float(np.percentile(values, 50) * 1e3), "p99": float(np.percentile(values, 99) * 1e3)}
