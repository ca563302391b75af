"""The force loop's view of two delayed channels: the wrench and the status of one instant."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem


class AlignSamples:
    """The aligner's step and instants, framework apart: files the newest sample of each
    channel and pairs both at the newer stamp both have reached, every ``period`` at
    ``offset`` (``SampleAligner`` gives the rule, the arguments and units).

    ``initial`` holds the state at the start: the wrench history, the status history
    (flat [stamp, sample] rows, oldest first), then the paired outputs (``PAIRED``).
    """

    #: The paired outputs, in the order of the step's third result.
    PAIRED = ("F_S_measured", "estimated_state", "actuation_reported_aligned", "loop_age")

    def __init__(self, period: float, offset: float, depth: int, x0, tau0, F0):
        x0, tau0, F0 = (np.asarray(v, dtype=float) for v in (x0, tau0, F0))
        self.period, self.offset, self._split = period, offset, len(x0)
        # The start values stand before any stamp, so that the first sample is filed.
        self.initial = (np.tile(np.r_[-1.0, F0], depth), np.tile(np.r_[-1.0, x0, tau0], depth),
                        (F0, x0, tau0, np.zeros(1)))
        self._widths = (7, 1 + len(x0) + len(tau0))

    @staticmethod
    def _filed(history: np.ndarray, width: int, stamp: float, *sample) -> np.ndarray:
        """The rows of the (flat) history with (stamp, the sample's parts) as its newest
        row, unless already filed: one concatenation, the cheapest copy numpy has."""
        if stamp <= history[-width]:
            return history.reshape(-1, width)
        return np.concatenate((history[width:], (stamp,), *sample)).reshape(-1, width)

    @staticmethod
    def _at(rows: np.ndarray, stamp: float) -> np.ndarray:
        """The newest row at or before ``stamp`` (the oldest one if none is). The stamps
        only grow, so the newest row is looked at first: it is the answer at most ticks."""
        key = stamp + 1e-9
        if rows[-1, 0] <= key:
            return rows[-1, 1:]
        i = rows[:, 0].searchsorted(key, side="right") - 1
        return rows[max(i, 0), 1:]

    def __call__(self, wrenches, statuses, wrench_time: float, wrench, state_time: float, x, tau, t: float):
        """(wrench history, status history, paired outputs) after filing, at time ``t``."""
        (width_w, width_s), split = self._widths, self._split
        wrenches = self._filed(wrenches, width_w, wrench_time, wrench)
        statuses = self._filed(statuses, width_s, state_time, x, tau)
        stamp = min(wrenches[-1, 0], statuses[-1, 0])
        age = max(0.0, t - self.offset - stamp)
        status = self._at(statuses, stamp)
        paired = (self._at(wrenches, stamp), status[:split], status[split:], [age])
        return wrenches.ravel(), statuses.ravel(), paired


class SampleAligner(LeafSystem):
    """Pairs the wrist sensor's sample with the status (state and reported torques) of the
    same instant, when the two arrive over channels with different delays.

    .. pydrake_system::

        name: SampleAligner
        input_ports:
        - wrist_wrench
        - wrench_time
        - estimated_state
        - actuation_reported
        - state_time
        output_ports:
        - F_S_measured
        - estimated_state
        - actuation_reported_aligned
        - loop_age

    Every ``period`` (at ``offset``) it files the newest sample of each channel under its
    stamp (s, the robot's clock), keeping the last ``depth`` of each, and outputs both
    channels at the newer stamp both have reached, ``min(wrench_time, state_time)``: a
    wrench sample read against the torques of a later instant would count those torques
    twice. A stamp one channel lost is replaced by its newest sample before it.
    ``loop_age`` is how old that instant is (s, whole ticks) at the update: the part of
    the loop's delay that the stamps show. The histories are discrete state, one group per
    channel: [stamp, sample] rows, oldest first. Each output is latched in a group of its
    own, set at the update. The arithmetic and instants are ``step`` (``AlignSamples``,
    whose arguments it takes).

    Args:
        period: dS (s), the samples' period.
        offset: when (s) in each period it files: after the samples arrive, before the
            compare-add.
        depth: samples kept per channel (the largest delay between them it can pair, in
            ticks).
        x0: [q; v] at the start (2n); tau0 the torques reported then (n); F0 the wrench
            read then (6).
    """

    def __init__(self, period: float, offset: float, depth: int, x0, tau0, F0):
        super().__init__()
        self.step = AlignSamples(period, offset, depth, x0, tau0, F0)
        wrenches, statuses, paired = self.step.initial
        x0, tau0 = paired[1:3]
        self._wrench = self.DeclareVectorInputPort("wrist_wrench", 6)
        self._wrench_time = self.DeclareVectorInputPort("wrench_time", 1)
        self._state = self.DeclareVectorInputPort("estimated_state", len(x0))
        self._tau = self.DeclareVectorInputPort("actuation_reported", len(tau0))
        self._state_time = self.DeclareVectorInputPort("state_time", 1)
        self._wrenches = self.DeclareDiscreteState(BasicVector(wrenches))
        self._statuses = self.DeclareDiscreteState(BasicVector(statuses))
        self._paired = []
        for name, value in zip(AlignSamples.PAIRED, paired):  # each output latched in its own group
            group = self.DeclareDiscreteState(BasicVector(value))
            self._paired.append(group)
            self.DeclareVectorOutputPort(name, len(value), self._latched(group), {self.discrete_state_ticket(group)})
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._file)

    def _latched(self, group: int):
        def calc(context, output):
            output.SetFromVector(context.get_discrete_state(group).value())
        return calc

    def _file(self, context, discrete_state):
        wrenches, statuses, paired = self.step(
            context.get_discrete_state(self._wrenches).value(), context.get_discrete_state(self._statuses).value(),
            self._wrench_time.Eval(context)[0], self._wrench.Eval(context),
            self._state_time.Eval(context)[0], self._state.Eval(context), self._tau.Eval(context),
            context.get_time(),
        )
        discrete_state.get_mutable_vector(self._wrenches).set_value(wrenches)
        discrete_state.get_mutable_vector(self._statuses).set_value(statuses)
        for group, value in zip(self._paired, paired):
            discrete_state.get_mutable_vector(group).set_value(value)
