"""The divergence monitor: stops a simulation whose arm has left its path or spins too fast."""

from __future__ import annotations

import math

import numpy as np
from pydrake.systems.framework import EventStatus

from rmfc.leaf_system import LeafSystem
from rmfc.paul import PaulPath


class DivergenceMonitor(LeafSystem):
    """Ends the simulation at the first sample instant past a bound, saying why.

    .. pydrake_system::

        name: DivergenceMonitor
        input_ports:
        - plant_state

    Every ``period`` (from t = 0) it compares the control point C of ``plant`` at the
    state ``plant_state`` with the path's position at that instant, and each joint speed
    with ``max_joint_velocity``. Past either bound, its publish event returns
    ``EventStatus.ReachedTermination`` with the reason, and ``Simulator.AdvanceTo``
    returns there (``kReachedTerminationCondition``, the reason as its message): the
    state log, sampled at the same instants, ends with that sample.

    Args:
        plant: the simulated MultibodyPlant (finalized); ``plant_state`` is its [q; v].
        control_point: C, a frame of ``plant``.
        path: the desired path of C (rmfc.paul.PaulPath), in W.
        period: the check's period (s), the state log's.
        max_position_error: bound (m) on |p_WC - p_WC_desired|.
        max_joint_velocity: bound (rad/s, or m/s for a prismatic joint) on each joint speed.
        duration: the run's length (s). The path's positions at the instants up to it (or
            to the path's end, if later) are sampled once, when the monitor is built; past
            them the path is at rest at its last set point.
    """

    def __init__(self, plant, control_point, path: PaulPath, period: float,
                 max_position_error: float, max_joint_velocity: float, duration: float):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._C = control_point
        self._period = period
        horizon = max(duration, path.duration)
        self._p_desired = path.sample(period * np.arange(math.ceil(horizon / period) + 1)).p
        self._max_error, self._max_speed = max_position_error, max_joint_velocity
        self._state = self.DeclareVectorInputPort("plant_state", plant.num_multibody_states())
        self.DeclarePeriodicPublishEvent(period, 0.0, self._check)

    def _desired_position(self, t: float) -> np.ndarray:
        return self._p_desired[min(round(t / self._period), len(self._p_desired) - 1)]

    def _check(self, context):
        plant, n = self._plant, self._plant.num_positions()
        x = self._state.Eval(context)
        plant.SetPositions(self._plant_context, x[:n])
        t = context.get_time()
        error = self._C.CalcPoseInWorld(self._plant_context).translation() - self._desired_position(t)
        speed = max(x[n:].max(), -x[n:].min())
        if error @ error <= self._max_error**2 and speed <= self._max_speed:
            return EventStatus.Succeeded()
        return EventStatus.ReachedTermination(self, (
            f"diverged at t = {t:.3f} s: control-point error {np.linalg.norm(error) * 1e3:.1f} mm "
            f"(bound {self._max_error * 1e3:g} mm), joint speed {speed:.2f} "
            f"(bound {self._max_speed:g} rad/s or m/s)"
        ))
