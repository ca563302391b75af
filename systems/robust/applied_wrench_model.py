"""The force loop's model of the link: the wrench the robot applied, and what the sensor reads of a wrench."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.fast_linalg import solve
from rmfc.leaf_system import LeafSystem

_ORIGIN = np.zeros(3)  # the point of S whose Jacobian is taken, as in JacobianTransposeMap


def sensor_jacobian(plant, plant_context, sensor_frame) -> np.ndarray:
    """J_S (6 x n): the spatial velocity of S's origin, in S, per generalized velocity."""
    return plant.CalcJacobianSpatialVelocity(
        plant_context, JacobianWrtVariable.kV, sensor_frame, _ORIGIN, plant.world_frame(), sensor_frame,
    )


def wrench_of_forces(J_S: np.ndarray, generalized_forces) -> np.ndarray:
    """The wrench at S ([moment; force] in S) that ``generalized_forces`` (n, B tau for
    actuator torques tau) amount to: the least-squares solve of ``J_S^T F = B tau``,
    ``F = (J_S J_S^T)^-1 J_S B tau`` for J_S (6 x n) of full rank."""
    return solve(J_S @ J_S.T, J_S @ generalized_forces)


class AppliedWrenchStep:
    """The in-flight model's arithmetic, framework apart: J_S at q, and of it
    ``F_S_reported`` and ``sensor_share`` (``AppliedWrenchModel`` gives the formulas,
    the arguments and units), with the plant's kinematics on a context it is handed."""

    def __init__(self, plant, sensor_frame, M_e):
        self._plant = plant
        self._S, self._n, self._B = sensor_frame, plant.num_positions(), plant.MakeActuationMatrix()
        self._M_e = np.asarray(M_e, dtype=float)

    def jacobian(self, plant_context, q) -> np.ndarray:
        """J_S at ``q``, set on ``plant_context``."""
        self._plant.SetPositions(plant_context, q)
        return sensor_jacobian(self._plant, plant_context, self._S)

    def reported(self, J_S, tau) -> np.ndarray:
        """F_S_reported of the reported actuator torques ``tau``."""
        return wrench_of_forces(J_S, self._B @ tau)

    def share(self, plant_context, J_S) -> np.ndarray:
        """sensor_share (36, row-major), with ``plant_context`` at the q of ``J_S``."""
        M = self._plant.CalcMassMatrix(plant_context)
        return (self._M_e @ J_S @ solve(M, J_S.T)).ravel()

    def __call__(self, plant_context, x, tau) -> tuple:
        """(F_S_reported, sensor_share) of the state ``x`` = [q; v] and ``tau``."""
        self._plant.SetPositions(plant_context, x[: self._n])
        return self.at_context(plant_context, tau)

    def at_context(self, plant_context, tau) -> tuple:
        """(F_S_reported, sensor_share) at the positions ``plant_context`` holds
        (``__call__``'s, once set)."""
        J_S = sensor_jacobian(self._plant, plant_context, self._S)
        return self.reported(J_S, tau), self.share(plant_context, J_S)


class AppliedWrenchModel(LeafSystem):
    """What the delay-tolerant estimator needs to know of the wrench in flight
    (docs/algorithm.md, section 20).

    .. pydrake_system::

        name: AppliedWrenchModel
        input_ports:
        - estimated_state
        - actuation_reported
        output_ports:
        - F_S_reported
        - sensor_share

    ``F_S_reported = argmin_F |J_S(q)^T F - B tau|``, the wrench at S that the torques
    the robot reports it applied amount to: the inverse of ``JacobianTransposeMap``
    (``wrench_of_forces``; exact for ``J_S^T F`` plus any null-space term of the simple
    projector ``I - J^+ J``, whose transpose J annuls; the dynamically consistent one's
    leaks a little into it). A hold, a clamp or gravity the robot adds are in it.

    ``sensor_share = M_e J_S M(q)^-1 J_S^T`` (6 x 6, row-major): how much of a wrench
    added at S the sensor reads at once, the load's spatial inertia M_e against the
    whole arm's, from the controller's own model of the arm and load. It is what the
    scalar ``m_e / (m_a + m_e)`` of the paper's zeta approximates, axis by axis.

    Args:
        plant: the controller's MultibodyPlant model (kinematics and inertias, the load
            as the controller believes it; never simulated).
        sensor_frame: S in ``plant``.
        M_e: the load's spatial inertia about S in S (6 x 6, [angular; linear]).

    ``estimated_state`` is [q; v] of the sample the torques were reported with (2n);
    ``actuation_reported`` one torque per actuator (n; N m, N); ``F_S_reported`` is
    [moment; force] about S in S (N m, N). The arithmetic is ``step``
    (``AppliedWrenchStep``, whose arguments it takes).
    """

    def __init__(self, plant, sensor_frame, M_e):
        super().__init__()
        self.step = AppliedWrenchStep(plant, sensor_frame, M_e)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._n = plant.num_positions()
        self._memo = (None, None)  # (q, J_S at q): a cache, never state
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._tau = self.DeclareVectorInputPort("actuation_reported", plant.num_actuators())
        self.DeclareVectorOutputPort("F_S_reported", 6, self._calc_reported, {self.all_input_ports_ticket()})
        self.DeclareVectorOutputPort(
            "sensor_share", 36, self._calc_share, {self.input_port_ticket(self._state.get_index())}
        )

    def _jacobian(self, context) -> np.ndarray:
        """J_S at the input state, from a memo of the last q (a cache: both outputs need
        it at each sample)."""
        q = self._state.Eval(context)[: self._n]
        if self._memo[0] is None or not np.array_equal(self._memo[0], q):
            self._memo = (q.copy(), self.step.jacobian(self._plant_context, q))
        return self._memo[1]

    def _calc_reported(self, context, output):
        output.SetFromVector(self.step.reported(self._jacobian(context), self._tau.Eval(context)))

    def _calc_share(self, context, output):
        J_S = self._jacobian(context)  # and the plant context at its q
        output.SetFromVector(self.step.share(self._plant_context, J_S))
