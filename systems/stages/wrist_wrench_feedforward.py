"""Ablation of stage 4: apply the desired wrench open loop, with no force loop."""

import dataclasses
from typing import ClassVar

import numpy as np

from rmfc.leaf_system import LeafSystem
from rmfc.schema import ByTag
from rmfc.systems.stages.force_convergent_estimator import ForceCompareAdd


class OpenLoopStep:
    """The open loop's arithmetic, framework apart: F_aw of F_mw and F_gw, no state and no
    instants (``WristWrenchFeedforward`` gives the units)."""

    def __init__(self, gravity_gain: float):
        self.gravity_gain = gravity_gain

    def applied(self, F_mw, F_gw) -> np.ndarray:
        """F_aw = F_mw + gravity_gain F_gw."""
        return F_mw + self.gravity_gain * F_gw

    #: F_o, reported for comparison only: as the force-convergent estimator's.
    observed = staticmethod(ForceCompareAdd.observed)


class WristWrenchFeedforward(LeafSystem):
    """``F_S_applied = F_mw + gravity_gain F_gw``: the estimator's ports, no compare-add.

    .. pydrake_system::

        name: WristWrenchFeedforward
        input_ports:
        - F_S_desired
        - F_S_measured
        - F_S_gravity
        output_ports:
        - F_S_applied
        - F_S_observed

    With ``gravity_gain = 1`` the load's weight is compensated from the model
    (``feedforward``); with 0 the servo's wrench is applied alone (``none``). Nothing
    learns the arm's own gravity or inertia. ``F_S_observed = F_S_measured -
    F_S_gravity`` is reported for comparison only. Wrenches are [moment; force] about S
    in S (N m, N).

    Args:
        gravity_gain: 1 to add F_gw, 0 to leave it out.

    The arithmetic is ``step`` (``OpenLoopStep``).
    """

    def __init__(self, gravity_gain: float):
        super().__init__()
        self.step = OpenLoopStep(gravity_gain)
        self._F_mw = self.DeclareVectorInputPort("F_S_desired", 6)
        self._F_meas = self.DeclareVectorInputPort("F_S_measured", 6)
        self._F_gw = self.DeclareVectorInputPort("F_S_gravity", 6)
        inputs = {self.all_input_ports_ticket()}
        self.DeclareVectorOutputPort("F_S_applied", 6, self._calc_applied, inputs)
        self.DeclareVectorOutputPort("F_S_observed", 6, self._calc_observed, inputs)

    def _calc_applied(self, context, output):
        output.SetFromVector(self.step.applied(self._F_mw.Eval(context), self._F_gw.Eval(context)))

    def _calc_observed(self, context, output):
        output.SetFromVector(self.step.observed(self._F_meas.Eval(context), self._F_gw.Eval(context)))


class _OpenLoop(ByTag):
    """The configs of this block, which differ in their ``gravity_gain`` only."""

    block: ClassVar[type] = WristWrenchFeedforward
    gravity_gain: ClassVar[float]

    def build(self, a) -> WristWrenchFeedforward:
        """The block (it needs nothing from ``a``)."""
        return WristWrenchFeedforward(self.gravity_gain)


@dataclasses.dataclass
class Feedforward(_OpenLoop):
    """F_aw = F_mw + F_gw: no compare-add (an ablation)."""

    gravity_gain: ClassVar[float] = 1.0


@dataclasses.dataclass
class NoEstimator(_OpenLoop):
    """F_aw = F_mw: neither gravity nor compare-add (an ablation)."""

    gravity_gain: ClassVar[float] = 0.0
