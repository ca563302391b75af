"""The simulated arm: MultibodyPlant with the hand, the payload and the named frames."""

from __future__ import annotations

import dataclasses
from typing import Optional

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame
from pydrake.systems.framework import DiagramBuilder

from rmfc.load import LoadModel
from rmfc.spatial import gravity_holding_wrench
from rmfc.models import add_model_packages
from rmfc.models.payload import AddCubePayload
from rmfc.contact_config import NoContact
from rmfc.scenario import PayloadConfig, Scenario, ScenarioError
from rmfc.systems.lcm.joint_gravity import gravity_torque
from rmfc.diagrams.arm_model import DriveJoints, JointToParent, MountHand, ParseModel, WeldBase


@dataclasses.dataclass
class ArmPlant:
    """Handles into the finalized plant that the stages and the metrics use."""

    plant: object
    scene_graph: object
    sensor_frame: object  # S = the hand's body frame, at the flange E
    control_point: object  # C, fixed to the hand
    weld: object  # the joint that the physical wrist sensor reads
    load: LoadModel  # mass properties beyond S (hand + payload) in this plant
    hand: Optional[LoadModel]  # the hand's alone (None for a massless hand)
    arm_mass: float  # sum of the moving links' masses (kg), the paper's sum m_i
    owner: object = None  # the DiagramBuilder that owns a plant built for a controller

    def gravity(self) -> np.ndarray:
        """g in W (m/s^2), as the plant has it."""
        return self.plant.gravity_field().gravity_vector()

    def gravity_wrench(self, load: LoadModel, q) -> np.ndarray:
        """F_gw of ``load`` with the arm at ``q``: what a sensor holding it still reads."""
        context = self.plant.CreateDefaultContext()
        self.plant.SetPositions(context, q)
        R_WS = self.sensor_frame.CalcPoseInWorld(context).rotation()
        return gravity_holding_wrench(R_WS, load.X_SM.translation(), load.mass, self.gravity())

    def holding_torque(self, q) -> np.ndarray:
        """The actuator torques that hold the arm and what it carries still at ``q``:
        what a robot applies before its first command arrives (N m, N)."""
        return gravity_torque(self.plant, self.plant.CreateDefaultContext(), self.plant.MakeActuationMatrix().T, q)

    def effort_limits(self) -> np.ndarray:
        """Each actuator's effort limit from the model (N m or N)."""
        plant = self.plant
        return np.array([plant.get_joint_actuator(i).effort_limit() for i in plant.GetJointActuatorIndices()])


def _named(getter, key: str, name: str, instance):
    try:
        return getter(name, instance)
    except Exception:
        raise ScenarioError(f"{key}: no body or frame named {name!r} in the model") from None


def _sensor_weld(plant, hand):
    weld = JointToParent(plant, hand)
    if weld is None or weld.type_name() != "weld":
        raise ScenarioError(
            f"plant.hand_body: {hand.name()!r} must be welded to the last link (the sensor weld)"
        )
    return weld


def _require_serial(plant, base_body, hand) -> None:
    """Every moving joint must lie on the one path from the base to the hand."""
    joints = [plant.get_joint(j) for j in plant.GetJointIndices()]  # the hand's model too
    parent_joint = {j.child_body().index(): j for j in joints}
    on_path, body = set(), hand
    while body.index() != base_body.index():
        joint = parent_joint.get(body.index())
        if joint is None:
            raise ScenarioError(f"plant.hand_body: {hand.name()!r} is not connected to the base")
        on_path.add(joint.index())
        body = joint.parent_body()
    for joint in joints:
        if joint.num_velocities() > 0 and joint.index() not in on_path:
            raise ScenarioError(
                f"plant.model: not a serial chain: joint {joint.name()!r} is not between the "
                f"base and {hand.name()!r} (list the joints to drive in plant.actuated_joints; the others are welded)"
            )


def _require_actuated(plant, instance, model: str) -> None:
    """Every moving joint needs an actuator: the controllers command each one."""
    actuated = {plant.get_joint_actuator(i).joint().index() for i in plant.GetJointActuatorIndices()}
    bare = [
        plant.get_joint(j).name() for j in plant.GetJointIndices(instance)
        if plant.get_joint(j).num_velocities() > 0 and j not in actuated
    ]
    if bare:
        raise ScenarioError(
            f"plant.model: {model}: joint(s) without an actuator: {', '.join(bare)} (a URDF needs "
            "a <transmission> per joint, or list the driven ones in plant.actuated_joints)"
        )


