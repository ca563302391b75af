"""The peers' controllers, each a Diagram with RMFC's ports, at the servo rate."""

from __future__ import annotations

from pydrake.systems.controllers import InverseDynamicsController
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Gain

from rmfc.contact_config import Surface
from rmfc.contact_task import face_normal
from rmfc.scenario import Scenario
from rmfc.systems.baselines.hybrid_operational_space_controller import HybridOperationalSpaceController
from rmfc.systems.baselines.jacobian_transpose_pd import JacobianTransposePD
from rmfc.systems.baselines.joint_reference_ik import JointReferenceIK
from rmfc.systems.baselines.operational_space_controller import (
    OperationalSpaceController,
    task_space_inertia,
)
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel
from rmfc.diagrams.controller_ports import (
    FORCE_INPUTS,
    TRAJECTORY_INPUTS,
    AddServoSampler,
    BuildController,
    ControllerModel,
    MakeControllerModel,
)


def _observed_wrench(builder: DiagramBuilder, model: ControllerModel, readers: dict) -> dict:
    """With a force task, ``F_S_observed`` = reading - F_gw (``wrist_gravity``, the
    controller's load): the net wrench that the task's guard reads, and a force loop,
    as RMFC's estimator observes it. Without one, nothing."""
    if not isinstance(model.scenario.contact, Surface):
        return {}
    arm = model.arm
    gravity = builder.AddNamedSystem("wrist_gravity", WristGravityModel(arm.plant, arm.sensor_frame, arm.load, arm.gravity()))
    negated = builder.AddNamedSystem("gravity_negated", Gain(-1.0, 6))
    observed = builder.AddNamedSystem("wrench_observed", Adder(2, 6))
    builder.Connect(gravity.GetOutputPort("F_S_gravity"), negated.get_input_port())
    builder.Connect(negated.get_output_port(), observed.get_input_port(1))
    readers["estimated_state"].append(gravity.GetInputPort("estimated_state"))
    readers["wrist_wrench"] = [observed.get_input_port(0)]
    return {"F_S_observed": observed.get_output_port()}


def _task_space(model: ControllerModel, name: str, system) -> Diagram:
    """State and desired motion sampled every servo period, as RMFC's servo sees them."""
    builder = DiagramBuilder()
    sampler = AddServoSampler(builder, model)
    controller = builder.AddNamedSystem(name, system)
    builder.Connect(sampler.get_output_port(), controller.GetInputPort("estimated_state"))
    readers = {"estimated_state": [sampler.get_input_port()]}
    for port in TRAJECTORY_INPUTS + FORCE_INPUTS:
        if controller.HasInputPort(port):
            readers[port] = [controller.GetInputPort(port)]
    outputs = {"actuation": controller.GetOutputPort("actuation")} | _observed_wrench(builder, model, readers)
    if controller.HasInputPort("F_S_observed"):
        builder.Connect(outputs["F_S_observed"], controller.GetInputPort("F_S_observed"))
    return BuildController(builder, model, readers, outputs, f"{name}_controller")


def _operational_space(model: ControllerModel):
    """OSC, or with a force task the hybrid OSC, with RMFC's force-task parameters."""
    plant, C, ctrl, contact = model.arm.plant, model.arm.control_point, model.scenario.controller, model.scenario.contact
    if not isinstance(contact, Surface):
        return OperationalSpaceController(plant, C, ctrl.wn)
    return HybridOperationalSpaceController(
        plant, C, ctrl.wn, model.arm.sensor_frame, face_normal(contact), contact.normal_damping * model.arm.load.mass,
        contact.damping_time, ctrl.servo_period, model.compute_offset,
    )


def MakeOscController(scenario: Scenario = None) -> Diagram:
    """Khatib's operational-space controller on the full model (robosuite's OSC), with
    the ports of ``MakeRmfcController``; its wrist_wrench input is read only by a force
    task's hybrid OSC (``HybridOperationalSpaceController``) and its guard."""
    model = MakeControllerModel(scenario or Scenario())
    model.arm.plant.SetDefaultPositions(model.q0)  # the posture of the null-space term
    return _task_space(model, "osc", _operational_space(model))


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
    readers |= {port: [references.GetInputPort(port)] for port in TRAJECTORY_INPUTS}
    outputs = {"actuation": controller.get_output_port_control()} | _observed_wrench(builder, model, readers)
    return BuildController(builder, model, readers, outputs, "joint_inverse_dynamics_controller")


MODEL_KNOWLEDGE = {
    "rmfc": "load only (mass, centre of mass, inertia beyond the sensor) + arm kinematics",
    "osc": OperationalSpaceController.MODEL_KNOWLEDGE,
    "jt_gravity": JacobianTransposePD.MODEL_KNOWLEDGE,
    "joint_inverse_dynamics": JointReferenceIK.MODEL_KNOWLEDGE,
}


def ModelKnowledge(scenario: Scenario) -> str:
    """What the controller of ``scenario`` knows and reads of the arm (metrics.json's
    ``model_knowledge``): its kind's, or in a force task the hybrid OSC's."""
    kind = scenario.controller.kind
    if kind == "osc" and isinstance(scenario.contact, Surface):
        return HybridOperationalSpaceController.MODEL_KNOWLEDGE
    return MODEL_KNOWLEDGE[kind]
