"""Baseline: joint references by inverse kinematics of the desired control-point motion."""

from __future__ import annotations

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces
from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import BasicVector, DiagramBuilder

from rmfc.controller_common import ControllerCommon
from rmfc.leaf_system import LeafSystem
from rmfc.ik import solve_pose_ik
from rmfc.systems.baselines.operational_space_controller import DESIRED_MOTION, HeldUpdate
from rmfc.systems.stages.paul_trajectory_source import DeclareDesiredMotionInputPorts

# Largest pose error (rad, m) that the IK may leave at a sample.
IK_TOLERANCE = 1e-9


class JointReferenceStep:
    """The joint references' arithmetic, framework apart (``JointReferenceIK`` gives the
    formulas and takes the same arguments): ``step(plant_context, t, q_previous, X_WC_desired,
    V_WC_desired, A_WC_desired)`` -> ([q_d; qdot_d], qddot_d), at the time t (s) of the
    sample, which a failure names; ``initial`` = [q0; 0], at the instants ``period`` (s)
    from ``offset`` (s)."""

    def __init__(self, plant, control_frame, q0, period: float, offset: float = 0.0):
        self._plant, self._C, self._n = plant, control_frame, plant.num_positions()
        self.initial = np.concatenate([np.asarray(q0, dtype=float), np.zeros(self._n)])
        self.period, self.offset = period, offset

    def __call__(self, plant_context, t: float, q_previous, X_WC_d, V_WC_d, A_WC_d) -> tuple:
        plant, pc = self._plant, plant_context
        q, residual = solve_pose_ik(plant, self._C, X_WC_d, q_previous)
        if residual > IK_TOLERANCE:
            raise RuntimeError(
                f"JointReferenceIK: the IK of the desired pose fails at t = {t:.4f} s (pose error {residual:.3g} left)"
            )
        plant.SetPositions(pc, q)
        W = plant.world_frame()
        J = plant.CalcJacobianSpatialVelocity(pc, JacobianWrtVariable.kV, self._C, np.zeros(3), W, W)
        J_pinv = np.linalg.pinv(J)
        v = J_pinv @ V_WC_d
        plant.SetVelocities(pc, v)
        Jdot_v = plant.CalcBiasSpatialAcceleration(
            pc, JacobianWrtVariable.kV, self._C, np.zeros(3), W, W
        ).get_coeffs()
        return np.concatenate([q, v]), J_pinv @ (A_WC_d - Jdot_v)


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
    is [q0; 0; 0], the arm at rest. The arithmetic is ``step`` (``JointReferenceStep``,
    whose arguments it takes).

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
        self.step = JointReferenceStep(plant, control_frame, q0, period, offset)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._n = plant.num_positions()
        self._desired_motion = DeclareDesiredMotionInputPorts(self)
        # Discrete state, one group each: [q_d; v_d] (2n) and a_d (n), held between samples.
        self._desired = self.DeclareDiscreteState(BasicVector(self.step.initial))
        self._acceleration = self.DeclareDiscreteState(self._n)
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._sample)
        self.DeclareStateOutputPort("desired_state", self._desired)
        self.DeclareStateOutputPort("desired_acceleration", self._acceleration)

    def _sample(self, context, discrete_state):
        q_previous = context.get_discrete_state(self._desired).value()[: self._n]
        x_d, a_d = self.step(self._plant_context, context.get_time(), q_previous,
                             *(port.Eval(context) for port in self._desired_motion))
        discrete_state.set_value(self._desired, x_d)
        discrete_state.set_value(self._acceleration, a_d)


class JointInverseDynamicsStep:
    """The whole baseline's arithmetic, framework apart: ``JointReferenceStep``'s
    references, held between its samples (``held`` = [q_d; qdot_d; qddot_d], a
    ``HeldUpdate``), and the torques Drake's ``InverseDynamicsController`` makes of them
    with kp, kd per joint and ki = 0: ``step(plant_context, x, held)`` = ID(x, vdot*),
    ``vdot* = (kp (q_d - q) + kd (qdot_d - v)) + qddot_d`` summed in the order of its PID and
    its adder, ID the plant's inverse dynamics with its force elements (gravity), as
    Drake's ``InverseDynamics`` computes it, in generalized forces (one actuator per joint).

    Args:
        references: the IK's step (``JointReferenceIK.step``).
        plant: the full model of arm and load.
        kp, kd: the gains per joint (1/s^2, 1/s).
    """

    reads = ()

    def __init__(self, references: JointReferenceStep, plant, kp, kd):
        self._references, self._plant, self._n = references, plant, plant.num_positions()
        self._kp, self._kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        self._forces = MultibodyForces(plant)  # scratch: each call overwrites it
        initial = np.concatenate([references.initial, np.zeros(self._n)])
        self.held = HeldUpdate(initial, references.period, references.offset, DESIRED_MOTION, self._sample)

    def _sample(self, plant_context, t, held, x, X_WC_d, V_WC_d, A_WC_d) -> np.ndarray:
        """The references of the desired motion's sample (the state x unused)."""
        return np.concatenate(self._references(plant_context, t, held[: self._n], X_WC_d, V_WC_d, A_WC_d))

    def __call__(self, plant_context, x, held) -> np.ndarray:
        n, plant = self._n, self._plant
        error = held[: 2 * n] - x
        vdot = (self._kp * error[:n] + self._kd * error[n:]) + held[2 * n:]
        plant.SetPositionsAndVelocities(plant_context, x)
        plant.CalcForceElementsContribution(plant_context, self._forces)
        return plant.CalcInverseDynamics(plant_context, vdot, self._forces)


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
        InverseDynamicsController with kp = wn², kd = 2 wn per joint; RMFC's ports; for
        ``controller_tick: fused``, their steps in one system (``JointInverseDynamicsStep``).
        ``kit``: a ``ControllerKit``."""
        model = kit.model
        plant = model.arm.plant
        n = plant.num_positions()
        references = JointReferenceIK(plant, model.arm.control_point, model.q0, self.servo_period, model.read_offset)
        kp, kd = [self.wn**2] * n, [2 * self.wn] * n
        step = JointInverseDynamicsStep(references.step, plant, kp, kd)
        return kit.controller("joint_inverse_dynamics", step, lambda: self._stages(kit, references, kp, kd))

    @staticmethod
    def _stages(kit, references: JointReferenceIK, kp, kd):
        """The stage Diagram: the servo sampler, ``joint_references`` and ``inverse_dynamics``."""
        plant = kit.model.arm.plant
        builder = DiagramBuilder()
        sampler = kit.add_servo_sampler(builder)
        builder.AddNamedSystem("joint_references", references)
        controller = builder.AddNamedSystem(
            "inverse_dynamics", InverseDynamicsController(plant, kp, [0.0] * len(kp), kd, True),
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
