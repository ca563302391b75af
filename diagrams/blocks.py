"""The block registry: which block the scenario puts in each slot, and what it is built from."""

from __future__ import annotations

import dataclasses
import functools
from typing import Callable, Dict, Optional

import numpy as np
from pydrake.systems.framework import System

from rmfc.controller_config import (
    AtRest,
    CappedZeta,
    DelayTolerant,
    Feedforward,
    ForceConvergent,
    LoadMatched,
    NoEstimator,
    PaperZeta,
    Pd,
    Pid,
    Rmfc,
    UnitDamping,
    Weigh,
)
from rmfc.contact_config import ContactConfig, Surface
from rmfc.contact_task import face_normal
from rmfc.load import LoadModel
from rmfc.scenario import Scenario, ScenarioError
from rmfc.systems.robust.delay_tolerant_estimator import DelayTolerantEstimator
from rmfc.systems.stages.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.robust.load_matched_estimator import LoadMatchedEstimator
from rmfc.systems.stages.mass_centre_error import MassCentreError
from rmfc.systems.robust.mass_centre_pid_servo import MassCentrePidServo
from rmfc.systems.stages.mass_centre_servo import MassCentreServo, paper_zeta
from rmfc.systems.contact.hybrid_force_task import HybridForceTask
from rmfc.systems.robust.sensor_tare import SensorTare
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel
from rmfc.systems.stages.wrist_wrench_feedforward import WristWrenchFeedforward
from rmfc.diagrams.controller_ports import ControllerModel, MakeControllerModel
from rmfc.diagrams.slots import SLOTS, BlockError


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


def servo_load(a: StageArgs):
    """The load as stages 1 and 2 servo it: at its mass centre M (the paper's) or, with a
    force task, at the control point C, where the probe touches (``LoadModel.at``): a
    servo at M would let the hand pivot about a probe that friction holds."""
    if isinstance(a.contact, Surface):
        return a.load.at(a.control_point.GetFixedPoseInBodyFrame())
    return a.load


def _mass_centre_error(a: StageArgs):
    return MassCentreError(a.plant, a.sensor_frame, servo_load(a).X_SM, a.control_point.GetFixedPoseInBodyFrame())


def _paper_zeta(a: StageArgs) -> float:
    return paper_zeta(a.arm_mass, a.controller.m_g, a.load.mass)


def zeta(a: StageArgs, rule) -> float:
    """The servo's damping ratio by its rule (a servo config's ``damping``)."""
    return {
        PaperZeta: _paper_zeta,
        UnitDamping: lambda a: 1.0,
        CappedZeta: lambda a: min(_paper_zeta(a), rule.zeta_max),
    }[type(rule)](a)


def _servo(a: StageArgs, config: Pd):
    return MassCentreServo(servo_load(a), a.controller.wn, zeta(a, config.damping))


def _pid_servo(a: StageArgs, config: Pid):
    def zeta_of_mass(m_e: float) -> float:  # the damping rule for a weighed load
        return zeta(dataclasses.replace(a, load=dataclasses.replace(a.load, mass=m_e)), config.damping)

    # The mass (kg) the integral leaves out: none (full), or the hand's (the integral
    # scales with the payload's share of m_e).
    hand_mass = a.hand_load("controller.servo.integral_scaling payload_share").mass if config.integral_scaling == "payload_share" else 0.0
    ctrl = a.controller
    return MassCentrePidServo(
        servo_load(a), ctrl.wn, zeta(a, config.damping), ctrl.servo_period, config.integral_time,
        config.integral_limit, offset=a.compute_offset, zeta_of_mass=zeta_of_mass, hand_mass=hand_mass,
    )


def _compare_add(block):
    """The factory of a compare-add block of the paper's signature (fixed gain g)."""

    def make(a: StageArgs, config: ForceConvergent):
        ctrl = a.controller
        return block(ctrl.servo_period, a.sensor_period, ctrl.N, a.initial_F_S_gravity,
                     config.add_gain, compute_offset=a.compute_offset)

    return make


def _load_matched(a: StageArgs, config: LoadMatched):
    ctrl = a.controller
    # The ratio is per sensor sample: with N < dt/dS each step follows a longer hold,
    # and the ratio per step shrinks in proportion (docs/algorithm.md, section 16).
    ratio = config.ratio * ctrl.N * a.sensor_period / ctrl.servo_period
    return LoadMatchedEstimator(
        ctrl.servo_period, a.sensor_period, ctrl.N, a.initial_F_S_gravity,
        a.arm_mass + ctrl.m_g, a.load.mass, ratio, min_gain=config.min_gain,
        compute_offset=a.compute_offset, skip_stale=config.skip_stale,
    )


def _tare(a: StageArgs, config: AtRest):
    weigh = isinstance(config, Weigh)
    return SensorTare(
        a.plant, a.sensor_frame, a.load, a.sensor_period, config.samples, weigh=weigh,
        hand=a.hand_load("controller.tare !Weigh") if weigh else None, gravity=a.gravity,
        offset=0.5 * a.compute_offset,  # after the sensor's sample, before the compare-add
    )


def _force_task(a: StageArgs, config: Surface):
    return HybridForceTask(a.plant, a.sensor_frame, a.control_point, face_normal(config),
                           config.normal_damping * a.load.mass, config.damping_time)


#: config class -> factory(StageArgs, config) of its block: one line per block kind.
#: A config without an entry (NoTare, NoNullSpace) leaves its slot out.
FACTORIES = {
    Pd: _servo,
    Pid: _pid_servo,
    ForceConvergent: _compare_add(ForceConvergentEstimator),
    LoadMatched: _load_matched,
    DelayTolerant: _compare_add(DelayTolerantEstimator),
    Feedforward: lambda a, config: WristWrenchFeedforward(gravity_gain=1.0),
    NoEstimator: lambda a, config: WristWrenchFeedforward(gravity_gain=0.0),
    AtRest: _tare,
    Weigh: _tare,
    Surface: _force_task,
}

#: scenario slot key -> the controller slot its block fills.
SLOT_OF_KEY = {"servo": "servo", "estimator": "estimator", "tare": "sensor_tare"}


def Factory(config):
    """The block factory of a slot's config, taking StageArgs only."""
    if type(config) not in FACTORIES:
        raise BlockError(f"{type(config).__name__}: no block to build (it leaves its slot out)")
    return functools.partial(FACTORIES[type(config)], config=config)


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
        if type(config) in FACTORIES:
            blocks[slot] = Factory(config)
    if type(scenario.contact) in FACTORIES:
        blocks["force_task"] = Factory(scenario.contact)
    return {slot: blocks[slot] for slot in SLOTS if slot in blocks}


def ControllerLoad(model: ControllerModel, identified: Optional[LoadModel]) -> LoadModel:
    """The load the stages are built with: the model's (payload.source configured, and
    online, which starts from it) or, for ``identified``, the identification's result,
    which the caller runs first (``rmfc.diagrams.IdentifiedLoad``)."""
    source = model.scenario.payload.source
    if source != "identified":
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
