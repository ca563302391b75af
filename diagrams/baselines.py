"""The peers' controllers, added in place of RMFC (controller.kind), at the servo rate."""

from __future__ import annotations

import numpy as np
from pydrake.systems.controllers import InverseDynamicsController

from rmfc.scenario import Scenario
from rmfc.systems.jacobian_transpose_pd import JacobianTransposePD
from rmfc.systems.joint_reference_source import JointReferenceSource
from rmfc.systems.operational_space_controller import (
    OperationalSpaceController,
    task_space_inertia,
)
from rmfc.systems.zero_order_sampler import ZeroOrderSampler
from rmfc.diagrams.arm_plant import ArmPlant

TRAJECTORY_PORTS = ("X_WC_desired", "V_WC_desired", "A_WC_desired")


def _connect_task_space(builder, controller, samplers) -> dict:
    """State and trajectory sampled every servo period, like RMFC's servo sees them."""
    builder.Connect(samplers["servo_encoders"].get_output_port(), controller.GetInputPort("estimated_state"))
    for name in TRAJECTORY_PORTS:
        if controller.HasInputPort(name):
            builder.Connect(samplers["trajectory"].GetOutputPort(name), controller.GetInputPort(name))
    return {"actuation": controller.GetOutputPort("actuation")}


def AddOperationalSpaceController(builder, scenario: Scenario, arm: ArmPlant, model: ArmPlant, q0, samplers) -> dict:
    osc = OperationalSpaceController(model.plant, model.control_point, scenario.controller.wn)
    model.plant.SetDefaultPositions(q0)  # the posture of the null-space term
    return _connect_task_space(builder, builder.AddNamedSystem("osc", osc), samplers)


def AddJacobianTransposePD(builder, scenario: Scenario, arm: ArmPlant, model: ArmPlant, q0, samplers) -> dict:
    context = model.plant.CreateDefaultContext()
    model.plant.SetPositions(context, q0)
    # The stiffness is tuned once, at the start pose, in C's frame (as a user would).
    C = model.control_point
    Lambda0 = task_space_inertia(model.plant, context, C, expressed_in=C)
    pd = JacobianTransposePD(model.plant, C, scenario.controller.wn, Lambda0)
    return _connect_task_space(builder, builder.AddNamedSystem("jt_gravity", pd), samplers)


def AddJointInverseDynamics(builder, scenario: Scenario, arm: ArmPlant, model: ArmPlant, q0, samplers) -> dict:
    """IK of the path to joint references, sampled each servo period, then Drake's
    InverseDynamicsController with kp = wn^2, kd = 2 wn per joint."""
    ctrl, plant, n = scenario.controller, model.plant, model.plant.num_positions()
    references = builder.AddNamedSystem(
        "joint_references",
        JointReferenceSource(plant, model.control_point, samplers["trajectory"].path, q0, ctrl.servo_period),
    )
    held = {}
    for name, initial in (("desired_state", np.concatenate([q0, np.zeros(n)])), ("desired_acceleration", np.zeros(n))):
        held[name] = builder.AddNamedSystem(
            f"{name}_sampler", ZeroOrderSampler(ctrl.servo_period, initial, name, name)
        )
        builder.Connect(references.GetOutputPort(name), held[name].get_input_port())
    wn = ctrl.wn
    controller = builder.AddNamedSystem(
        "inverse_dynamics",
        InverseDynamicsController(plant, [wn**2] * n, [0.0] * n, [2 * wn] * n, True),
    )
    builder.Connect(samplers["servo_encoders"].get_output_port(), controller.get_input_port_estimated_state())
    builder.Connect(held["desired_state"].get_output_port(), controller.get_input_port_desired_state())
    builder.Connect(
        held["desired_acceleration"].get_output_port(), controller.get_input_port_desired_acceleration()
    )
    return {"actuation": controller.get_output_port_control()}


MODEL_KNOWLEDGE = {
    "rmfc": "load only (mass, centre of mass, inertia beyond the sensor) + arm kinematics",
    "osc": OperationalSpaceController.MODEL_KNOWLEDGE,
    "jt_gravity": JacobianTransposePD.MODEL_KNOWLEDGE,
    "joint_inverse_dynamics": JointReferenceSource.MODEL_KNOWLEDGE,
}
