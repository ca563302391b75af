"""A link's delay in one process: a sampled signal handed on whole ticks later."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem


class TickDelay(LeafSystem):
    """Samples its input every ``period`` (at ``offset`` into each period) and outputs
    the sample taken ``ticks`` periods earlier, as a link that delays each message by
    ``ticks`` whole sensor ticks does.

    .. pydrake_system::

        name: TickDelay
        input_ports:
        - <name>
        output_ports:
        - <name>_delayed

    Until ``ticks`` samples have been taken the output is ``initial_value``: what the
    receiver held before the first message arrived. The samples are discrete state,
    oldest (the output) first: the ``ticks`` in flight and the one handed on.

    Args:
        name: the delayed signal's name, e.g. ``actuation``; it names both ports.
        size: the signal's size.
        period: the tick (s), the sensor's sample period dS.
        offset: when (s) in each period the sample is taken: after whatever the input
            reads was updated at that instant.
        ticks: the delay, in whole periods (>= 1).
        initial_value: the output before the first delayed sample arrives, shape (size,).
    """

    def __init__(self, name: str, size: int, period: float, offset: float, ticks: int, initial_value):
        super().__init__()
        if ticks < 1:
            raise ValueError(f"TickDelay {name}: ticks = {ticks} must be >= 1")
        self._input = self.DeclareVectorInputPort(name, size)
        initial_value = np.asarray(initial_value, dtype=float)
        self._in_flight = self.DeclareDiscreteState(BasicVector(np.tile(initial_value, ticks + 1)))
        self._size = size
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._shift)
        self.DeclareVectorOutputPort(f"{name}_delayed", size, self._calc, {self.xd_ticket()})

    def _shift(self, context, discrete_state):
        held = context.get_discrete_state(self._in_flight).value()
        discrete_state.get_mutable_vector(self._in_flight).set_value(
            np.concatenate([held[self._size:], self._input.Eval(context)])
        )

    def _calc(self, context, output):
        output.SetFromVector(context.get_discrete_state(self._in_flight).value()[: self._size])
