"""The scenario's checks that YAML cannot express: a rotation that is not a rotation,
periods that do not divide, a contact task its scenario cannot run. One function,
``validate``, runs them all after each field's bounds; the message names the key.
"""

import math

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

from rmfc.contact_config import ContactConfig
from rmfc.controller_config import INCH, MAX_LENGTH, ControllerConfig, Rmfc
from rmfc.scenario_schema import MAX_POSITION, PayloadConfig, PlantConfig, Scenario, SensorConfig, SetPoint, TrajectoryConfig
from rmfc.schema import ScenarioError, check_fields, non_finite


def require_free_space(scenario: Scenario, command: str) -> None:
    """ScenarioError for a contact task given to a command that runs free space only."""
    scenario.contact.require_free_space(command)


def set_point_pose(scenario: Scenario, index: int) -> RigidTransform:
    """The validated pose X_WC of one set point, in metres."""
    point = scenario.trajectory.set_points[index]
    rows = np.asarray(point.rows, dtype=float)
    scale = INCH if scenario.trajectory.length_unit == "inch" else 1.0
    return RigidTransform(RotationMatrix(rows[:, :3]), scale * rows[:, 3])


def set_point_poses(scenario: Scenario) -> list[RigidTransform]:
    return [set_point_pose(scenario, i) for i in range(len(scenario.trajectory.set_points))]


def _is_multiple(big: float, small: float) -> bool:
    if not (small > 0 and big > 0):
        return False
    ratio = big / small
    return math.isfinite(ratio) and abs(ratio - round(ratio)) < 1e-9 and round(ratio) >= 1


def _validate_set_point(point: SetPoint, key: str, check) -> None:
    check(bool(point.rows), f"{key}.rows", "missing required field")
    lengths = [len(row) for row in point.rows]
    check(lengths == [4, 4, 4], key, f"needs 3 rows of 4 numbers, got rows of {lengths}")
    rows = np.asarray(point.rows, dtype=float)
    R = rows[:, :3]
    check(bool(np.all(np.abs(rows[:, 3]) <= MAX_POSITION)), key, f"position beyond {MAX_POSITION:g} (length_unit)")
    off = np.max(np.abs(R @ R.T - np.eye(3)))
    det = np.linalg.det(R)
    check(
        off < 1e-6 and det > 0,
        key,
        f"rotation is not a rotation (max |R R^T - I| = {off:.3g}, det = {det:.3g})",
    )


def _validate_trajectory(traj: TrajectoryConfig, contact: ContactConfig, check) -> None:
    contact.check_set_points(traj.set_points, check)
    for i, point in enumerate(traj.set_points):
        check(bool(point.name), f"trajectory.set_points[{i}].name", "missing required field")
        _validate_set_point(point, f"trajectory.set_points[{i}] ({point.name})", check)
    check(
        traj.segment_time >= 2 * traj.transition_time,
        "trajectory.segment_time",
        f"{traj.segment_time} s is shorter than twice the transition time "
        f"({traj.transition_time} s)",
    )


def _validate_payload(payload: PayloadConfig, check) -> None:
    if payload.inertia:
        check(payload.mass > 0, "payload.inertia", "given for a payload of mass 0")
        I = sorted(payload.inertia)
        check(
            I[0] > 0 and I[0] + I[1] >= I[2],
            "payload.inertia",
            f"{payload.inertia} is not physically valid (needs positive moments with "
            "each at most the sum of the other two)",
        )


def _validate_controller(ctrl: ControllerConfig, sensor: SensorConfig, check) -> None:
    check(
        _is_multiple(ctrl.servo_period, sensor.period),
        "controller.servo_period",
        f"{ctrl.servo_period} s is not a multiple of sensor.period ({sensor.period} s)",
    )
    if isinstance(ctrl, Rmfc):
        steps = round(ctrl.servo_period / sensor.period)
        check(1 <= ctrl.N <= steps, "controller.N", f"must be in 1..{steps}, got {ctrl.N}")


def _validate_mounts(plant: PlantConfig, check) -> None:
    for key in ("base_pose", "sensor_pose"):
        check(max(map(abs, getattr(plant, key)[:3]), default=0) <= MAX_LENGTH, f"plant.{key}", f"beyond {MAX_LENGTH:g} m")
    check(bool(plant.sensor_link) or not plant.sensor_pose, "plant.sensor_pose", "given without plant.sensor_link")
    check(bool(plant.sensor_link) or not plant.hand_model, "plant.hand_model", "needs plant.sensor_link (where the hand mounts)")
    repeated = {name for name in plant.actuated_joints if plant.actuated_joints.count(name) > 1}
    check(not repeated, "plant.actuated_joints", f"{', '.join(sorted(repeated))} given twice")


def validate(scenario: Scenario, where: str = "scenario") -> None:
    """Checks each field's bounds, then what relates fields; the message names the key."""

    def check(condition: bool, key: str, what: str) -> None:
        if not condition:
            raise ScenarioError(f"{where}: {key}: {what}")

    bad = non_finite(scenario, "")
    check(bad is None, str(bad), "must be a finite number")
    try:
        check_fields(scenario)
    except ScenarioError as e:
        raise ScenarioError(f"{where}: {e}") from None
    _validate_trajectory(scenario.trajectory, scenario.contact, check)
    _validate_payload(scenario.payload, check)
    _validate_controller(scenario.controller, scenario.sensor, check)
    source, weighs = scenario.payload.source, getattr(getattr(scenario.controller, "tare", None), "weigh", False)
    check(
        source == "configured" or scenario.controller.kind == "rmfc",
        "payload.source",
        f"{source} needs controller.kind rmfc (the baselines take the configured model)",
    )
    check(
        source != "online" or not weighs,
        "controller.tare",
        "!Weigh and payload.source online both set the gravity model's load; choose one",
    )
    plant = scenario.plant
    check(
        _is_multiple(scenario.sensor.period, plant.time_step),
        "plant.time_step",
        f"{plant.time_step} s does not divide sensor.period ({scenario.sensor.period} s)",
    )
    _validate_mounts(plant, check)
    scenario.contact.validate(scenario, check, set_point_pose(scenario, 0))
