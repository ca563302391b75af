"""Stage 4 for a link with delays: the compare-add against the wrench still in flight."""

import dataclasses
from typing import ClassVar

import numpy as np

from rmfc.leaf_system import LeafSystem
from rmfc.systems.stages.force_convergent_estimator import ForceCompareAdd, ForceConvergent, ForceConvergentEstimator


class InFlightCompareAdd(ForceCompareAdd):
    """The compare-add against the wrench in flight, framework apart
    (``DelayTolerantEstimator`` gives the rule, the arguments and units)."""

    def __call__(self, F_aw, F_mw, F_o, F_rep, sensor_share) -> np.ndarray:
        """The next F_aw, for the reported wrench and the sensor's share (36, row-major)."""
        in_flight = F_aw - F_rep
        predicted = F_o + sensor_share.reshape(6, 6) @ in_flight
        return F_aw + self.gain * (F_mw - predicted)


class DelayTolerantEstimator(ForceConvergentEstimator):
    """The force-convergent estimator, comparing against what the sensor will read once
    the wrench it sent has all acted: a Smith predictor on the compare-add
    (docs/algorithm.md, section 20).

    .. pydrake_system::

        name: DelayTolerantEstimator
        input_ports:
        - F_S_desired
        - F_S_measured
        - F_S_gravity
        - F_S_reported
        - sensor_share
        output_ports:
        - F_S_applied
        - F_S_observed

    ``F_aw <- F_aw + gain (F_mw - F_o - S (F_aw - F_rep))``. ``F_rep`` is the wrench the
    robot reports it applied up to the sensor sample being compared, so ``F_aw - F_rep``
    is what was commanded since and has not yet shown in the reading; ``S``
    (``sensor_share``, 6 x 6 row-major) is the share of a wrench at S that the sensor
    reads. With no delay ``F_rep = F_aw`` and this is the paper's compare-add; with a
    loop delay of d ticks and S right, the mismatch still shrinks by ``1 - gain S`` per
    step instead of circling a loop d + 1 ticks long. A hold or a clamp on the robot
    side is in ``F_rep``: the estimate does not wind up while the robot holds, and
    resumes where the reading says. Wrenches are [moment; force] about S, in S (N m, N).
    The arithmetic is ``step`` (``InFlightCompareAdd``).

    Args:
        servo_period: dt (s).
        sensor_period: dS (s); ``servo_period`` is a multiple of it.
        N: compare-add steps per servo period, 1 <= N <= dt/dS.
        initial_F_S_applied: F_aw(0), F_gw at the initial pose, shape (6,).
        gain: gain of the add step.
        compute_offset: delay (s) from the sample instant to the compare-add.
    """

    def __init__(self, servo_period: float, sensor_period: float, N: int, initial_F_S_applied,
                 gain: float = 1.0, compute_offset: float = 1e-5):
        LeafSystem.__init__(self)  # the base's ports and events, for this step
        self._declare(InFlightCompareAdd(servo_period, sensor_period, N, initial_F_S_applied, gain, compute_offset))
        self._F_rep = self.DeclareVectorInputPort("F_S_reported", 6)
        self._share = self.DeclareVectorInputPort("sensor_share", 36)

    def _compare_add(self, context, discrete_state):
        # The update starts from the held F_aw.
        discrete_state.set_value(self.step(discrete_state.value(), self._F_mw.Eval(context), self._observed(context),
                                           self._F_rep.Eval(context), self._share.Eval(context)))


@dataclasses.dataclass
class DelayTolerant(ForceConvergent):
    """The compare-add against the wrench in flight (docs/algorithm.md, section 20)."""

    block: ClassVar[type] = DelayTolerantEstimator
