"""Baseline: Khatib's operational-space controller at the control point C.

Also the pieces that the task-space baselines share (``task_space_inertia``,
``pose_error`` and ``TaskSpaceController``, the common ports); see
``jacobian_transpose_pd.py`` for the other user.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.leaf_system import LeafSystem
from rmfc.spatial import rotation_vector
from rmfc.systems.stages.paul_trajectory_source import DeclareDesiredMotionInputPorts

# Relative cut-off on the singular values of J M^-1 J^T (mixed units: 1/kg and
# 1/(kg m^2)): near a singularity the pseudo-inverse drops the direction that would need
# an unbounded force instead of commanding it; away from one it is the exact inverse.
_RCOND = 1e-8


def control_frame_jacobian(plant, plant_context, frame, expressed_in=None) -> np.ndarray:
    """J (6 x n): the geometric Jacobian of ``frame``'s origin in W with respect to v,
    rows [angular; linear], expressed in W or in the frame ``expressed_in``."""
    W = plant.world_frame()
    return plant.CalcJacobianSpatialVelocity(
        plant_context, JacobianWrtVariable.kV, frame, np.zeros(3), W, expressed_in or W
    )


def _inverse_and_task_inertia(M, J):
    """(M^-1, Lambda = (J M^-1 J^T)^+)."""
    M_inv = np.linalg.inv(M)
    return M_inv, np.linalg.pinv(J @ M_inv @ J.T, rcond=_RCOND, hermitian=True)


def task_space_inertia(plant, plant_context, frame, expressed_in=None) -> np.ndarray:
    """Lambda = (J M^-1 J^T)^+ (6 x 6, [angular; linear]): the inertia that ``frame``'s
    origin shows to a wrench, at the positions in ``plant_context``, expressed in W or
    in the frame ``expressed_in``."""
    J = control_frame_jacobian(plant, plant_context, frame, expressed_in)
    return _inverse_and_task_inertia(plant.CalcMassMatrix(plant_context), J)[1]


def pose_error(X_WC: RigidTransform, X_WC_desired: RigidTransform) -> np.ndarray:
    """e = [log(R_d R^T); p_d - p] (rad, m), in W: desired minus actual."""
    R_error = X_WC_desired.rotation() @ X_WC.rotation().inverse()
    return np.concatenate(
        [rotation_vector(R_error), X_WC_desired.translation() - X_WC.translation()]
    )


class TaskSpaceController(LeafSystem):
    """The ports shared by the task-space baselines; subclasses give the generalized
    force ``_generalized_force(context)`` and this class maps it to ``actuation``.

    Inputs: ``estimated_state`` [q; v] (2n), ``X_WC_desired`` (RigidTransform),
    ``V_WC_desired`` ([w; v] of C in W), and ``A_WC_desired`` (its derivative in W) if
    ``with_acceleration``. Output: ``actuation`` = B^T tau (n, actuator order).
    """

    def __init__(self, plant, control_frame, with_acceleration: bool):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._C = control_frame
        # u = B^T tau: B maps actuators to generalized forces (a permutation here).
        self._B_T = plant.MakeActuationMatrix().T
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        desired = DeclareDesiredMotionInputPorts(self, with_acceleration)
        self._X_WC_d, self._V_WC_d = desired[:2]
        if with_acceleration:
            self._A_WC_d = desired[2]
        self.DeclareVectorOutputPort(
            "actuation", plant.num_actuators(), self._calc, {self.all_input_ports_ticket(), self.all_state_ticket()}
        )

    def _calc(self, context, output):
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state.Eval(context))
        output.SetFromVector(self._B_T @ self._generalized_force(context))

    def _tracking_errors(self, context):
        """(J, e, V_d - V): the Jacobian of C and C's pose and velocity errors, in W."""
        J = control_frame_jacobian(self._plant, self._plant_context, self._C)
        X_WC = self._C.CalcPoseInWorld(self._plant_context)
        V_WC = J @ self._plant.GetVelocities(self._plant_context)
        e = pose_error(X_WC, self._X_WC_d.Eval(context))
        return J, e, self._V_WC_d.Eval(context) - V_WC


