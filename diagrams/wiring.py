"""The controller's wiring from its blocks' declarations (``rmfc.diagrams.slots``).

Each block is added with its slot's contract: it reads a named signal at each input it
has (the input's name, or the contract's ``fed_by``) and provides one at each required
output (its name, or ``provides``). A signal is an output port, a controller input
(``CONTROLLER_INPUTS``, exported) or, until a block provides it, its default
(``SIGNAL_DEFAULTS``). ``connect`` connects every read once all blocks are in, so a
feature that stands in front of a signal only provides it: nothing asks which blocks
are there to rewire them.
"""

from __future__ import annotations

from rmfc.diagrams.controller_ports import CONTROLLER_INPUTS
from rmfc.diagrams.slots import SIGNAL_DEFAULTS, BlockError, BlockName, Slot


class Wiring:
    """The signals of one controller Diagram being built in ``builder``, and their readers."""

    def __init__(self, builder):
        self.builder = builder
        self._provided = {}  # signal -> (output port, why: who provides it, for errors)
        self._reads = []  # (input port, signal, optional, (slot, block) or None)

    def provide(self, signal: str, port, why: str = "") -> None:
        """``port`` is ``signal`` from now on (a controller input is never provided)."""
        if signal in CONTROLLER_INPUTS:
            raise ValueError(f"{signal!r} is a controller input, not a block's signal")
        self._provided[signal] = (port, why)

    def read(self, port, signal: str, optional: bool = False, who=None) -> None:
        """``port`` reads ``signal``; an optional read is left out while nothing provides it."""
        self._reads.append((port, signal, optional, who))

    def add(self, name: str, slot: Slot, block, why: str = "") -> None:
        """``block`` (named ``name``) with the contract ``slot``: its reads and what it
        provides (``why``: who it is, in a refusal)."""
        for port_name in slot.inputs:
            self.read(block.GetInputPort(port_name), slot.fed_by.get(port_name, port_name))
        for port_name in slot.optional_inputs:
            if block.HasInputPort(port_name):
                self.read(block.GetInputPort(port_name), slot.fed_by.get(port_name, port_name), True, (name, block))
        for port_name in slot.required_when_fed:
            if not block.HasInputPort(port_name):
                self._reads.append((None, slot.fed_by.get(port_name, port_name), True, (name, block, port_name)))
        for port_name in slot.outputs:
            self.provide(slot.provides.get(port_name, port_name), block.GetOutputPort(port_name), why)

    def source(self, signal: str):
        """The output port of ``signal``, the controller input it is (its name), or None."""
        while signal not in self._provided:
            if signal in CONTROLLER_INPUTS:
                return signal
            if signal not in SIGNAL_DEFAULTS:
                return None
            signal = SIGNAL_DEFAULTS[signal]
        return self._provided[signal][0]

    def is_read(self, signal: str) -> bool:
        """Whether an input of a block added so far reads ``signal``."""
        return any(port is not None and s == signal for port, s, _, _ in self._reads)

    def connect(self) -> dict:
        """Connects every read; returns controller input -> the ports that read it."""
        readers = {}
        for port, signal, optional, who in self._reads:
            source = self.source(signal)
            if port is None:  # a block lacks an input it must have once its signal is provided
                if source is not None and not isinstance(source, str):
                    name, block, port_name = who
                    why = self._why(signal)
                    raise BlockError(f"blocks[{name!r}] ({BlockName(block)}): {why} feeds its {port_name!r}, which it lacks")
            elif isinstance(source, str):
                readers.setdefault(source, []).append(port)
            elif source is not None:
                self.builder.Connect(source, port)
            elif not optional:
                raise BlockError(f"{port.get_name()!r} reads {signal!r}, which nothing provides")
        return readers

    def _why(self, signal: str) -> str:
        while signal not in self._provided:
            signal = SIGNAL_DEFAULTS[signal]
        return self._provided[signal][1]
