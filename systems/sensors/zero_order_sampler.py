"""The sampler: a zero-order hold of a vector signal with a given initial value."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.systems.framework import BasicVector
from pydrake.systems.primitives import LinearSystem

from rmfc.leaf_system import LeafSystem


def SampleAndHold(period: float, initial_value) -> LinearSystem:
    """ZeroOrderSampler at offset 0, in C++: Drake's discrete LinearSystem
    ``x[k+1] = u[k]``, ``y = x``, with ``initial_value`` as its default state.

    A Python sampler costs a callback at every sample; this one none. Ports ``u0``
    (input) and ``y0`` (output); period in s, ``initial_value`` shape (size,).
    """
    initial_value = np.asarray(initial_value, dtype=float)
    zero, one = np.zeros((len(initial_value),) * 2), np.eye(len(initial_value))
    hold = LinearSystem(zero, one, one, zero, period)
    hold.configure_default_state(initial_value)
    return hold


@dataclasses.dataclass(frozen=True)
class Sampling:
    """A sampler's instants, every ``period`` (s) from ``offset`` (s), and the value it
    holds before the first: its step is only to hold its input from each instant on."""

    period: float
    offset: float
    initial_value: np.ndarray


class ZeroOrderSampler(LeafSystem):
    """Samples its input every ``period`` seconds (from t = ``offset``) and holds it.

    .. pydrake_system::

        name: ZeroOrderSampler
        input_ports:
        - <input_name>
        output_ports:
        - <output_name>

    ``SampleAndHold`` is the same at offset 0, in C++. Unlike Drake's ZeroOrderHold,
    the held value before the first sample is
    ``initial_value`` rather than zero, so that a default context is already
    consistent with the plant's initial state (an encoder reading q = 0 would
    command garbage torques during the first plant step). Its instants and first value
    are ``step`` (``Sampling``).

    Args:
        period: sample period (s).
        initial_value: the held value until the first sample, shape (size,).
        input_name, output_name: port names, e.g. ``measured_state`` and
            ``estimated_state`` for the joint encoders.
        offset: time (s) of the first sample. A sampler that reads another held
            signal updating at the same instants sees its previous value unless this
            is a small positive delay.
    """

    def __init__(
        self, period: float, initial_value, input_name: str, output_name: str, offset: float = 0.0
    ):
        super().__init__()
        self.step = Sampling(period, offset, np.asarray(initial_value, dtype=float))
        self._input = self.DeclareVectorInputPort(input_name, len(self.step.initial_value))
        state = self.DeclareDiscreteState(BasicVector(self.step.initial_value))
        self.DeclarePeriodicDiscreteUpdateEvent(self.step.period, self.step.offset, self._sample)
        self.DeclareStateOutputPort(output_name, state)

    def _sample(self, context, discrete_state):
        discrete_state.set_value(self._input.Eval(context))