def _beyond(plant, body) -> list:
    """``body`` and every body attached beyond it (welded: the rigid hand's subtree)."""
    children = {}
    for j in plant.GetJointIndices():
        joint = plant.get_joint(j)
        children.setdefault(joint.parent_body().index(), []).append(joint.child_body())
    found, todo = [], [body]
    while todo:
        found.append(todo.pop())
        todo += children.get(found[-1].index(), [])
    return found


def AddArmPlant(builder, scenario: Scenario, sampled_outputs: bool = True) -> ArmPlant:
    """Adds the arm of ``scenario.plant`` with its payload and frames, and finalizes it;
    its dynamics output ports sampled at its steps (Drake's default), else live."""
    config = scenario.plant
    # Drake's defaults, said: pairs with hydroelastic representations (a contact task's
    # face and probe, contact.model hydroelastic) meet in hydroelastic contact, all others
    # in point contact; the lagged approximation applies Hunt-Crossley dissipation to both.
    plant, scene_graph = AddMultibodyPlant(MultibodyPlantConfig(
        time_step=config.time_step, contact_model="hydroelastic_with_fallback",
        discrete_contact_approximation="lagged", use_sampled_output_ports=sampled_outputs), builder)
    parser = Parser(plant)
    add_model_packages(parser)
    instance, efforts = ParseModel(parser, config.model)
    hand_instance = ParseModel(parser, config.hand_model, "plant.hand_model")[0] if config.hand_model else instance
    base = _named(plant.GetFrameByName, "plant.base_frame", config.base_frame, instance)
    WeldBase(plant, base, config)
    hand = _named(plant.GetBodyByName, "plant.hand_body", config.hand_body, hand_instance)
    MountHand(plant, hand, config, instance)
    DriveJoints(plant, instance, config, efforts)
    payload = scenario.payload
    hand_bodies = _beyond(plant, hand)
    beyond_sensor = list(hand_bodies)
    if payload.mass > 0:
        beyond_sensor.append(AddCubePayload(plant, hand.body_frame(), payload, instance))
    X_SC = RigidTransform(np.asarray(scenario.controller.p_SC, dtype=float))
    control_point = plant.AddFrame(FixedOffsetFrame("control_point", hand.body_frame(), X_SC))
    scenario.contact.add_to_plant(plant, hand.body_frame(), X_SC)  # a task's face and probe
    plant.Finalize()
    _require_serial(plant, base.body(), hand)
    _require_actuated(plant, instance, config.model)

    context = plant.CreateDefaultContext()

    def mass_properties(bodies) -> LoadModel:
        return LoadModel.from_spatial_inertia(
            plant.CalcSpatialInertia(context, hand.body_frame(), [b.index() for b in bodies])
        )

    load = mass_properties(beyond_sensor)
    if not load.mass > 0:
        raise ScenarioError(
            f"plant.hand_body: nothing beyond the sensor has mass ({hand.name()!r} and the "
            "payload): the servo's M needs m_e > 0"
        )
    fixed = {b.index() for b in plant.GetBodiesWeldedTo(plant.world_body())}
    fixed |= {b.index() for b in beyond_sensor}
    arm_mass = sum(
        plant.get_body(i).default_mass() for i in plant.GetBodyIndices(instance) if i not in fixed
    )
    return ArmPlant(
        plant=plant,
        scene_graph=scene_graph,
        sensor_frame=hand.body_frame(),
        control_point=control_point,
        weld=_sensor_weld(plant, hand),
        load=load,
        hand=mass_properties(hand_bodies) if sum(b.default_mass() for b in hand_bodies) > 0 else None,
        arm_mass=arm_mass,
    )


def PerceivedPayload(payload: PayloadConfig, error) -> PayloadConfig:
    """The payload as a controller that knows it wrongly (controller.load_error) sees it."""
    if payload.mass == 0:
        return payload
    inertia = payload.inertia or [payload.mass * payload.edge**2 / 6] * 3  # solid cube
    return dataclasses.replace(
        payload,
        mass=payload.mass * error.mass_factor,
        p_SP=list(np.add(payload.p_SP, error.com_offset)),
        inertia=[I * error.inertia_factor for I in inertia],
    )


def ControlArm(scenario: Scenario) -> ArmPlant:
    """The controller's own model: the same arm and hand, the payload as it believes it.

    The plant lives in a builder of its own, never simulated; the simulated plant keeps
    the true payload, and the contact scene (the controller's model has no surface).
    """
    payload = PerceivedPayload(scenario.payload, scenario.controller.load_error)
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, dataclasses.replace(scenario, payload=payload, contact=NoContact()))
    arm.owner = builder
    return arm
