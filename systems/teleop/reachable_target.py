"""The teleoperated target of the control point: held at the last reachable pose, and
approached smoothly, with the twist and acceleration the servo feeds forward."""

from __future__ import annotations

import numpy as np
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform, RotationMatrix

from rmfc.ik import solve_pose_ik
from rmfc.leaf_system import LeafSystem
from rmfc.spatial import rotation_vector

#: Pose error (rad, m) of the IK left at a reachable target.
REACH_TOLERANCE = 1e-6


def _rotation(vector) -> RotationMatrix:
    angle = float(np.linalg.norm(vector))
    if angle < 1e-15:
        return RotationMatrix()
    return RotationMatrix(AngleAxis(angle, vector / angle))


class ReachableTarget(LeafSystem):
    """The control point's set point, from a requested pose that may be out of reach.

    .. pydrake_system::

        name: ReachableTarget
        input_ports:
        - X_WC_requested
        output_ports:
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        - target_held

    Every ``ik_period`` the block solves the inverse kinematics of ``X_WC_requested``
    (a RigidTransform of C in W), within the joint limits, from the joint positions of
    the last reachable goal. A pose it reaches (error under ``REACH_TOLERANCE``) becomes
    the goal; one it cannot (out of reach, or past a joint limit) leaves the goal at the
    last reachable pose, and ``target_held`` reads 1 until a reachable one comes.

    Every ``period`` the set point moves towards the goal as a critically damped
    third-order system (a triple pole at −``wn``, rad/s), rotation and translation
    alike: ``dA/dt = wn³ e − 3 wn² V − 3 wn A``, e the goal's offset [rotation vector;
    position] in W; its acceleration is continuous.
    ``X_WC_desired``, ``V_WC_desired`` and ``A_WC_desired`` ([angular; linear] of C in
    W) are that motion, so the servo follows a step of the sliders with its feedforward
    instead of its (possibly heavily damped) feedback.

    State: the goal, the set point and the last request (abstract, RigidTransforms: the
    IK runs only when the request changes); discrete groups: the
    goal's joint positions (n), the held flag (1), V_WC_desired (6), A_WC_desired (6).

    Args:
        plant: the controller's model of the arm (kinematics only).
        control_point: the frame C in ``plant``.
        q0: joint positions (rad, m) of ``X_WC_initial``, shape (n,).
        X_WC_initial: the first set point, reachable at ``q0``; the arm starts at rest there.
        period: s between steps of the set point (the sensor period).
        ik_period: s between IK solves.
        wn: rad/s, how fast the set point approaches the goal.
    """

    def __init__(self, plant, control_point, q0, X_WC_initial: RigidTransform, period: float,
                 ik_period: float, wn: float = 4.0):
        super().__init__()
        self._plant = plant
        self._C = control_point
        self._period = period
        self._wn = wn
        self._requested = self.DeclareAbstractInputPort("X_WC_requested", AbstractValue.Make(RigidTransform()))
        self._goal = self.DeclareAbstractState(AbstractValue.Make(X_WC_initial))
        self._last_request = self.DeclareAbstractState(AbstractValue.Make(X_WC_initial))
        self._setpoint = self.DeclareAbstractState(AbstractValue.Make(X_WC_initial))
        self._q = self.DeclareDiscreteState(np.asarray(q0, dtype=float))
        self._held = self.DeclareDiscreteState(1)
        self._V = self.DeclareDiscreteState(6)
        self._A = self.DeclareDiscreteState(6)
        self.DeclarePeriodicUnrestrictedUpdateEvent(ik_period, 0.0, self._solve)
        self.DeclarePeriodicUnrestrictedUpdateEvent(period, 0.0, self._approach)
        self.DeclareStateOutputPort("X_WC_desired", self._setpoint)
        self.DeclareStateOutputPort("V_WC_desired", self._V)
        self.DeclareStateOutputPort("A_WC_desired", self._A)
        self.DeclareStateOutputPort("target_held", self._held)

    def _solve(self, context, state):
        requested = self._requested.Eval(context)
        if requested.IsExactlyEqualTo(context.get_abstract_state(int(self._last_request)).get_value()):
            return  # the sliders have not moved: nothing to solve
        state.get_mutable_abstract_state(int(self._last_request)).set_value(requested)
        q_last = context.get_discrete_state(self._q).value()
        q, residual = solve_pose_ik(self._plant, self._C, requested, q_last, iterations=30)
        reached = residual < REACH_TOLERANCE
        if reached:
            state.get_mutable_abstract_state(int(self._goal)).set_value(requested)
            state.get_mutable_discrete_state(self._q).set_value(q)
        state.get_mutable_discrete_state(self._held).set_value([0.0 if reached else 1.0])

    def _approach(self, context, state):
        goal = context.get_abstract_state(int(self._goal)).get_value()
        X = context.get_abstract_state(int(self._setpoint)).get_value()
        V = context.get_discrete_state(self._V).value()
        offset = np.concatenate([
            rotation_vector(goal.rotation() @ X.rotation().inverse()), goal.translation() - X.translation(),
        ])
        A = context.get_discrete_state(self._A).value()
        wn = self._wn
        jerk = wn**3 * offset - 3 * wn**2 * V - 3 * wn * A  # a triple pole at -wn
        A = A + self._period * jerk
        V_next = V + self._period * A  # semi-implicit Euler: the pose moves on the new twist
        R_next = _rotation(self._period * V_next[:3]) @ X.rotation()
        state.get_mutable_abstract_state(int(self._setpoint)).set_value(
            RigidTransform(R_next, X.translation() + self._period * V_next[3:]))
        state.get_mutable_discrete_state(self._V).set_value(V_next)
        state.get_mutable_discrete_state(self._A).set_value(A)
