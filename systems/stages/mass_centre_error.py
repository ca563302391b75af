"""Stage 1: pose and velocity error of the load's mass centre (docs/algorithm.md,
section 2; the paper's eqs. 1-7)."""

from __future__ import annotations

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import ValueProducer

from rmfc.leaf_system import LeafSystem
from rmfc.spatial import motion_transfer_matrix, rotation_vector
from rmfc.systems.stages.paul_trajectory_source import DeclareDesiredMotionInputPorts


class MassCentreErrorStep:
    """Stage 1's arithmetic, framework apart: ``(X_me, Xdot_me, Xddot_md)`` of the joint
    state and the desired motion of C, with the plant's kinematics on a context it is
    handed (``MassCentreError`` gives the formulas and units).

    Args:
        plant: the controller's MultibodyPlant model (only kinematics are used).
        end_frame: the end frame E (the flange) in ``plant``.
        X_EM: pose of the mass-centre frame M in E (from the load model).
        X_EC: pose of the control point C in E.
    """

    def __init__(self, plant, end_frame, X_EM: RigidTransform, X_EC: RigidTransform):
        self._plant = plant
        self._E, self._W = end_frame, plant.world_frame()
        X_CE = X_EC.inverse()
        self._X_EC = X_EC
        # Constants folded into matrices: each RotationMatrix product, cross product or
        # small array costs microseconds, and this runs every servo tick.
        self._T_EM = motion_transfer_matrix(X_EM)  # Paul's differential transform, E to M
        # The same transfer from C to M moves the desired twist of C to the desired M
        # (E and M are fixed to C), and the desired acceleration [alpha; a] of C to
        # [alpha; a + alpha x p_CM] of M, all in M; the centripetal w x (w x p_CM),
        # quadratic in w, is added apart.
        X_CM = X_CE @ X_EM
        T_CM = motion_transfer_matrix(X_CM)
        # [Xdot_me; T_CM A_C] = self._rates @ [V_a; V_C; A_C], one product.
        self._rates = np.block([[self._T_EM, -T_CM, np.zeros((6, 6))], [np.zeros((6, 12)), T_CM]])
        self._R_MC, self._p_CM = X_CM.rotation().inverse().matrix(), X_CM.translation()

    def __call__(self, plant_context, x, X_WC_d: RigidTransform, V_WC_d, A_WC_d) -> tuple:
        """The three errors, with the state ``x`` = [q; v] set on ``plant_context``."""
        self._plant.SetPositionsAndVelocities(plant_context, x)
        return self.at_context(plant_context, X_WC_d, V_WC_d, A_WC_d)

    def at_context(self, plant_context, X_WC_d: RigidTransform, V_WC_d, A_WC_d) -> tuple:
        """The three errors at the state ``plant_context`` holds (``__call__``'s, once set)."""
        pc = plant_context
        X_WE_a = self._E.CalcPoseInWorld(pc)
        # Pose: the differential motion inv(X_WE_d) X_WE_a of E, moved to M.
        dT = self._X_EC @ X_WC_d.InvertAndCompose(X_WE_a)
        X_me = self._T_EM @ np.concatenate([rotation_vector(dT.rotation()), dT.translation()])
        # V_a of E in E; V_C, A_C of the desired C in the desired C, as rows [w; v] (a row
        # times R_WF is that vector in F).
        V_a = self._E.CalcSpatialVelocity(pc, self._W, self._E).get_coeffs()
        desired = np.concatenate([V_WC_d, A_WC_d])
        V_A_C = desired.reshape(4, 3) @ X_WC_d.GetAsMatrix4()[:3, :3]  # rows w, v, alpha, a
        rates = self._rates @ np.concatenate([V_a, V_A_C.ravel()])
        # Feed-forward: the desired acceleration of M, in the desired M, with the
        # centripetal w x (w x p_CM), quadratic in w, added apart.
        w, p = V_A_C[0], self._p_CM
        rates[9:] += self._R_MC @ ((w @ p) * w - (w @ w) * p)
        return X_me, rates[:6], rates[6:]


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
    The arithmetic is ``step`` (``MassCentreErrorStep``, whose arguments it takes); this
    system reads its ports.

    ``estimated_state`` is the plant's [q; v] (shape 2n); ``X_WC_desired`` a
    RigidTransform; ``V_WC_desired``, ``A_WC_desired`` 6-vectors [angular; linear] in W.
    """

    def __init__(self, plant, end_frame, X_EM: RigidTransform, X_EC: RigidTransform):
        super().__init__()
        self.step = MassCentreErrorStep(plant, end_frame, X_EM, X_EC)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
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
        value.set_value(self.step(
            self._plant_context, self._state.Eval(context), self._X_WC_d.Eval(context),
            self._V_WC_d.Eval(context), self._A_WC_d.Eval(context),
        ))
