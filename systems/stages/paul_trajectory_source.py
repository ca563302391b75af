"""Paul's straight-line Cartesian trajectory of the control point (docs/algorithm.md, section 8)."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.paul import PaulPath
from rmfc.schema import ByTag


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

    The path is sampled at each servo tick ``k * period``, at path time
    ``t - start_time``, and held, like the encoders, so that every signal of the
    controller changes at the same instants and the servo compares desired and
    measured motion of the same instant.

    Args:
        path: the drive-transform path through the set points (rmfc.paul.PaulPath).
        period: servo period (s).
        start_time: the time (s) at which the path starts, a numeric parameter
            (``SetStartTime``): a controller that joins a running robot at its clock's
            ``s0`` follows the path from there. Before it, the path holds its start.

    Outputs: ``X_WC_desired`` (RigidTransform), ``V_WC_desired`` = [w; v] of C in W,
    ``A_WC_desired`` = its time derivative in W (6-vectors, rad/s, m/s, rad/s^2, m/s^2).

    State: the held tick's time and the three held samples, which the outputs read in
    C++ (one Python call per tick, at the sample). The path is evaluated at the ticks
    ``k * period`` exactly, ``CHUNK`` ticks at a time with ``PaulPath.sample`` (numpy
    over the ticks), and kept in a cache of the latest chunk: a pure function of k and
    the start time.
    """

    CHUNK = 1000  # ticks evaluated together

    def __init__(self, path: PaulPath, period: float, start_time: float = 0.0):
        super().__init__()
        self._path = path
        self._period = period
        # (first tick, start time, PathSamples of CHUNK ticks from it): a cache
        self._chunk = (None, None, None)
        self._start_time = self.DeclareNumericParameter(BasicVector([start_time]))
        X, V, A = self._samples(0, start_time)  # held until the first tick, at t = 0
        self._tick = self.DeclareDiscreteState(BasicVector([0.0]))
        self._X = self.DeclareAbstractState(AbstractValue.Make(X))
        self._V = self.DeclareDiscreteState(BasicVector(V))
        self._A = self.DeclareDiscreteState(BasicVector(A))
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._sample)
        self.DeclareStateOutputPort("X_WC_desired", self._X)
        self.DeclareStateOutputPort("V_WC_desired", self._V)
        self.DeclareStateOutputPort("A_WC_desired", self._A)

    def SetStartTime(self, context, start_time: float) -> None:
        """Starts the path at ``start_time`` (s) in ``context``; the held samples follow."""
        context.get_mutable_numeric_parameter(self._start_time).SetAtIndex(0, start_time)
        self._hold(context.get_mutable_state(), context.get_discrete_state(self._tick).GetAtIndex(0), start_time)

    def _samples(self, k: int, start: float) -> tuple:
        """(X, V, A) of the path at tick k, for a path started at ``start`` (s)."""
        first, chunk_start, samples = self._chunk
        if chunk_start != start or first is None or not first <= k < first + self.CHUNK:
            first = k
            samples = self._path.sample(self._period * np.arange(k, k + self.CHUNK) - start)
            self._chunk = (first, start, samples)
        j = k - first
        return samples.pose(j), samples.V[j], samples.A[j]

    def _hold(self, state, tick_time: float, start: float) -> None:
        X, V, A = self._samples(round(tick_time / self._period), start)
        state.get_mutable_discrete_state(self._tick).SetAtIndex(0, tick_time)
        state.get_mutable_abstract_state(self._X).set_value(X)
        state.get_mutable_discrete_state(self._V).SetFromVector(V)
        state.get_mutable_discrete_state(self._A).SetFromVector(A)

    def _sample(self, context, state):
        self._hold(state, context.get_time(), context.get_numeric_parameter(self._start_time).GetAtIndex(0))


@dataclasses.dataclass
class NoContact(ByTag):
    """Free space: nothing to touch (the paper's scenario)."""

    # The contact task of free space: Paul's path through the set points, and nothing
    # added to the plant, the station, the controller or the loop (the methods of
    # rmfc.systems.contact.surface.Surface, each doing nothing).

    logged_outputs: ClassVar[tuple] = ()
    reads: ClassVar[tuple] = ()

    def path(self, poses, trajectory) -> PaulPath:
        """Paul's path through the set points' ``poses``."""
        return PaulPath(poses, trajectory.segment_time, trajectory.transition_time)

    def trajectory_source(self, path: PaulPath, period: float, start_time: float, control_arm):
        return PaulTrajectorySource(path, period, start_time)

    def segment_name(self, path: PaulPath, trajectory, t: float) -> str:
        names = [p.name for p in trajectory.set_points]
        i = int(np.clip((t - trajectory.transition_time) // trajectory.segment_time, 0, len(names) - 2))
        return f"between {names[i]} and {names[i + 1]}"

    def press(self, path):
        return None

    def add_to_plant(self, plant, hand_frame, X_SC) -> None:
        pass

    def add_to_station(self, builder, plant, hand_body, period: float) -> None:
        pass

    def add_to_meshcat(self, builder, plant, meshcat) -> None:
        pass

    def blocks(self) -> dict:
        return {}

    def servo_load(self, load, X_SC):
        """The load as stages 1 and 2 servo it: at its mass centre M (the paper's)."""
        return load

    def hybrid_task(self, load_mass: float):
        return None

    def require_free_space(self, command: str) -> None:
        pass

    def check_set_points(self, set_points, check) -> None:
        check(len(set_points) >= 2, "trajectory.set_points", "needs at least 2")

    def validate(self, scenario, check, X_WC0) -> None:
        pass

    def add_to_loop(self, builder, station, trajectory, controller) -> list:
        return []
