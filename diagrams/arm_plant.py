"""The simulated arm: MultibodyPlant with the hand, the payload and the named frames."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import AddMultibodyPlant, MultibodyPlantConfig
from pydrake.multibody.tree import FixedOffsetFrame

from rmfc.load import LoadModel
from rmfc.models import add_rmfc_package
from rmfc.models.payload import AddCubePayload
from rmfc.scenario import Scenario

BASE_BODY = "base"
HAND_BODY = "hand"
SENSOR_WELD = "wrist_sensor_weld"


@dataclasses.dataclass
class ArmPlant:
    """Handles into the finalized plant that the stages and the metrics use."""

    plant: object
    scene_graph: object
    sensor_frame: object  # S = the hand's body frame, at the flange E
    control_point: object  # C, fixed to the hand
    weld: object  # the joint that the physical wrist sensor reads
    load: LoadModel  # true mass properties beyond S (hand + payload)
    arm_mass: float  # sum of the moving links' masses (kg), the seed's sum m_i


def AddArmPlant(builder, scenario: Scenario) -> ArmPlant:
    """Adds the arm of ``scenario.plant`` with its payload and frames, and finalizes it."""
    plant, scene_graph = AddMultibodyPlant(
        MultibodyPlantConfig(time_step=scenario.plant.time_step), builder
    )
    parser = Parser(plant)
    add_rmfc_package(parser)
    (instance,) = parser.AddModels(url=scenario.plant.model)
    plant.WeldFrames(plant.world_frame(), plant.GetFrameByName(BASE_BODY, instance))
    hand = plant.GetBodyByName(HAND_BODY, instance)
    beyond_sensor = [hand]
    payload = scenario.payload
    if payload.mass > 0:
        beyond_sensor.append(
            AddCubePayload(
                plant, hand.body_frame(), payload.mass, payload.edge, payload.p_SP,
                payload.rpy_SP, instance,
            )
        )
    X_SC = RigidTransform(np.asarray(scenario.controller.p_SC, dtype=float))
    control_point = plant.AddFrame(FixedOffsetFrame("control_point", hand.body_frame(), X_SC))
    plant.Finalize()

    context = plant.CreateDefaultContext()
    load = LoadModel.from_spatial_inertia(
        plant.CalcSpatialInertia(context, hand.body_frame(), [b.index() for b in beyond_sensor])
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
        weld=plant.GetJointByName(SENSOR_WELD, instance),
        load=load,
        arm_mass=arm_mass,
    )
