"""Paul's straight-line Cartesian trajectory of the control point (spec, Trajectory)."""

from __future__ import annotations

import math

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from rmfc.paul import PaulPath


class PaulTrajectorySource(LeafSystem):
    """Desired pose, twist and acceleration of the control point C, sampled.

    .. pydrake_system::

        name: PaulTrajectorySource
        output_ports:
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired

    The outputs are the path evaluated at the latest servo tick ``k * period <= t``,
    so that the servo sees the desired motion at the instant its encoders were
    sampled. This is a pure function of time: the source has no state.

    Args:
        path: the drive-transform path through the set points (rmfc.paul.PaulPath).
        period: servo period (s); the outputs change only at its multiples.

    Outputs: ``X_WC_desired`` (RigidTransform), ``V_WC_desired`` = [w; v] of C in W,
    ``A_WC_desired`` = its time derivative in W (6-vectors, rad/s, m/s, rad/s^2, m/s^2).
    """

    def __init__(self, path: PaulPath, period: float):
        super().__init__()
        self._path = path
        self._period = period
        self._memo = (None, None)  # (tick, path sample): a cache, never state
        self.path = path
        self.DeclareAbstractOutputPort(
            "X_WC_desired", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose
        )
        self.DeclareVectorOutputPort("V_WC_desired", 6, self._calc_velocity)
        self.DeclareVectorOutputPort("A_WC_desired", 6, self._calc_acceleration)

    def _sample(self, context):
        # The 1e-9 guards a tick time such as 0.006 that floats store as 0.0059999.
        tick = math.floor(context.get_time() / self._period + 1e-9)
        if self._memo[0] != tick:
            self._memo = (tick, self._path.evaluate(tick * self._period))
        return self._memo[1]

    def _calc_pose(self, context, output):
        output.set_value(self._sample(context)[0])

    def _calc_velocity(self, context, output):
        output.SetFromVector(self._sample(context)[1])

    def _calc_acceleration(self, context, output):
        output.SetFromVector(self._sample(context)[2])