class OperationalSpaceController(TaskSpaceController):
    """Khatib's operational-space control of the control point C (a baseline).

    .. pydrake_system::

        name: OperationalSpaceController
        input_ports:
        - estimated_state
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        output_ports:
        - actuation

    ``tau = J^T (Lambda a* + mu + p)`` with J the geometric Jacobian of C (w.r.t. v, in W,
    rows [angular; linear]), ``Lambda = (J M^-1 J^T)^+``, the task-space bias terms
    ``mu = Lambda (J M^-1 C v - Jdot v)`` (Coriolis, centrifugal) and
    ``p = -Lambda J M^-1 tau_g`` (gravity; Drake's ``tau_g`` is on the right-hand side of
    ``M vdot + C v = tau_g + tau``), and the commanded task acceleration
    ``a* = A_WC_desired + Kd (V_WC_desired - V_WC) + Kp e``, e = ``pose_error`` (log map
    of ``R_d R^T``; ``p_d - p``), ``Kp = wn^2``, ``Kd = 2 wn`` (critical damping). Then
    ``J vdot + Jdot v = a*`` exactly, away from singularities.

    For n > 6 the redundant joints are held near a posture by the null-space torque
    ``N^T tau_0``, ``N = I - Jbar J``, ``Jbar = M^-1 J^T Lambda`` (dynamically
    consistent: it does not change the task acceleration), with
    ``tau_0 = M (Kp_null (q_posture - q) - Kd_null v) + C v - tau_g``; the bias part
    completes ``J^T (mu + p)`` to the full joint-space compensation ``C v - tau_g``, so
    the posture loop acts on an uncoupled double integrator. For n <= 6, N = 0 and the
    term is skipped.

    Model knowledge: the full arm and load (M, C v and tau_g of ``plant``).

    Args:
        plant: the controller's MultibodyPlant, the full model of the arm *and* the load.
        control_frame: C in ``plant``, fixed to the hand.
        wn: natural frequency of the task-space error (rad/s), > 0.
        posture_q: posture of the null-space term (n, rad or m); default the plant's
            default positions. Unused for n <= 6.
        posture_gain: natural frequency of the null-space posture loop (rad/s):
            ``Kp_null = posture_gain^2``, ``Kd_null = 2 posture_gain``.

    ``estimated_state`` is the plant's [q; v] (2n); ``X_WC_desired`` a RigidTransform;
    ``V_WC_desired``, ``A_WC_desired`` 6-vectors [angular; linear] in W (rad/s, m/s,
    rad/s^2, m/s^2); ``actuation`` one entry per actuator (N m or N).
    """

    MODEL_KNOWLEDGE = "full arm and load (M, C v, g)"

    def __init__(self, plant, control_frame, wn: float, posture_q=None, posture_gain=5.0):
        super().__init__(plant, control_frame, with_acceleration=True)
        self._Kp, self._Kd = wn**2, 2.0 * wn
        self._redundant = plant.num_velocities() > 6
        self._q_posture = np.asarray(
            plant.GetDefaultPositions() if posture_q is None else posture_q, dtype=float
        )
        self._Kp_null, self._Kd_null = posture_gain**2, 2.0 * posture_gain

    def _task_acceleration(self, context, e, V_error) -> np.ndarray:
        """a* = A_WC_desired + Kd (V_WC_desired - V_WC) + Kp e (6, [angular; linear] in W)."""
        return self._A_WC_d.Eval(context) + self._Kd * V_error + self._Kp * e

    def _task_wrench(self, context, Lambda, e, V_error) -> np.ndarray:
        """Lambda a* (6, [moment; force] at C in W), before the bias terms."""
        return Lambda @ self._task_acceleration(context, e, V_error)

    def _generalized_force(self, context):
        plant, plant_context = self._plant, self._plant_context
        J, e, V_error = self._tracking_errors(context)
        M = plant.CalcMassMatrix(plant_context)
        M_inv, Lambda = _inverse_and_task_inertia(M, J)
        W = plant.world_frame()
        Jdot_v = plant.CalcBiasSpatialAcceleration(
            plant_context, JacobianWrtVariable.kV, self._C, np.zeros(3), W, W
        ).get_coeffs()
        Cv = plant.CalcBiasTerm(plant_context)
        tau_g = plant.CalcGravityGeneralizedForces(plant_context)
        mu = Lambda @ (J @ M_inv @ Cv - Jdot_v)
        p = -Lambda @ (J @ M_inv @ tau_g)
        tau = J.T @ (self._task_wrench(context, Lambda, e, V_error) + mu + p)
        if self._redundant:
            q, v = plant.GetPositions(plant_context), plant.GetVelocities(plant_context)
            N = np.eye(len(v)) - M_inv @ J.T @ Lambda @ J
            tau_0 = M @ (self._Kp_null * (self._q_posture - q) - self._Kd_null * v) + Cv - tau_g
            tau += N.T @ tau_0
        return tau
