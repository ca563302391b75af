"""Many signals, one logger: named output ports, side by side, in one VectorLogSink."""

from __future__ import annotations

import numpy as np
from pydrake.systems.primitives import LogVectorOutput, Multiplexer

SIGNALS = "logged_signals"  # the Multiplexer that puts the signals side by side
SIGNALS_LOG = "signals_log"  # the VectorLogSink of its output


def LogSignals(builder, ports: list, period: float) -> None:
    """Logs the output ports ``ports`` every ``period`` s, through a Multiplexer named
    ``logged_signals`` into one VectorLogSink named ``signals_log``; ``LoggedSignals``
    reads each back by its port's name.

    One logger rather than one per signal: the simulator visits every logger's event
    at each of its steps (5.5 per sample in the paper's run), and five more loggers
    cost that run 4.4 % more instructions. The Multiplexer copies in C++ when the
    logger samples.
    """
    names = [port.get_name() for port in ports]
    if len(set(names)) < len(names):
        raise ValueError(f"LogSignals: two logged ports share a name: {names}")
    mux = builder.AddNamedSystem(SIGNALS, Multiplexer([port.size() for port in ports]))
    for i, port in enumerate(ports):
        builder.Connect(port, mux.get_input_port(i))
    LogVectorOutput(mux.get_output_port(), builder, period).set_name(SIGNALS_LOG)


def LoggedSignals(diagram, context) -> tuple:
    """(sample times (k,), {port name: data (size, k)}) of the signals that
    ``LogSignals`` logged in ``diagram``; ``context`` is the simulator's root context
    (of ``diagram`` or of a Diagram that holds it)."""
    mux = diagram.GetSubsystemByName(SIGNALS)
    sources = {
        int(index): system.get_output_port(int(output)).get_name()
        for (sink, index), (system, output) in diagram.connection_map().items()
        if sink.get_name() == SIGNALS
    }
    log = diagram.GetSubsystemByName(SIGNALS_LOG).FindLog(context)
    ends = np.cumsum([mux.get_input_port(i).size() for i in range(mux.num_input_ports())])
    rows = np.split(log.data(), ends[:-1])
    return log.sample_times(), {sources[i]: data for i, data in enumerate(rows)}
