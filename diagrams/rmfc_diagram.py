"""The RMFC block diagram: Stanford arm plant, sampler, the controller and loggers."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput, Saturation

from rmfc.ik import solve_pose_ik
from rmfc.paul import PaulPath
from rmfc.scenario import Scenario, ScenarioError, set_point_poses, validate
from rmfc.diagrams.arm_plant import AddArmPlant, ArmPlant, ControlArm
from rmfc.diagrams.baselines import (
    AddJacobianTransposePD,
    AddJointInverseDynamics,
    AddOperationalSpaceController,
)
from rmfc.diagrams.rmfc_controller import AddRmfcController
from rmfc.systems.paul_trajectory_source import PaulTrajectorySource
from rmfc.systems.zero_order_sampler import ZeroOrderSampler

# How far along the path (s) the reachability check looks between IK solutions.
PATH_CHECK_STEP = 0.01

# controller.kind -> the function that adds it; each returns its ports to log by name.
CONTROLLERS = {
    "rmfc": AddRmfcController,
    "osc": AddOperationalSpaceController,
    "jt_gravity": AddJacobianTransposePD,
    "joint_inverse_dynamics": AddJointInverseDynamics,
}


def MakePaulPath(scenario: Scenario) -> PaulPath:
    traj = scenario.trajectory
    return PaulPath(set_point_poses(scenario), traj.segment_time, traj.transition_time)


def _ik(arm: ArmPlant, X_WC, q_guess, clip=True):
    X_SC = arm.control_point.GetFixedPoseInBodyFrame()
    return solve_pose_ik(arm.plant, arm.sensor_frame, X_WC @ X_SC.inverse(), q_guess, clip=clip)


def InitialPositions(scenario: Scenario, arm: ArmPlant, path: PaulPath) -> np.ndarray:
    """Joint positions that put the control point at the first set point, at rest."""
    q0, residual = _ik(arm, path.evaluate(0.0)[0], scenario.plant.initial_q)
    if residual > 1e-9:
        name = scenario.trajectory.set_points[0].name
        raise ScenarioError(
            f"trajectory.set_points[0] ({name}): out of reach from plant.initial_q "
            f"(pose error {residual:.3g} left by the IK)"
        )
    return q0


def _segment_name(scenario: Scenario, t: float) -> str:
    traj = scenario.trajectory
    names = [p.name for p in traj.set_points]
    i = int(np.clip((t - traj.transition_time) // traj.segment_time, 0, len(names) - 2))
    return f"between {names[i]} and {names[i + 1]}"


def CheckPathFeasible(scenario: Scenario, arm: ArmPlant, path: PaulPath, q0) -> None:
    """Follows the path by IK before simulating: every pose reachable within joint limits.

    Raises ScenarioError naming the segment, the time, and by how much it fails.
    """
    plant = arm.plant
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    q = q0
    for t in np.arange(0.0, path.duration + PATH_CHECK_STEP, PATH_CHECK_STEP):
        q, residual = _ik(arm, path.evaluate(min(t, path.duration))[0], q, clip=False)
        where = f"trajectory: {_segment_name(scenario, t)}, t = {t:.2f} s"
        if residual > 1e-6:
            raise ScenarioError(f"{where}: out of reach (pose error {residual:.3g} left by the IK)")
        excess = np.maximum(q - upper, lower - q)
        j = int(np.argmax(excess))
        if excess[j] > 0:
            joint = plant.get_joint(plant.GetJointIndices()[j]).name()
            revolute = plant.get_joint(plant.GetJointIndices()[j]).type_name() == "revolute"
            amount = f"{np.degrees(excess[j]):.2f} deg" if revolute else f"{excess[j]:.4f} m"
            raise ScenarioError(f"{where}: {joint} passes its limit by {amount}")


def _add_samplers(builder, scenario, arm, path, x0) -> dict:
    """The sampler: encoders every dS and every servo period, the trajectory every dt."""
    dS, dt = scenario.sensor.period, scenario.controller.servo_period
    samplers = {
        "trajectory": builder.AddNamedSystem("trajectory", PaulTrajectorySource(path, dt)),
        "encoders": builder.AddNamedSystem(
            "encoders", ZeroOrderSampler(dS, x0, "measured_state", "estimated_state")
        ),
        "servo_encoders": builder.AddNamedSystem(
            "servo_encoders", ZeroOrderSampler(dt, x0, "measured_state", "estimated_state")
        ),
    }
    for name in ("encoders", "servo_encoders"):
        builder.Connect(arm.plant.get_state_output_port(), samplers[name].get_input_port())
    return samplers


def _torque_limits(scenario: Scenario, arm: ArmPlant) -> np.ndarray:
    limits = np.asarray(scenario.plant.torque_limits or arm.effort_limits(), dtype=float)
    if len(limits) != arm.plant.num_actuators():
        raise ScenarioError(
            f"plant.torque_limits: needs {arm.plant.num_actuators()} numbers, got {len(limits)}"
        )
    return limits


def _add_actuation(builder, limits, arm, commanded):
    """Clamps the commanded actuation to the torque limits before the plant."""
    saturation = builder.AddNamedSystem("torque_limits", Saturation(-limits, limits))
    builder.Connect(commanded, saturation.get_input_port())
    builder.Connect(saturation.get_output_port(), arm.plant.get_actuation_input_port())
    return saturation.get_output_port()


def _plan(builder, scenario: Scenario):
    """Everything that can be refused before simulating: the scenario, model and path."""
    validate(scenario)
    arm = AddArmPlant(builder, scenario)
    path = MakePaulPath(scenario)
    q0 = InitialPositions(scenario, arm, path)
    CheckPathFeasible(scenario, arm, path, q0)
    return arm, path, q0, _torque_limits(scenario, arm)


def CheckScenario(scenario: Scenario) -> np.ndarray:
    """Raises ScenarioError for anything MakeRmfcDiagram would refuse, building nothing.

    Returns the start configuration q0 (the arm at the first set point).
    """
    return _plan(DiagramBuilder(), scenario)[2]


def MakeRmfcDiagram(scenario: Scenario = None, meshcat=None):
    """Builds the named diagram of ``scenario`` (default: the paper's RMFC scenario).

    Subsystems: ``plant``, ``scene_graph``, ``trajectory``, ``encoders`` (dS sampler),
    ``servo_encoders`` (dt sampler), the controller's stages (for RMFC:
    ``mass_centre_error``, ``servo``, ``wrist_gravity``, ``wrist_sensor``,
    ``estimator``, ``jacobian_transpose``), ``torque_limits``, and loggers every dS:
    ``state_log`` (plant state), ``actuation_log`` (commanded), ``applied_actuation_log``
    and, for RMFC, ``F_S_desired_log``, ``F_S_observed_log``, ``F_S_applied_log``,
    ``dropouts_log``. The default context is the paper's start: the arm at rest at the
    first set point, ``F_aw(0) = F_gw``. Meshcat is optional.
    """
    scenario = scenario or Scenario()
    builder = DiagramBuilder()
    arm, path, q0, limits = _plan(builder, scenario)
    plant = arm.plant
    plant.SetDefaultPositions(q0)
    x0 = np.concatenate([q0, np.zeros(plant.num_velocities())])
    samplers = _add_samplers(builder, scenario, arm, path, x0)
    model = ControlArm(scenario)
    logs = CONTROLLERS[scenario.controller.kind](builder, scenario, arm, model, q0, samplers)
    logs["applied_actuation"] = _add_actuation(builder, limits, arm, logs["actuation"])
    logs["state"] = plant.get_state_output_port()
    for name, port in logs.items():
        LogVectorOutput(port, builder, scenario.sensor.period).set_name(f"{name}_log")
    builder.ExportOutput(plant.get_state_output_port(), "plant_state")
    builder.ExportOutput(samplers["trajectory"].GetOutputPort("X_WC_desired"), "X_WC_desired")
    builder.ExportOutput(logs["actuation"], "actuation")
    if "F_S_applied" in logs:
        builder.ExportOutput(logs["F_S_applied"], "F_S_applied")
    if meshcat is not None:
        from rmfc.systems.meshcat_overlay import MeshcatOverlay

        MeshcatVisualizer.AddToBuilder(builder, arm.scene_graph, meshcat)
        overlay = builder.AddNamedSystem(
            "meshcat_overlay",
            MeshcatOverlay(meshcat, plant, arm.sensor_frame, arm.control_point, path),
        )
        builder.Connect(plant.get_state_output_port(), overlay.GetInputPort("plant_state"))
        builder.Connect(
            samplers["trajectory"].GetOutputPort("X_WC_desired"),
            overlay.GetInputPort("X_WC_desired"),
        )
        for name in ("F_S_desired", "F_S_observed"):  # a controller without them: no arrows
            if name in logs:
                builder.Connect(logs[name], overlay.GetInputPort(name))
    diagram = builder.Build()
    diagram.set_name(f"rmfc_{scenario.name}")
    return diagram
