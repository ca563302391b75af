"""Stage 1: pose and velocity error of the load's mass centre (docs/algorithm.md,
section 2; the paper's eqs. 1-7)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem

from rmfc.spatial import cross, rotation_vector, transfer_motion


class MassCentreError(LeafSystem):
    """Error of the mass-centre frame M, actual minus desired, expressed in M.

    .. pydrake_system::

        name: MassCentreError
        input_ports:
        - estimated_state
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        output_ports:
        - X_me
        - Xdot_me
        - Xddot_md

    ``X_me`` = [delta_M; d_M]: the differential motion ``inv(X_WE_d) X_WE_a`` of the end
    frame (exact log map for the rotation) transferred to M by Paul's differential
    transform (eq. 4). ``Xdot_me`` = [w; v] of M, actual (from J(q) qdot) minus desired
    (from the trajectory), each expressed in its own M frame (eqs. 5-7). ``Xddot_md`` =
    [alpha; a] of the desired M, expressed in the desired M: the servo's feed-forward.

    Args:
        plant: the controller's MultibodyPlant model (only kinematics are used).
        end_frame: the end frame E (the flange) in ``plant``.
        X_EM: pose of the mass-centre frame M in E (from the load model).
        X_EC: pose of the control point C in E.

    ``estimated_state`` is the plant's [q; v] (shape 2n); ``X_WC_desired`` a
    RigidTransform; ``V_WC_desired``, ``A_WC_desired`` 6-vectors [angular; linear] in W.
    """

    def __init__(self, plant, end_frame, X_EM: RigidTransform, X_EC: RigidTransform):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._E = end_frame
        self._X_EM = X_EM
        self._X_CE = X_EC.inverse()
        self._X_CM = self._X_CE @ X_EM
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._X_WC_d = self.DeclareAbstractInputPort(
            "X_WC_desired", AbstractValue.Make(RigidTransform())
        )
        self._V_WC_d = self.DeclareVectorInputPort("V_WC_desired", 6)
        self._A_WC_d = self.DeclareVectorInputPort("A_WC_desired", 6)
        inputs = {self.all_input_ports_ticket()}
        self.DeclareVectorOutputPort("X_me", 6, self._calc_pose_error, inputs)
        self.DeclareVectorOutputPort("Xdot_me", 6, self._calc_velocity_error, inputs)
        self.DeclareVectorOutputPort("Xddot_md", 6, self._calc_desired_acceleration, inputs)

    def _set_state(self, context):
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state.Eval(context))

    def _calc_pose_error(self, context, output):
        self._set_state(context)
        X_WE_a = self._E.CalcPoseInWorld(self._plant_context)
        X_WE_d = self._X_WC_d.Eval(context) @ self._X_CE
        dT = X_WE_d.inverse() @ X_WE_a
        delta_d = np.concatenate([rotation_vector(dT.rotation()), dT.translation()])
        output.SetFromVector(transfer_motion(delta_d, self._X_EM))

    def _calc_velocity_error(self, context, output):
        self._set_state(context)
        R_EW = self._E.CalcPoseInWorld(self._plant_context).rotation().inverse()
        V_WE_W = self._E.CalcSpatialVelocityInWorld(self._plant_context)
        V_a_E = np.concatenate([R_EW @ V_WE_W.rotational(), R_EW @ V_WE_W.translational()])
        X_WC_d = self._X_WC_d.Eval(context)
        V_WC_d = self._V_WC_d.Eval(context)
        w_W, v_WC_W = V_WC_d[:3], V_WC_d[3:]
        # E is fixed to C: shift the desired twist from C's origin to E's.
        v_WE_W = v_WC_W + cross(w_W, X_WC_d.rotation() @ self._X_CE.translation())
        R_EdW = (X_WC_d @ self._X_CE).rotation().inverse()
        V_d_E = np.concatenate([R_EdW @ w_W, R_EdW @ v_WE_W])
        error = transfer_motion(V_a_E, self._X_EM) - transfer_motion(V_d_E, self._X_EM)
        output.SetFromVector(error)

    def _calc_desired_acceleration(self, context, output):
        X_WC_d = self._X_WC_d.Eval(context)
        w, A = self._V_WC_d.Eval(context)[:3], self._A_WC_d.Eval(context)
        alpha, a_WC = A[:3], A[3:]
        p_CM_W = X_WC_d.rotation() @ self._X_CM.translation()
        a_WM = a_WC + cross(alpha, p_CM_W) + cross(w, cross(w, p_CM_W))
        R_MdW = (X_WC_d @ self._X_CM).rotation().inverse()
        output.SetFromVector(np.concatenate([R_MdW @ alpha, R_MdW @ a_WM]))
