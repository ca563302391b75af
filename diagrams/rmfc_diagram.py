"""The RMFC block diagram: Stanford arm plant, sampler, the five stages and loggers."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import MeshcatVisualizer
from pydrake.math import RigidTransform
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from rmfc.ik import solve_pose_ik
from rmfc.paul import PaulPath
from rmfc.scenario import Scenario, ScenarioError, set_point_poses, validate
from rmfc.spatial import gravity_holding_wrench
from rmfc.diagrams.arm_plant import AddArmPlant, ArmPlant
from rmfc.systems.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.mass_centre_error import MassCentreError
from rmfc.systems.mass_centre_servo import MassCentreServo, paper_zeta
from rmfc.systems.paper_wrist_sensor import PaperWristSensor
from rmfc.systems.paul_trajectory_source import PaulTrajectorySource
from rmfc.systems.physical_wrist_sensor import PhysicalWristSensor
from rmfc.systems.wrist_gravity_model import WristGravityModel
from rmfc.systems.zero_order_sampler import ZeroOrderSampler

GRAVITY_W = np.array([0.0, 0.0, -9.81])


def MakePaulPath(scenario: Scenario) -> PaulPath:
    traj = scenario.trajectory
    return PaulPath(set_point_poses(scenario), traj.segment_time, traj.transition_time)


def InitialPositions(scenario: Scenario, arm: ArmPlant, path: PaulPath) -> np.ndarray:
    """Joint positions that put the control point at the first set point, at rest."""
    X_WC0 = path.evaluate(0.0)[0]
    X_SC = arm.control_point.GetFixedPoseInBodyFrame()
    q0, residual = solve_pose_ik(
        arm.plant, arm.sensor_frame, X_WC0 @ X_SC.inverse(), scenario.plant.initial_q
    )
    if residual > 1e-9:
        name = scenario.trajectory.set_points[0].name
        raise ScenarioError(
            f"trajectory.set_points[0] ({name}): out of reach from plant.initial_q "
            f"(pose error {residual:.3g} left by the IK)"
        )
    return q0


def _add_physical_sensor(builder, arm, scenario, F0):
    sensor = builder.AddNamedSystem(
        "wrist_sensor", PhysicalWristSensor(arm.plant, arm.weld, scenario.sensor.period, F0)
    )
    builder.Connect(arm.plant.get_reaction_forces_output_port(), sensor.get_input_port())
    return sensor


def _add_paper_sensor(builder, arm, scenario, F0):
    sensor = builder.AddNamedSystem(
        "wrist_sensor",
        PaperWristSensor(
            arm.plant, arm.sensor_frame, arm.load, scenario.sensor.period, F0, GRAVITY_W
        ),
    )
    builder.Connect(arm.plant.get_state_output_port(), sensor.get_input_port())
    return sensor


# The wrist-sensor models of the spec; each has one input and the F_S_measured output.
SENSOR_MODELS = {"physical": _add_physical_sensor, "paper": _add_paper_sensor}


def MakeRmfcDiagram(scenario: Scenario = None, meshcat=None):
    """Builds the named RMFC diagram of ``scenario`` (default: the paper's).

    Subsystems: ``plant``, ``scene_graph``, ``trajectory``, ``encoders`` (dS sampler),
    ``servo_encoders`` (dt sampler), ``mass_centre_error``, ``servo``,
    ``wrist_gravity``, ``wrist_sensor``, ``estimator``, ``jacobian_transpose``, and the
    loggers ``state_log`` (plant state), ``F_S_desired_log``, ``F_S_observed_log``,
    ``F_S_applied_log`` (every dS). The default context is the paper's start: the arm at
    rest at the first set point with ``F_aw(0) = F_gw``. Meshcat is optional.
    """
    scenario = scenario or Scenario()
    validate(scenario)
    ctrl, dS = scenario.controller, scenario.sensor.period
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, scenario)
    plant = arm.plant
    path = MakePaulPath(scenario)
    q0 = InitialPositions(scenario, arm, path)
    plant.SetDefaultPositions(q0)
    x0 = np.concatenate([q0, np.zeros(plant.num_velocities())])
    context = plant.CreateDefaultContext()
    R_WS0 = arm.sensor_frame.CalcPoseInWorld(context).rotation()
    F_gw0 = gravity_holding_wrench(R_WS0, arm.load.X_SM.translation(), arm.load.mass, GRAVITY_W)
    X_SC = arm.control_point.GetFixedPoseInBodyFrame()

    trajectory = builder.AddNamedSystem("trajectory", PaulTrajectorySource(path, ctrl.servo_period))
    encoders = builder.AddNamedSystem(
        "encoders", ZeroOrderSampler(dS, x0, "measured_state", "estimated_state")
    )
    servo_encoders = builder.AddNamedSystem(
        "servo_encoders", ZeroOrderSampler(ctrl.servo_period, x0, "measured_state", "estimated_state")
    )
    error = builder.AddNamedSystem(
        "mass_centre_error", MassCentreError(plant, arm.sensor_frame, arm.load.X_SM, X_SC)
    )
    zeta = paper_zeta(arm.arm_mass, ctrl.m_g, arm.load.mass)
    servo = builder.AddNamedSystem("servo", MassCentreServo(arm.load, ctrl.wn, zeta))
    gravity = builder.AddNamedSystem(
        "wrist_gravity", WristGravityModel(plant, arm.sensor_frame, arm.load, GRAVITY_W)
    )
    sensor = SENSOR_MODELS[scenario.sensor.model](builder, arm, scenario, F_gw0)
    estimator = builder.AddNamedSystem(
        "estimator",
        ForceConvergentEstimator(
            ctrl.servo_period, dS, ctrl.N, F_gw0, ctrl.add_gain,
            compute_offset=0.5 * scenario.plant.time_step,
        ),
    )
    jt = builder.AddNamedSystem("jacobian_transpose", JacobianTransposeMap(plant, arm.sensor_frame))

    for sampler in (encoders, servo_encoders):
        builder.Connect(plant.get_state_output_port(), sampler.get_input_port())
    builder.Connect(servo_encoders.get_output_port(), error.GetInputPort("estimated_state"))
    for name in ("X_WC_desired", "V_WC_desired", "A_WC_desired"):
        builder.Connect(trajectory.GetOutputPort(name), error.GetInputPort(name))
    for name in ("X_me", "Xdot_me", "Xddot_md"):
        builder.Connect(error.GetOutputPort(name), servo.GetInputPort(name))
    builder.Connect(encoders.get_output_port(), gravity.GetInputPort("estimated_state"))
    builder.Connect(servo.GetOutputPort("F_S_desired"), estimator.GetInputPort("F_S_desired"))
    builder.Connect(sensor.GetOutputPort("F_S_measured"), estimator.GetInputPort("F_S_measured"))
    builder.Connect(gravity.GetOutputPort("F_S_gravity"), estimator.GetInputPort("F_S_gravity"))
    builder.Connect(encoders.get_output_port(), jt.GetInputPort("estimated_state"))
    builder.Connect(estimator.GetOutputPort("F_S_applied"), jt.GetInputPort("F_S_applied"))
    builder.Connect(jt.GetOutputPort("actuation"), plant.get_actuation_input_port())

    logs = {
        "state_log": plant.get_state_output_port(),
        "F_S_desired_log": servo.GetOutputPort("F_S_desired"),
        "F_S_observed_log": estimator.GetOutputPort("F_S_observed"),
        "F_S_applied_log": estimator.GetOutputPort("F_S_applied"),
    }
    for name, port in logs.items():
        LogVectorOutput(port, builder, dS).set_name(name)
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(trajectory.GetOutputPort("X_WC_desired"), "X_WC_desired")
    builder.ExportOutput(estimator.GetOutputPort("F_S_applied"), "F_S_applied")
    builder.ExportOutput(jt.GetOutputPort("actuation"), "actuation")
    if meshcat is not None:
        MeshcatVisualizer.AddToBuilder(builder, arm.scene_graph, meshcat)
    diagram = builder.Build()
    diagram.set_name(f"rmfc_{scenario.name}")
    return diagram
