"""The arm's model file made ready for the station: parsed for free space, based, mounted.

A model from a library (example-robot-data's Panda or UR5) is not a Drake station: it
has no wrist sensor, its base may float or be welded to its own ``world`` link, a
gripper's fingers are joints, and a URDF without ``<transmission>`` elements gets no
actuators. The scenario's ``plant`` section says what to do, and this module does it:

- a URDF is parsed without its ``<collision>`` elements: the arm moves in free space
  (nothing here makes contact), and Drake 1.51 cannot take STL collision meshes; nor
  ``<mimic>`` (a gripper's coupled fingers, welded here);
- the base frame is welded to W at ``plant.base_pose`` (any joint the model has from
  its ``world`` link to the base is replaced);
- with ``plant.actuated_joints``, every other moving joint is welded at position 0 and
  each actuated joint without an actuator gets one, with the URDF's effort limit;
- with ``plant.sensor_link``, the hand is welded to that link at ``plant.sensor_pose``
  (replacing its own joint to its parent): that weld is the wrist sensor.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw

from rmfc.scenario import PlantConfig, ScenarioError

# Dropped from a URDF: collisions (free space); what Drake ignores with a warning on
# every parse; and <mimic>, whose coupler constraint would forbid welding the fingers
# (a controller here drives a serial chain, so no mimicking joint may move anyway).
_DROPPED = ("collision", "safety_controller", "calibration", "mimic")
# Drake reads its extensions by their literal prefix (drake:rotor_inertia, ...): keep it.
ET.register_namespace("drake", "http://drake.mit.edu")


def Pose(values) -> RigidTransform:
    """[x, y, z, roll, pitch, yaw] (m, rad) as a RigidTransform; empty = identity."""
    if not values:
        return RigidTransform()
    return RigidTransform(RollPitchYaw(values[3:]), np.asarray(values[:3], dtype=float))


def _file(parser, model: str, key: str) -> Path:
    try:
        return Path(parser.package_map().ResolveUrl(model) if "://" in model else model)
    except Exception as e:  # RuntimeError naming the unknown package
        raise ScenarioError(f"{key}: {model}: {' '.join(str(e).split())}") from None


def _free_space_urdf(path: Path, key: str) -> tuple[str, dict]:
    """The URDF's text without collisions (mesh paths made absolute), and each joint's
    effort limit from its ``<limit>``."""
    try:
        root = ET.parse(path).getroot()
    except ET.ParseError as e:
        raise ScenarioError(f"{key}: {path}: {e}") from None
    for parent in root.iter():
        for child in [c for c in parent if c.tag in _DROPPED]:
            parent.remove(child)
    for mesh in root.iter("mesh"):
        name = mesh.get("filename", "")
        if name and "://" not in name and not Path(name).is_absolute():
            mesh.set("filename", str((path.parent / name).resolve()))
    efforts = {
        joint.get("name"): float(joint.find("limit").get("effort"))
        for joint in root.iter("joint")
        if joint.find("limit") is not None and joint.find("limit").get("effort") is not None
    }
    return ET.tostring(root, encoding="unicode"), efforts


def ParseModel(parser, model: str, key: str = "plant.model"):
    """Adds ``model`` (URL or path); returns (its model instance, URDF effort limits)."""
    path = _file(parser, model, key)
    urdf = path.suffix.lower() == ".urdf"
    text, efforts = _free_space_urdf(path, key) if urdf else (None, {})
    try:
        (instance,) = parser.AddModelsFromString(text, "urdf") if urdf else parser.AddModels(file_name=str(path))
    except Exception as e:  # Drake's parser raises RuntimeError with the file's problem
        raise ScenarioError(f"{key}: {model}: {' '.join(str(e).split())}") from None
    return instance, efforts


def JointToParent(plant, body):
    """The joint whose child is ``body``, or None (the body is free or the world)."""
    return next(
        (plant.get_joint(j) for j in plant.GetJointIndices() if plant.get_joint(j).child_body().index() == body.index()),
        None,
    )


def WeldBase(plant, base_frame, config: PlantConfig) -> None:
    """Welds ``base_frame`` to W at ``plant.base_pose``, replacing a model's own world joint."""
    joint = JointToParent(plant, base_frame.body())
    if joint is not None and joint.parent_body().index() == plant.world_body().index():
        plant.RemoveJoint(joint)
    plant.WeldFrames(plant.world_frame(), base_frame, Pose(config.base_pose))


def DriveJoints(plant, instance, config: PlantConfig, efforts: dict) -> None:
    """``plant.actuated_joints`` get actuators; every other moving joint is welded at 0."""
    if not config.actuated_joints:
        return
    joints = {plant.get_joint(j).name(): plant.get_joint(j) for j in plant.GetJointIndices(instance)}
    unknown = [name for name in config.actuated_joints if name not in joints]
    if unknown:
        raise ScenarioError(f"plant.actuated_joints: no joint named {unknown[0]!r} in the model")
    actuated = {plant.get_joint_actuator(i).joint().name() for i in plant.GetJointActuatorIndices(instance)}
    for name, joint in joints.items():
        if joint.num_velocities() == 0:
            continue
        if name not in config.actuated_joints:
            if name in actuated:
                raise ScenarioError(f"plant.actuated_joints: {name!r} has an actuator in the model; list it")
            plant.RemoveJoint(joint)
            plant.WeldFrames(joint.frame_on_parent(), joint.frame_on_child())
        elif name not in actuated:
            plant.AddJointActuator(f"{name}_actuator", joint, efforts.get(name, np.inf))


def MountHand(plant, hand, config: PlantConfig, instance) -> None:
    """Welds the hand to ``plant.sensor_link`` at ``plant.sensor_pose``: the sensor weld."""
    if not config.sensor_link:
        return
    try:
        link = plant.GetBodyByName(config.sensor_link, instance)
    except Exception:
        raise ScenarioError(f"plant.sensor_link: no link named {config.sensor_link!r} in the model") from None
    joint = JointToParent(plant, hand)
    if joint is not None:
        if joint.num_velocities() > 0:
            raise ScenarioError(f"plant.hand_body: {hand.name()!r} moves on joint {joint.name()!r}; the hand must be rigid")
        plant.RemoveJoint(joint)
    plant.WeldFrames(link.body_frame(), hand.body_frame(), Pose(config.sensor_pose))
