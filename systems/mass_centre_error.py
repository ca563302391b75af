"""Stage 1: pose and velocity error of the load's mass centre (docs/algorithm.md,
section 2; the paper's eqs. 1-7)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import LeafSystem, ValueProducer

from rmfc.spatial import cross, motion_transfer_matrix, rotation_vector
from rmfc.systems.paul_trajectory_source import DeclareDesiredMotionInputPorts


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
        X_CE = X_EC.inverse()
        self._X_CE = X_CE
        # Constants as numpy: each RotationMatrix product costs microseconds.
        self._T_EM = motion_transfer_matrix(X_EM)  # Paul's differential transform, E to M
        self._p_CE = X_CE.translation()
        X_CM = X_CE @ X_EM
        self._R_CM, self._p_CM = X_CM.rotation().matrix(), X_CM.translation()
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._X_WC_d, self._V_WC_d, self._A_WC_d = DeclareDesiredMotionInputPorts(self)
        inputs = {self.all_input_ports_ticket()}
        # The three outputs, computed together once per sample (the kinematics are shared).
        self._errors = self.DeclareCacheEntry(
            "X_me, Xdot_me, Xddot_md",
            ValueProducer(allocate=lambda: AbstractValue.Make(object()), calc=self._calc_errors),
            inputs,
        )
        for k, name in enumerate(("X_me", "Xdot_me", "Xddot_md")):
            self.DeclareVectorOutputPort(
                name, 6, lambda c, o, k=k: o.SetFromVector(self._errors.Eval(c)[k]), inputs
            )

    def _calc_errors(self, context, value):
        pc = self._plant_context
        self._plant.SetPositionsAndVelocities(pc, self._state.Eval(context))
        X_WE_a = self._E.CalcPoseInWorld(pc)
        V_WE_W = self._E.CalcSpatialVelocityInWorld(pc).get_coeffs()
        X_WC_d = self._X_WC_d.Eval(context)
        V_WC_d, A_WC_d = self._V_WC_d.Eval(context), self._A_WC_d.Eval(context)
        X_WE_d = X_WC_d @ self._X_CE
        # Pose: the differential motion inv(X_WE_d) X_WE_a of E, moved to M.
        dT = X_WE_d.inverse() @ X_WE_a
        X_me = self._T_EM @ np.concatenate([rotation_vector(dT.rotation()), dT.translation()])
        # Velocity: actual and desired twists of E, each in its own E (rows [w; v] times
        # R_WE is R_EW times each), moved to M.
        R_WC_d = X_WC_d.rotation().matrix()
        w_W = V_WC_d[:3]
        V_WEd_W = np.array([w_W, V_WC_d[3:] + cross(w_W, R_WC_d @ self._p_CE)])  # E is fixed to C
        V_me_E = (V_WE_W.reshape(2, 3) @ X_WE_a.rotation().matrix()
                  - V_WEd_W @ X_WE_d.rotation().matrix()).ravel()
        # Feed-forward: the desired acceleration of M, in the desired M.
        alpha = A_WC_d[:3]
        p_CM_W = R_WC_d @ self._p_CM
        a_WM = A_WC_d[3:] + cross(alpha, p_CM_W) + cross(w_W, cross(w_W, p_CM_W))
        Xddot_md = (np.array([alpha, a_WM]) @ (R_WC_d @ self._R_CM)).ravel()
        value.set_value((X_me, self._T_EM @ V_me_E, Xddot_md))
