"""Which block the scenario puts in each slot (each config's ``build``), and what it is built from."""

from __future__ import annotations

import dataclasses
from typing import Callable, Dict, Optional

import numpy as np
from pydrake.systems.framework import System

from rmfc.controller_config import PAYLOAD_SOURCES, SLOT_CONFIGS, Rmfc
from rmfc.contact_config import ContactConfig
from rmfc.load import LoadModel
from rmfc.scenario import Scenario, ScenarioError
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.stages.mass_centre_error import MassCentreError
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel
from rmfc.diagrams.controller_ports import ControllerModel, MakeControllerModel
from rmfc.diagrams.slots import SLOTS


@dataclasses.dataclass
class StageArgs:
    """What a block factory gets: everything RMFC's stages are built from.

    ``controller`` is the controller's section (N, wn, m_g, servo_period, each slot's
    config), ``sensor_period`` dS (s) and ``contact`` the contact section (the face as
    the controller believes it, and the force task). ``plant`` is the controller's own model
    (kinematics; never simulated), with the
    frames ``sensor_frame`` (S) and ``control_point`` (C). ``load`` is the mass beyond
    S as the controller uses it (``payload.source``); ``hand`` the hand's alone (None
    for a massless hand); ``arm_mass`` the sum of the moving links' masses (kg).
    ``initial_F_S_gravity`` is F_gw at ``q0`` (6, [moment; force] in S), the
    estimator's F_aw(0). ``compute_offset`` (s) is when, after its sensor sample, a
    compare-add runs (half a plant step).
    """

    controller: Rmfc
    sensor_period: float
    contact: ContactConfig
    plant: object
    sensor_frame: object
    control_point: object
    load: LoadModel
    hand: Optional[LoadModel]
    arm_mass: float
    q0: np.ndarray
    gravity: np.ndarray
    initial_F_S_gravity: np.ndarray
    compute_offset: float

    def hand_load(self, why: str) -> LoadModel:
        if self.hand is None:
            raise ScenarioError(f"{why}: the hand has no mass to leave out")
        return self.hand

    def servo_load(self) -> LoadModel:
        """The load as stages 1 and 2 servo it: at its mass centre M (the paper's) or,
        with a force task, at the control point C, where the probe touches
        (``LoadModel.at``): a servo at M would let the hand pivot about a probe that
        friction holds: the contact task's ``servo_load``."""
        return self.contact.servo_load(self.load, self.control_point.GetFixedPoseInBodyFrame())


def _mass_centre_error(a: StageArgs):
    return MassCentreError(a.plant, a.sensor_frame, a.servo_load().X_SM, a.control_point.GetFixedPoseInBodyFrame())


#: scenario slot key -> the controller slot its block fills. The factory is the config's
#: ``build``; a config with none (NoTare, NoNullSpace) leaves its slot out.
SLOT_OF_KEY = {key: {"tare": "sensor_tare"}.get(key, key) for key in SLOT_CONFIGS}


def ForceTaskFactory(config):
    """The force task's block factory, taking StageArgs only (``contact: !Surface``). The
    one slot whose block no config of its own chooses: ``contact`` is the task (the face,
    the force), and with a face there is one force task (``Surface.build_force_task``)."""
    return config.build_force_task


def DefaultBlocks(scenario: Scenario) -> Dict[str, Callable[[StageArgs], System]]:
    """slot -> factory of the block the scenario chooses for it."""
    ctrl = scenario.controller
    blocks = {
        "mass_centre_error": _mass_centre_error,
        "wrist_gravity": lambda a: WristGravityModel(a.plant, a.sensor_frame, a.load, a.gravity),
        "jacobian_transpose": lambda a: JacobianTransposeMap(a.plant, a.sensor_frame),
    }
    for key, slot in SLOT_OF_KEY.items():
        config = getattr(ctrl, key)
        if hasattr(config, "build"):
            blocks[slot] = config.build
    blocks |= scenario.contact.blocks()  # a contact task's force_task
    return {slot: blocks[slot] for slot in SLOTS if slot in blocks}


def ControllerLoad(model: ControllerModel, identified: Optional[LoadModel]) -> LoadModel:
    """The load the stages are built with: the model's (payload.source configured, and
    online, which starts from it) or, for ``identified``, the identification's result,
    which the caller runs first (``rmfc.diagrams.IdentifiedLoad``)."""
    source = model.scenario.payload.source
    if not PAYLOAD_SOURCES[source].identifies:
        if identified is not None:
            raise ScenarioError(f"payload.source: {source}, but an identified load was given")
        return model.arm.load
    if identified is None:
        raise ScenarioError(
            "payload.source: identified needs the identified load (MakeRmfcController(scenario, "
            "load=rmfc.diagrams.IdentifiedLoad(scenario)); MakeRmfcDiagram does this)"
        )
    return identified


def StageArgsOf(model: ControllerModel, load: LoadModel) -> StageArgs:
    arm, scenario = model.arm, model.scenario
    return StageArgs(
        controller=scenario.controller, sensor_period=scenario.sensor.period, contact=scenario.contact,
        plant=arm.plant, sensor_frame=arm.sensor_frame,
        control_point=arm.control_point, load=load, hand=arm.hand, arm_mass=arm.arm_mass,
        q0=model.q0, gravity=arm.gravity(), initial_F_S_gravity=arm.gravity_wrench(load, model.q0),
        compute_offset=model.compute_offset,
    )


def MakeStageArgs(scenario: Scenario, load: Optional[LoadModel] = None) -> StageArgs:
    """What MakeRmfcController gives each block factory, e.g. to test a block alone."""
    model = MakeControllerModel(scenario)
    return StageArgsOf(model, ControllerLoad(model, load))
