"""Paul's straight-line Cartesian trajectory of the control point (docs/algorithm.md, section 8)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector, LeafSystem

from rmfc.paul import PaulPath


def DeclareDesiredMotionInputPorts(system: LeafSystem, with_acceleration: bool = True) -> tuple:
    """Declares on ``system`` the inputs that take this source's outputs, and returns them:
    ``X_WC_desired`` (RigidTransform), ``V_WC_desired`` and, if asked, ``A_WC_desired``."""
    ports = (
        system.DeclareAbstractInputPort("X_WC_desired", AbstractValue.Make(RigidTransform())),
        system.DeclareVectorInputPort("V_WC_desired", 6),
    )
    return ports + (system.DeclareVectorInputPort("A_WC_desired", 6),) if with_acceleration else ports


class PaulTrajectorySource(LeafSystem):
    """Desired pose, twist and acceleration of the control point C, sampled.

    .. pydrake_system::

        name: PaulTrajectorySource
        output_ports:
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired

    The path is sampled at each servo tick ``k * period`` (discrete state: the tick's
    time), at path time ``t - start_time``, and held, like the encoders, so that every
    signal of the controller changes at the same instants and the servo compares
    desired and measured motion of the same instant.

    Args:
        path: the drive-transform path through the set points (rmfc.paul.PaulPath).
        period: servo period (s).
        start_time: the time (s) at which the path starts, a numeric parameter
            (``SetStartTime``): a controller that joins a running robot at its clock's
            ``s0`` follows the path from there. Before it, the path holds its start.

    Outputs: ``X_WC_desired`` (RigidTransform), ``V_WC_desired`` = [w; v] of C in W,
    ``A_WC_desired`` = its time derivative in W (6-vectors, rad/s, m/s, rad/s^2, m/s^2).

    The path is evaluated at the ticks ``k * period`` exactly, ``CHUNK`` ticks at a time
    with ``PaulPath.sample`` (numpy over the ticks), and kept in a cache of the latest
    chunk: a pure function of k and the start time, never state.
    """

    CHUNK = 1000  # ticks evaluated together

    def __init__(self, path: PaulPath, period: float, start_time: float = 0.0):
        super().__init__()
        self._path = path
        self._period = period
        # (first tick, start time, PathSamples of CHUNK ticks from it): a cache
        self._chunk = (None, None, None)
        self._tick = self.DeclareDiscreteState(BasicVector([0.0]))
        self._start_time = self.DeclareNumericParameter(BasicVector([start_time]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample_time)
        held = {self.discrete_state_ticket(self._tick)}
        self.DeclareAbstractOutputPort(
            "X_WC_desired", lambda: AbstractValue.Make(RigidTransform()), self._calc_pose, held
        )
        self.DeclareVectorOutputPort("V_WC_desired", 6, self._calc_velocity, held)
        self.DeclareVectorOutputPort("A_WC_desired", 6, self._calc_acceleration, held)

    def _sample_time(self, context, discrete_state):
        discrete_state.set_value([context.get_time()])

    def SetStartTime(self, context, start_time: float) -> None:
        """Starts the path at ``start_time`` (s) in ``context``."""
        context.get_mutable_numeric_parameter(self._start_time).SetAtIndex(0, start_time)

    def _sample(self, context):
        """(the path samples of the chunk holding the held tick, the tick's place in it)."""
        k = round(context.get_discrete_state(self._tick).GetAtIndex(0) / self._period)
        start = context.get_numeric_parameter(self._start_time).GetAtIndex(0)
        first, chunk_start, samples = self._chunk
        if chunk_start != start or first is None or not first <= k < first + self.CHUNK:
            first = k
            samples = self._path.sample(self._period * np.arange(k, k + self.CHUNK) - start)
            self._chunk = (first, start, samples)
        return samples, k - first

    def _calc_pose(self, context, output):
        samples, j = self._sample(context)
        output.set_value(samples.pose(j))

    def _calc_velocity(self, context, output):
        samples, j = self._sample(context)
        output.SetFromVector(samples.V[j])

    def _calc_acceleration(self, context, output):
        samples, j = self._sample(context)
        output.SetFromVector(samples.A[j])
