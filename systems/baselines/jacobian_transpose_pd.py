"""Baseline: Cartesian impedance by the Jacobian transpose with gravity compensation."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np

from rmfc.controller_common import ControllerCommon
from rmfc.systems.baselines.operational_space_controller import (
    DESIRED_MOTION,
    TaskSpaceController,
    TaskSpaceStep,
    task_space_inertia,
)


class JtPdStep(TaskSpaceStep):
    """The Jᵀ PD's arithmetic, framework apart (``JacobianTransposePD`` gives the formula
    and takes the same arguments): ``step(plant_context, x, X_WC_desired, V_WC_desired)``
    -> actuation."""

    reads = DESIRED_MOTION[:2]

    def __init__(self, plant, control_frame, wn: float, stiffness_inertia):
        super().__init__(plant, control_frame)
        Lambda0 = np.asarray(stiffness_inertia, dtype=float)
        if Lambda0.shape != (6, 6):
            raise ValueError(f"stiffness_inertia must be 6 x 6, got shape {Lambda0.shape}")
        self._K_C, self._D_C = wn**2 * Lambda0, 2.0 * wn * Lambda0

    def _generalized_force(self, plant_context, X_WC_d, V_WC_d):
        J, e, V_error = self._tracking_errors(plant_context, X_WC_d, V_WC_d)
        R_WC = self._C.CalcPoseInWorld(plant_context).rotation().matrix()
        R = np.kron(np.eye(2), R_WC)  # rotates [angular; linear] 6-vectors from C to W
        F_W = R @ (self._K_C @ (R.T @ e) + self._D_C @ (R.T @ V_error))
        tau_g = self._plant.CalcGravityGeneralizedForces(plant_context)
        return J.T @ F_W - tau_g


class JacobianTransposePD(TaskSpaceController):
    """A spring and damper at the control point C plus gravity compensation, mapped by
    J^T (the FZI / Franka Cartesian impedance controller; a baseline).

    .. pydrake_system::

        name: JacobianTransposePD
        input_ports:
        - estimated_state
        - X_WC_desired
        - V_WC_desired
        output_ports:
        - actuation

    ``tau = J^T (K e + D (V_WC_desired - V_WC)) - tau_g(q)`` with J the geometric
    Jacobian of C (w.r.t. v, in W, rows [angular; linear]), e = ``pose_error`` (log map
    of ``R_d R^T``; ``p_d - p``, in W), ``-tau_g`` the torque that holds arm and load
    against gravity, and ``K = wn^2 Lambda0``, ``D = 2 wn Lambda0``: critical damping
    where the task-space inertia is Lambda0. No inertia, Coriolis or acceleration
    feed-forward (hence no ``A_WC_desired`` port).

    Lambda0 is constant in C's frame (as FZI's gains are in the end-effector frame) and
    rotated into W with C's measured orientation, ``R Lambda0 R^T``, R = diag(R_WC, R_WC).
    Held constant in W instead, the paper's 90 degree turn of the hand misaligns it from
    the true inertia until ``M^-1 J^T D J`` reaches 2.1 / dt at wn = 10 rad/s,
    dt = 2 ms: the sampled damping loop goes unstable. In C it stays within 0.8 to 1.1
    times ``2 wn`` along the whole path.

    Model knowledge: gravity of arm and load (the full static model); Lambda0 is given.
    The arithmetic is ``step`` (``JtPdStep``, whose arguments it takes).

    Args:
        plant: the controller's MultibodyPlant, arm and load (gravity and kinematics
            are used).
        control_frame: C in ``plant``, fixed to the hand.
        wn: natural frequency (rad/s), > 0.
        stiffness_inertia: Lambda0, a constant 6 x 6 task-space inertia expressed in C
            ([angular; linear]; kg m^2, kg m, kg), e.g.
            ``task_space_inertia(plant, context0, C, expressed_in=C)`` at the initial
            configuration.

    ``estimated_state`` is the plant's [q; v] (2n); ``X_WC_desired`` a RigidTransform;
    ``V_WC_desired`` [angular; linear] in W (rad/s, m/s); ``actuation`` one entry per
    actuator (N m or N).
    """

    MODEL_KNOWLEDGE = "gravity of arm and load (full static model)"

    def __init__(self, plant, control_frame, wn: float, stiffness_inertia):
        super().__init__(plant, JtPdStep(plant, control_frame, wn, stiffness_inertia))


@dataclasses.dataclass
class JtGravity(ControllerCommon):
    """Baseline: J^T PD with the model's gravity, FZI / Franka style (``!JtGravity``)."""

    kind: ClassVar[str] = "jt_gravity"
    block: ClassVar[type] = JacobianTransposePD

    def model_knowledge(self, contact) -> str:
        return JacobianTransposePD.MODEL_KNOWLEDGE

    def build(self, kit):
        """Jᵀ PD with model gravity, with RMFC's ports; the stiffness tuned once, at the
        start pose, in C's frame (as a user would). ``kit``: a ``ControllerKit``."""
        model = kit.model
        plant, C = model.arm.plant, model.arm.control_point
        context = plant.CreateDefaultContext()
        plant.SetPositions(context, model.q0)
        Lambda0 = task_space_inertia(plant, context, C, expressed_in=C)
        return kit.task_space("jt_gravity", JacobianTransposePD(plant, C, self.wn, Lambda0))
