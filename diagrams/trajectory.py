"""The desired motion: Paul's path through the set points, and where the arm starts on it."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.ik import solve_pose_ik
from rmfc.paul import PaulPath
from rmfc.scenario import Scenario, ScenarioError, set_point_poses
from rmfc.spatial import rotation_vector
from rmfc.diagrams.arm_plant import ArmPlant, ControlArm

# How far along the path (s) the reachability check looks between IK solutions.
PATH_CHECK_STEP = 0.01


def MakePaulPath(scenario: Scenario) -> PaulPath:
    traj = scenario.trajectory
    return PaulPath(set_point_poses(scenario), traj.segment_time, traj.transition_time)


def MakePath(scenario: Scenario):
    """The scenario's path: Paul's through the set points or, for a contact task, its
    nominal plan (``ContactPlan``, the contact where the controller believes the face).
    Both have ``duration``, ``evaluate(t)`` and ``sample(times)``: the contact task's
    ``path``."""
    return scenario.contact.path(set_point_poses(scenario), scenario.trajectory)


def MakeTrajectorySource(scenario: Scenario, start_time: float = 0.0):
    """The path sampled every servo period from ``start_time`` (s), named ``trajectory``.

    Outputs ``X_WC_desired`` (RigidTransform), ``V_WC_desired`` and ``A_WC_desired``
    (6-vectors [angular; linear] in W), as every controller takes them. For a contact
    task, a ``ContactTaskSource`` (on the controller's own model of the arm), which
    also outputs ``force_command`` and ``phase`` and reads ``estimated_state`` and
    ``F_S_observed``.
    """
    period = scenario.controller.servo_period
    source = scenario.contact.trajectory_source(MakePath(scenario), period, start_time, lambda: ControlArm(scenario))
    source.set_name("trajectory")
    return source


def _ik(arm: ArmPlant, X_WC, q_guess, clip=True):
    X_SC = arm.control_point.GetFixedPoseInBodyFrame()
    return solve_pose_ik(arm.plant, arm.sensor_frame, X_WC @ X_SC.inverse(), q_guess, clip=clip)


def _left_by_ik(arm: ArmPlant, X_WC, q) -> str:
    """What the IK leaves at q: the position and the rotation parts of the pose error."""
    context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(context, q)
    X = arm.control_point.CalcPoseInWorld(context)
    position = np.linalg.norm(X.translation() - X_WC.translation())
    rotation = np.linalg.norm(rotation_vector(X_WC.rotation().inverse() @ X.rotation()))
    return f"position error {position:.3g} m, rotation error {np.degrees(rotation):.3g} deg left by the IK"


def InitialPositions(scenario: Scenario, arm: ArmPlant) -> np.ndarray:
    """Joint positions that put the control point at the first set point, at rest."""
    n = arm.plant.num_positions()
    if len(scenario.plant.initial_q) != n:
        raise ScenarioError(f"plant.initial_q: needs {n} numbers (the model's joints), got {len(scenario.plant.initial_q)}")
    X_WC = MakePath(scenario).evaluate(0.0)[0]
    q0, residual = _ik(arm, X_WC, scenario.plant.initial_q)
    if residual > 1e-9:
        name = scenario.trajectory.set_points[0].name
        raise ScenarioError(
            f"trajectory.set_points[0] ({name}): out of reach from plant.initial_q "
            f"({_left_by_ik(arm, X_WC, q0)})"
        )
    return q0


def _segment_name(scenario: Scenario, t: float) -> str:
    return scenario.contact.segment_name(MakePath(scenario), scenario.trajectory, t)


# What decides a path check: the arm, its control point and the path (not the load).
# A grid's runs share them; each process follows a path once.
_FEASIBLE_PATHS = set()


def CheckPathFeasible(scenario: Scenario, arm: ArmPlant, q0) -> None:
    """Follows the path by IK before simulating: every pose reachable within joint limits.

    Raises ScenarioError naming the segment, the time, and by how much it fails. A path
    found feasible is remembered (by the scenario's plant, trajectory and control point)
    for the rest of the process.
    """
    key = repr((scenario.plant, scenario.trajectory, scenario.controller.p_SC, scenario.contact))
    if key not in _FEASIBLE_PATHS:
        _follow_path(scenario, arm, q0)
        _FEASIBLE_PATHS.add(key)


def _follow_path(scenario: Scenario, arm: ArmPlant, q0) -> None:
    plant, path = arm.plant, MakePath(scenario)
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    limits = {"speed": plant.GetVelocityUpperLimits(), "acceleration": plant.GetAccelerationUpperLimits()}
    q, v = q0, None
    times = np.arange(0.0, path.duration + PATH_CHECK_STEP, PATH_CHECK_STEP)
    poses = path.sample(times)  # past the duration: at rest at the last set point
    for j, t in enumerate(times):
        X_WC = poses.pose(j)
        q_before, v_before = q, v
        q, residual = _ik(arm, X_WC, q, clip=False)
        where = f"trajectory: {_segment_name(scenario, t)}, t = {t:.2f} s"
        if residual > 1e-6:
            raise ScenarioError(f"{where}: out of reach ({_left_by_ik(arm, X_WC, q)})")
        excess = np.maximum(q - upper, lower - q)
        _require_within(plant, where, excess, lambda i, revolute: f"passes its limit by {_angle(excess[i], revolute)}")
        # the joints' speeds and accelerations: the IK's finite differences between samples
        v = None if j == 0 else (q - q_before) / PATH_CHECK_STEP
        a = None if v_before is None else (v - v_before) / PATH_CHECK_STEP
        for what, rate, unit in (("speed", v, "/s"), ("acceleration", a, "/s^2")):
            if rate is not None:
                limit = limits[what]
                _require_within(plant, where, np.abs(rate) - limit, lambda i, revolute: (
                    f"{what} {_rate(abs(rate[i]), revolute, unit)} passes its limit {_rate(limit[i], revolute, unit)}"
                ))


def _angle(x: float, revolute: bool) -> str:
    return f"{np.degrees(x):.2f} deg" if revolute else f"{x:.4f} m"


def _rate(x: float, revolute: bool, unit: str) -> str:
    return f"{x:.3f} {'rad' if revolute else 'm'}{unit}"


def _require_within(plant, where: str, excess, says) -> None:
    """Raises ScenarioError for the joint whose ``excess`` over a limit is largest, if it
    is positive: ``says(its index, whether it is revolute)`` says what."""
    i = int(np.argmax(excess))
    if excess[i] > 0:
        joints = [plant.get_joint(k) for k in plant.GetJointIndices()]
        joint = next(k for k in joints if k.num_velocities() and k.velocity_start() == i)
        raise ScenarioError(f"{where}: {joint.name()} {says(i, joint.type_name() == 'revolute')}")


def CheckContactForce(scenario: Scenario, arm: ArmPlant, limits, q0) -> None:
    """Raises ScenarioError when a contact task's force (its ``press``; none in free space) is beyond what the wrist sensor
    reads (its saturation, else the robot's reflex range) or what the actuators give
    (the torques that press with it at the nominal contact, with the arm's own weight)."""
    plan = MakePath(scenario)
    press = scenario.contact.press(plan)
    if press is None:  # free space: nothing pressed
        return
    force, X_WC, n = press
    plant, sensor = arm.plant, scenario.sensor
    weight = arm.load.mass * np.linalg.norm(arm.gravity())
    reach = min(sensor.saturation[3:]) if sensor.saturation else scenario.reflexes.max_force
    if force + weight > reach:
        raise ScenarioError(
            f"contact.force: {force:g} N with the load's weight ({weight:.1f} N) is beyond the "
            f"wrist sensor's range, {reach:g} N ({'sensor.saturation' if sensor.saturation else 'reflexes.max_force'})")
    q, _ = _ik(arm, X_WC, q0)
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    J = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, arm.control_point, np.zeros(3), plant.world_frame(), plant.world_frame())
    tau = arm.holding_torque(q) + plant.MakeActuationMatrix().T @ (J.T @ (-force * n))
    over = np.abs(tau) / limits
    j = int(np.argmax(over))
    if over[j] > 1:
        joint = plant.get_joint_actuator(plant.GetJointActuatorIndices()[j]).joint().name()
        raise ScenarioError(
            f"contact.force: {force:g} N at the nominal contact needs {abs(tau[j]):.1f} N m (N) on {joint}, "
            f"beyond its torque limit {limits[j]:g}")
