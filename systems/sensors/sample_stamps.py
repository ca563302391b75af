"""The stamps of the samples a station hands on: what a status's and a wrench's utime say."""

from __future__ import annotations

import math

from rmfc.leaf_system import LeafSystem


class SampleStamps(LeafSystem):
    """The sample instant (s) of the state and of the wrench that the station's outputs
    hold, each ``ticks`` sensor ticks late: as a robot stamps its messages with the
    instant they sampled, whatever the link adds after.

    .. pydrake_system::

        name: SampleStamps
        input_ports: []
        output_ports:
        - state_time
        - wrench_time

    A pure function of time, no state: the newest instant k ``period`` whose sample has
    been handed on by t, ``(floor((t - offset) / period) - ticks) period``, with ``offset``
    the delay's own sampling offset (0 without a delay). It is negative while a delay
    still holds its initial value, so that the real sample of instant 0 is newer.

    Args:
        period: dS (s).
        state_ticks, wrench_ticks: each channel's delay in whole ticks.
        offset: when (s) in each period a delayed sample is handed on.
    """

    def __init__(self, period: float, state_ticks: int, wrench_ticks: int, offset: float):
        super().__init__()
        self._period = period
        for name, ticks in (("state_time", state_ticks), ("wrench_time", wrench_ticks)):
            self.DeclareVectorOutputPort(name, 1, self._stamp(ticks, offset if ticks else 0.0),
                                         {self.time_ticket()})

    def _stamp(self, ticks: int, offset: float):
        def calc(context, output):
            k = math.floor((context.get_time() - offset) / self._period + 1e-9)
            output.SetAtIndex(0, (k - ticks) * self._period)
        return calc
