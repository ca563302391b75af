"""Stage 4 for a link with delays: the compare-add against the wrench still in flight."""

import dataclasses
from typing import ClassVar

from rmfc.systems.stages.force_convergent_estimator import ForceConvergent, ForceConvergentEstimator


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
        super().__init__(servo_period, sensor_period, N, initial_F_S_applied, gain, compute_offset)
        self._F_rep = self.DeclareVectorInputPort("F_S_reported", 6)
        self._share = self.DeclareVectorInputPort("sensor_share", 36)

    def _compare_add(self, context, discrete_state):
        F_aw = discrete_state.get_mutable_value()  # the update starts from the held F_aw
        in_flight = F_aw - self._F_rep.Eval(context)
        predicted = self._observed(context) + self._share.Eval(context).reshape(6, 6) @ in_flight
        F_aw += self.step.gain * (self._F_mw.Eval(context) - predicted)


@dataclasses.dataclass
class DelayTolerant(ForceConvergent):
    """The compare-add against the wrench in flight (docs/algorithm.md, section 20)."""

    block: ClassVar[type] = DelayTolerantEstimator
