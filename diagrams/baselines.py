"""The peers' controllers, each a Diagram with RMFC's ports, at the servo rate."""

from __future__ import annotations

from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder

from rmfc.scenario import Scenario
from rmfc.systems.baselines.jacobian_transpose_pd import JacobianTransposePD
from rmfc.systems.baselines.joint_reference_ik import JointReferenceIK
from rmfc.systems.baselines.operational_space_controller import (
    OperationalSpaceController,
    task_space_inertia,
)
from rmfc.diagrams.controller_ports import (
    AddServoSampler,
    BuildController,
    ControllerModel,
    MakeControllerModel,
)

TRAJECTORY_PORTS = ("X_WC_desired", "V_WC_desired", "A_WC_desired")


def _task_space(model: ControllerModel, name: str, system) -> Diagram:
    """State and desired motion sampled every servo period, as RMFC's servo sees them."""
    builder = DiagramBuilder()
    sampler = AddServoSampler(builder, model)
    controller = builder.AddNamedSystem(name, system)
    builder.Connect(sampler.get_output_port(), controller.GetInputPort("estimated_state"))
    readers = {"estimated_state": [sampler.get_input_port()]}
    for port in TRAJECTORY_PORTS:
        if controller.HasInputPort(port):
            readers[port] = [controller.GetInputPort(port)]
    outputs = {"actuation": controller.GetOutputPort("actuation")}
    return BuildController(builder, model, readers, outputs, f"{name}_controller")


def MakeOscController(scenario: Scenario = None) -> Diagram:
    """Khatib's operational-space controller on the full model (robosuite's OSC), with
    the ports of ``MakeRmfcController``; its wrist_wrench input is not read."""
    model = MakeControllerModel(scenario or Scenario())
    model.arm.plant.SetDefaultPositions(model.q0)  # the posture of the null-space term
    osc = OperationalSpaceController(model.arm.plant, model.arm.control_point, model.scenario.controller.wn)
    return _task_space(model, "osc", osc)


def MakeJtGravityController(scenario: Scenario = None) -> Diagram:
    """Jᵀ PD with model gravity (FZI / Franka impedance), with RMFC's ports."""
    model = MakeControllerModel(scenario or Scenario())
    plant, C = model.arm.plant, model.arm.control_point
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, model.q0)
    # The stiffness is tuned once, at the start pose, in C's frame (as a user would).
    Lambda0 = task_space_inertia(plant, context, C, expressed_in=C)
    pd = JacobianTransposePD(plant, C, model.scenario.controller.wn, Lambda0)
    return _task_space(model, "jt_gravity", pd)


def MakeJointInverseDynamicsController(scenario: Scenario = None) -> Diagram:
    """IK of the desired motion to joint references each servo period, then Drake's
    InverseDynamicsController with kp = wn², kd = 2 wn per joint; RMFC's ports."""
    model = MakeControllerModel(scenario or Scenario())
    ctrl, plant = model.scenario.controller, model.arm.plant
    n = plant.num_positions()
    builder = DiagramBuilder()
    sampler = AddServoSampler(builder, model)
    references = builder.AddNamedSystem(
        "joint_references",
        JointReferenceIK(plant, model.arm.control_point, model.q0, ctrl.servo_period, model.read_offset),
    )
    wn = ctrl.wn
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
    readers |= {port: [references.GetInputPort(port)] for port in TRAJECTORY_PORTS}
    outputs = {"actuation": controller.get_output_port_control()}
    return BuildController(builder, model, readers, outputs, "joint_inverse_dynamics_controller")


MODEL_KNOWLEDGE = {
    "rmfc": "load only (mass, centre of mass, inertia beyond the sensor) + arm kinematics",
    "osc": OperationalSpaceController.MODEL_KNOWLEDGE,
    "jt_gravity": JacobianTransposePD.MODEL_KNOWLEDGE,
    "joint_inverse_dynamics": JointReferenceIK.MODEL_KNOWLEDGE,
}
