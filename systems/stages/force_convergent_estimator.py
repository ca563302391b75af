"""Stage 4: the force-convergent estimator (docs/algorithm.md, section 5;
the paper's eq. 17, algorithm step 9)."""

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.schema import ByTag, param


class ForceCompareAdd:
    """Stage 4's arithmetic and instants, framework apart: FORCE-COMPARE-ADD
    ``F_aw <- F_aw + gain (F_mw - F_o)`` with ``F_o = F_measured - F_gw``, run every
    ``period`` at each of ``offsets`` (``ForceConvergentEstimator`` gives the units).

    Args: as ``ForceConvergentEstimator``'s; ``initial`` is F_aw(0), ``gain`` the add
    step's gain, ``period`` the servo period, ``offsets`` the N instants into it.
    """

    def __init__(self, servo_period: float, sensor_period: float, N: int, initial_F_S_applied,
                 gain: float = 1.0, compute_offset: float = 1e-5):
        steps = round(servo_period / sensor_period)
        if not 1 <= N <= steps:
            raise ValueError(f"N = {N} must be in 1..{steps} (servo_period / sensor_period)")
        self.period, self.gain = servo_period, gain
        self.offsets = tuple(compute_offset + i * sensor_period for i in range(N))
        self.initial = np.asarray(initial_F_S_applied, float)

    @staticmethod
    def observed(F_measured, F_gravity) -> np.ndarray:
        """F_o, the net wrench that accelerates the load."""
        return F_measured - F_gravity

    def __call__(self, F_aw, F_mw, F_o) -> np.ndarray:
        """The next F_aw."""
        return F_aw + self.gain * (F_mw - F_o)


class ForceConvergentEstimator(LeafSystem):
    """Adjusts the applied wrist wrench until the observed one equals the desired one.

    .. pydrake_system::

        name: ForceConvergentEstimator
        input_ports:
        - F_S_desired
        - F_S_measured
        - F_S_gravity
        output_ports:
        - F_S_applied
        - F_S_observed

    FORCE-COMPARE-ADD: ``F_aw <- F_aw + gain (F_mw - F_o)`` with the observed net wrench
    ``F_o = F_S_measured - F_S_gravity``. ``N`` steps per servo period, step i at
    ``i * sensor_period + compute_offset`` into the period, each on a fresh sensor
    sample; between steps F_aw is held. F_aw is discrete state: it persists across
    servo periods and carries the learned compensation of the arm's own gravity,
    inertia and friction. All wrenches are [moment; force] about S, in S (N m, N).
    The arithmetic and instants are ``step`` (``ForceCompareAdd``).

    Args:
        servo_period: dt (s).
        sensor_period: dS (s); ``servo_period`` is a multiple of it.
        N: compare-add steps per servo period, 1 <= N <= dt/dS.
        initial_F_S_applied: F_aw(0), the paper's F_gw at the initial pose, shape (6,).
        gain: gain of the add step (1 in the paper).
        compute_offset: delay (s) from the sample instant to the compare-add; a value
            below the plant's time step means the new torque acts from the next step.
    """

    def __init__(
        self,
        servo_period: float,
        sensor_period: float,
        N: int,
        initial_F_S_applied,
        gain: float = 1.0,
        compute_offset: float = 1e-5,
    ):
        super().__init__()
        self._declare(ForceCompareAdd(servo_period, sensor_period, N, initial_F_S_applied, gain, compute_offset))

    def _declare(self, step: ForceCompareAdd):
        """The ports, F_aw and the compare-adds of ``step``: a subclass's step, of its own
        arguments, after ``LeafSystem.__init__``."""
        self.step = step
        self._F_mw = self.DeclareVectorInputPort("F_S_desired", 6)
        self._F_meas = self.DeclareVectorInputPort("F_S_measured", 6)
        self._F_gw = self.DeclareVectorInputPort("F_S_gravity", 6)
        state = self.DeclareDiscreteState(BasicVector(self.step.initial))
        for offset in self.step.offsets:
            self.DeclarePeriodicDiscreteUpdateEvent(self.step.period, offset, self._compare_add)
        self.DeclareStateOutputPort("F_S_applied", state)
        self.DeclareVectorOutputPort(
            "F_S_observed", 6, self._calc_observed, {self.all_input_ports_ticket()}
        )

    def _observed(self, context) -> np.ndarray:
        return self.step.observed(self._F_meas.Eval(context), self._F_gw.Eval(context))

    def _calc_observed(self, context, output):
        output.SetFromVector(self._observed(context))

    def _compare_add(self, context, discrete_state):
        # The update starts from the held F_aw.
        discrete_state.set_value(self.step(discrete_state.value(), self._F_mw.Eval(context), self._observed(context)))


@dataclasses.dataclass
class ForceConvergent(ByTag):
    """The paper's force-convergent compare-add: F_aw += g (F_mw - F_o)."""

    block: ClassVar[type] = ForceConvergentEstimator
    add_gain: float = param(1.0, "g, the compare-add's gain (not in the paper)", "", 0, 2, low_open=True, high_open=True)

    def build(self, a) -> ForceConvergentEstimator:
        """The block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``)."""
        ctrl = a.controller
        return self.block(ctrl.servo_period, a.sensor_period, ctrl.N, a.initial_F_S_gravity,
                          self.add_gain, compute_offset=a.compute_offset)
