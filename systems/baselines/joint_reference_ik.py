"""Baseline: joint references by inverse kinematics of the desired control-point motion."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import BasicVector, DiagramBuilder

from rmfc.controller_common import ControllerCommon
from rmfc.leaf_system import LeafSystem
from rmfc.ik import solve_pose_ik
from rmfc.systems.stages.paul_trajectory_source import DeclareDesiredMotionInputPorts

# Largest pose error (rad, m) that the IK may leave at a sample.
IK_TOLERANCE = 1e-9


class JointReferenceIK(LeafSystem):
    """Joint-space references that put the control point C on its desired motion, for a
    joint-space inverse-dynamics controller (a baseline).

    .. pydrake_system::

        name: JointReferenceIK
        input_ports:
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        output_ports:
        - desired_state
        - desired_acceleration

    Every ``period`` (from ``offset``), the desired pose is solved for q_d by
    ``rmfc.ik.solve_pose_ik`` of ``control_frame``, started from the previous q_d so that
    the references stay on one branch; then ``qdot_d = J⁺ V_WC_desired`` and
    ``qddot_d = J⁺ (A_WC_desired − J̇ qdot_d)``, with J the geometric Jacobian of C in W
    at q_d. The three are discrete state, held between samples: ``desired_state`` =
    [q_d; qdot_d] (2n) and ``desired_acceleration`` = qddot_d (n). The initial state
    is [q0; 0; 0], the arm at rest.

    Feed them with the sampled state to Drake's ``InverseDynamicsController`` (kp, kd
    per joint, ``has_reference_acceleration=True``) built on the full model of arm and
    load: the combination knows the full arm and load (inverse dynamics) and the arm's
    kinematics (IK).

    Args:
        plant: a finalized MultibodyPlant with the arm's kinematics, q = v.
        control_frame: C in ``plant``.
        q0: the initial joint positions (n), the IK guess for the first sample.
        period: sample period (s), e.g. the servo period 2e-3.
        offset: time (s) of the first sample; a small positive delay reads a desired
            motion that is sampled at the same instants.

    Raises (at a sample):
        RuntimeError: naming the time at which the IK cannot reach the desired pose.
    """

    MODEL_KNOWLEDGE = "full arm and load (inverse dynamics) + IK"

    def __init__(self, plant, control_frame, q0, period: float, offset: float = 0.0):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._C = control_frame
        n = plant.num_positions()
        self._n = n
        self._X_WC_d, self._V_WC_d, self._A_WC_d = DeclareDesiredMotionInputPorts(self)
        # Discrete state, one group each: [q_d; v_d] (2n) and a_d (n), held between samples.
        self._desired = self.DeclareDiscreteState(BasicVector(np.concatenate([np.asarray(q0, dtype=float), np.zeros(n)])))
        self._acceleration = self.DeclareDiscreteState(n)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._sample)
        self.DeclareStateOutputPort("desired_state", self._desired)
        self.DeclareStateOutputPort("desired_acceleration", self._acceleration)

    def _sample(self, context, discrete_state):
        plant, pc, n = self._plant, self._plant_context, self._n
        q_previous = context.get_discrete_state(self._desired).value()[:n]
        q, residual = solve_pose_ik(plant, self._C, self._X_WC_d.Eval(context), q_previous)
        if residual > IK_TOLERANCE:
            raise RuntimeError(
                f"JointReferenceIK: the IK of the desired pose fails at t = "
                f"{context.get_time():.4f} s (pose error {residual:.3g} left)"
            )
        plant.SetPositions(pc, q)
        W = plant.world_frame()
        J = plant.CalcJacobianSpatialVelocity(pc, JacobianWrtVariable.kV, self._C, np.zeros(3), W, W)
        J_pinv = np.linalg.pinv(J)
        v = J_pinv @ self._V_WC_d.Eval(context)
        plant.SetVelocities(pc, v)
        Jdot_v = plant.CalcBiasSpatialAcceleration(
            pc, JacobianWrtVariable.kV, self._C, np.zeros(3), W, W
        ).get_coeffs()
        a = J_pinv @ (self._A_WC_d.Eval(context) - Jdot_v)
        discrete_state.get_mutable_vector(self._desired).set_value(np.concatenate([q, v]))
        discrete_state.get_mutable_vector(self._acceleration).set_value(a)


@dataclasses.dataclass
class JointInverseDynamics(ControllerCommon):
    """Baseline: IK to joint references, then Drake's InverseDynamicsController
    (``!JointInverseDynamics``)."""

    kind: ClassVar[str] = "joint_inverse_dynamics"
    block: ClassVar[type] = JointReferenceIK

    def model_knowledge(self, contact) -> str:
        return JointReferenceIK.MODEL_KNOWLEDGE

    def build(self, kit):
        """IK of the desired motion to joint references each servo period, then Drake's
        InverseDynamicsController with kp = wn², kd = 2 wn per joint; RMFC's ports.
        ``kit``: a ``ControllerKit``."""
        model = kit.model
        plant = model.arm.plant
        n = plant.num_positions()
        builder = DiagramBuilder()
        sampler = kit.add_servo_sampler(builder)
        references = builder.AddNamedSystem(
            "joint_references",
            JointReferenceIK(plant, model.arm.control_point, model.q0, self.servo_period, model.read_offset),
        )
        wn = self.wn
        controller = builder.AddNamedSystem(
            "inverse_dynamics",
            InverseDynamicsController(plant, [wn**2] * n, [0.0] * n, [2 * wn] * n, True),
        )
        builder.Connect(sampler.get_output_port(), controller.get_input_port_estimated_state())
        builder.Connect(references.GetOutputPort("desired_state"), controller.get_input_port_desired_state())
        builder.Connect(
            references.GetOutputPort("desired_acceleration"), controller.get_input_port_desired_acceleration()
        )
        readers = {"estimated_state": [sampler.get_input_port()]}
        readers |= {port: [references.GetInputPort(port)] for port in kit.trajectory_inputs}
        outputs = {"actuation": controller.get_output_port_control()} | kit.observed_wrench(builder, readers)
        return kit.finish(builder, readers, outputs, "joint_inverse_dynamics_controller")
