"""The RMFC controller as a Diagram: five stages, each a named block a script can swap."""

from __future__ import annotations

import dataclasses
from typing import Callable, Dict, Optional

import numpy as np
from pydrake.math import RigidTransform
from pydrake.systems.framework import Diagram, DiagramBuilder, PortDataType, System
from pydrake.systems.primitives import Adder

from rmfc.load import LoadModel
from rmfc.scenario import Scenario
from rmfc.systems.delay_tolerant_estimator import DelayTolerantEstimator
from rmfc.systems.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.load_matched_estimator import LoadMatchedEstimator
from rmfc.systems.mass_centre_error import MassCentreError
from rmfc.systems.mass_centre_pid_servo import MassCentrePidServo
from rmfc.systems.mass_centre_servo import MassCentreServo, paper_zeta
from rmfc.systems.null_space_posture import NullSpacePosture
from rmfc.systems.online_payload_estimator import OnlinePayloadEstimator
from rmfc.systems.applied_wrench_model import AppliedWrenchModel
from rmfc.systems.sample_aligner import SampleAligner
from rmfc.systems.sensor_tare import SensorTare
from rmfc.systems.wrist_gravity_model import WristGravityModel
from rmfc.systems.wrist_wrench_feedforward import WristWrenchFeedforward
from rmfc.diagrams.controller_ports import (
    REPORT_INPUTS,
    AddServoSampler,
    BuildController,
    ControllerModel,
    MakeControllerModel,
)
from rmfc.diagrams.arm_plant import ControlArm
from rmfc.diagrams.payload_experiment import identify_payload

#: Marks an abstract RigidTransform port in a stage's port table.
POSE = "RigidTransform"


class BlockError(ValueError):
    """A block given to MakeRmfcController that cannot take its stage's place."""


@dataclasses.dataclass
class StageArgs:
    """What a block factory gets: everything RMFC's stages are built from.

    ``plant`` is the controller's own model (kinematics; never simulated), with the
    frames ``sensor_frame`` (S) and ``control_point`` (C). ``load`` is the mass beyond
    S as the controller uses it (``payload.source``); ``arm_mass`` the sum of the
    moving links' masses (kg). ``initial_F_S_gravity`` is F_gw at ``q0`` (6, [moment;
    force] in S), the estimator's F_aw(0). ``compute_offset`` (s) is when, after its
    sensor sample, a compare-add runs (half a plant step).
    """

    scenario: Scenario
    plant: object
    sensor_frame: object
    control_point: object
    load: LoadModel
    arm_mass: float
    q0: np.ndarray
    gravity: np.ndarray
    initial_F_S_gravity: np.ndarray
    compute_offset: float


def StagePorts(n: int) -> Dict[str, tuple]:
    """slot -> (inputs, outputs), each {port name: size or POSE}, for n joints."""
    return {
        "mass_centre_error": (
            {"estimated_state": 2 * n, "X_WC_desired": POSE, "V_WC_desired": 6, "A_WC_desired": 6},
            {"X_me": 6, "Xdot_me": 6, "Xddot_md": 6},
        ),
        "servo": ({"X_me": 6, "Xdot_me": 6, "Xddot_md": 6}, {"F_S_desired": 6}),
        "wrist_gravity": ({"estimated_state": 2 * n}, {"F_S_gravity": 6}),
        "estimator": (
            {"F_S_desired": 6, "F_S_measured": 6, "F_S_gravity": 6},
            {"F_S_applied": 6, "F_S_observed": 6},
        ),
        "jacobian_transpose": ({"estimated_state": 2 * n, "F_S_applied": 6}, {"actuation": n}),
    }


#: The stage slots, in the order of the algorithm.
STAGES = tuple(StagePorts(0))

#: Slots that exist only when the scenario (or ``blocks=``) asks for them: slot ->
#: (inputs, outputs), as StagePorts. ``sensor_tare`` sits between the controller's
#: ``wrist_wrench`` input and the estimator's ``F_S_measured``.
OPTIONAL_STAGE_PORTS = {
    "sensor_tare": ({"estimated_state": None, "F_S_raw": 6}, {"F_S_measured": 6}),
}


def BlockName(system: System) -> str:
    """``module.Class`` of a block, as metrics.json reports it."""
    kind = type(system)
    return f"{kind.__module__}.{kind.__qualname__}"


def _mass_centre_error(a: StageArgs):
    return MassCentreError(a.plant, a.sensor_frame, a.load.X_SM, a.control_point.GetFixedPoseInBodyFrame())


def _paper_zeta(a: StageArgs) -> float:
    return paper_zeta(a.arm_mass, a.scenario.controller.m_g, a.load.mass)


# controller.damping -> zeta of the servo.
DAMPING = {
    "paper_zeta": _paper_zeta,
    "unit": lambda a: 1.0,
    "capped_zeta": lambda a: min(_paper_zeta(a), a.scenario.controller.zeta_max),
}


def _servo(a: StageArgs):
    ctrl = a.scenario.controller
    return MassCentreServo(a.load, ctrl.wn, DAMPING[ctrl.damping](a))


def _pid_servo(a: StageArgs):
    ctrl = a.scenario.controller

    def zeta_of_mass(m_e: float) -> float:  # the damping rule for a weighed load
        return DAMPING[ctrl.damping](dataclasses.replace(a, load=dataclasses.replace(a.load, mass=m_e)))

    hand_mass = INTEGRAL_SCALINGS[ctrl.integral_scaling](a)
    return MassCentrePidServo(
        a.load, ctrl.wn, DAMPING[ctrl.damping](a), ctrl.servo_period, ctrl.integral_time,
        ctrl.integral_limit, offset=a.compute_offset, zeta_of_mass=zeta_of_mass,
        hand_mass=hand_mass,
    )


# controller.integral_scaling -> the mass (kg) the pid servo's integral leaves out:
# none (full), or the hand's (the integral scales with the payload's share of m_e).
INTEGRAL_SCALINGS = {
    "full": lambda a: 0.0,
    "payload_share": lambda a: ControlArm(a.scenario.with_(**{"payload.mass": 0.0})).load.mass,
}


# controller.servo -> the block of stage 2.
SERVOS = {"pd": _servo, "pid": _pid_servo}

def _fixed_gain(a: StageArgs):
    ctrl = a.scenario.controller
    return ForceConvergentEstimator(
        ctrl.servo_period, a.scenario.sensor.period, ctrl.N, a.initial_F_S_gravity,
        ctrl.add_gain, compute_offset=a.compute_offset,
    )


def _load_matched_gain(a: StageArgs):
    ctrl = a.scenario.controller
    # loop_gain_ratio is per sensor sample: with N < dt/dS each step follows a longer
    # hold, and the ratio per step shrinks in proportion (docs/algorithm.md, section 16).
    ratio = ctrl.loop_gain_ratio * ctrl.N * a.scenario.sensor.period / ctrl.servo_period
    return LoadMatchedEstimator(
        ctrl.servo_period, a.scenario.sensor.period, ctrl.N, a.initial_F_S_gravity,
        a.arm_mass + ctrl.m_g, a.load.mass, ratio, min_gain=ctrl.add_gain,
        compute_offset=a.compute_offset, skip_stale=ctrl.skip_stale,
    )


# controller.loop_gain -> the force-convergent block with that gain on its compare-add
# (docs/algorithm.md, section 16).
LOOP_GAINS = {"fixed": _fixed_gain, "load_matched": _load_matched_gain}


def _force_convergent(a: StageArgs):
    return LOOP_GAINS[a.scenario.controller.loop_gain](a)


def _delay_tolerant(a: StageArgs):
    ctrl = a.scenario.controller
    return DelayTolerantEstimator(
        ctrl.servo_period, a.scenario.sensor.period, ctrl.N, a.initial_F_S_gravity,
        ctrl.add_gain, compute_offset=a.compute_offset,
    )


# controller.estimator -> its block (the ablations of stage 4).
ESTIMATORS = {
    "force_convergent": _force_convergent,
    "delay_tolerant": _delay_tolerant,
    "feedforward": lambda a: WristWrenchFeedforward(gravity_gain=1.0),
    "none": lambda a: WristWrenchFeedforward(gravity_gain=0.0),
}


def _tare(a: StageArgs, weigh: bool):
    hand = ControlArm(a.scenario.with_(**{"payload.mass": 0.0})).load if weigh else None
    return SensorTare(
        a.plant, a.sensor_frame, a.load, a.scenario.sensor.period,
        a.scenario.controller.tare_samples, weigh=weigh, hand=hand, gravity=a.gravity,
        offset=0.5 * a.compute_offset,  # after the sensor's sample, before the compare-add
    )


# controller.tare -> the block of the sensor_tare slot (None: no such slot).
TARES = {"none": None, "at_rest": lambda a: _tare(a, False), "weigh": lambda a: _tare(a, True)}


def DefaultBlocks(scenario: Scenario) -> Dict[str, Callable[[StageArgs], System]]:
    """slot -> factory of the block the scenario chooses for it."""
    ctrl = scenario.controller
    blocks = {
        "mass_centre_error": _mass_centre_error,
        "servo": SERVOS[ctrl.servo],
        "wrist_gravity": lambda a: WristGravityModel(a.plant, a.sensor_frame, a.load, a.gravity),
        "estimator": ESTIMATORS[ctrl.estimator],
        "jacobian_transpose": lambda a: JacobianTransposeMap(a.plant, a.sensor_frame),
    }
    if TARES[ctrl.tare] is not None:
        blocks["sensor_tare"] = TARES[ctrl.tare]
    return blocks


def _identified_load(model: ControllerModel) -> LoadModel:
    """Mass and centre of mass from static poses before the run; inertia as configured."""
    static = identify_payload(model.scenario, model.q0)[0]
    load = model.arm.load
    return LoadModel(static.mass, RigidTransform(load.X_SM.rotation(), static.com), load.I_M)


# payload.source -> the load the stages are built with (online starts from the model's).
LOAD_MODELS = {
    "configured": lambda model: model.arm.load,
    "identified": _identified_load,
    "online": lambda model: model.arm.load,
}


def MakeStageArgs(scenario: Scenario) -> StageArgs:
    """What MakeRmfcController gives each block factory, e.g. to test a block alone."""
    return _stage_args(MakeControllerModel(scenario))


def _stage_args(model: ControllerModel) -> StageArgs:
    arm, scenario = model.arm, model.scenario
    load = LOAD_MODELS[scenario.payload.source](model)
    return StageArgs(
        scenario=scenario, plant=arm.plant, sensor_frame=arm.sensor_frame,
        control_point=arm.control_point, load=load, arm_mass=arm.arm_mass, q0=model.q0,
        gravity=arm.gravity(), initial_F_S_gravity=arm.gravity_wrench(load, model.q0),
        compute_offset=0.5 * scenario.plant.time_step,
    )


def _ports_of(system: System, kind: str) -> dict:
    """name -> port, of the system's inputs or outputs."""
    count, get = (
        (system.num_input_ports(), system.get_input_port) if kind == "input"
        else (system.num_output_ports(), system.get_output_port)
    )
    return {get(i).get_name(): get(i) for i in range(count)}


def _check_port(who: str, kind: str, ports: dict, name: str, size) -> None:
    if name not in ports:
        raise BlockError(f"{who}: no {kind} port {name!r} (it has: {', '.join(ports) or 'none'})")
    port, vector = ports[name], ports[name].get_data_type() == PortDataType.kVectorValued
    if size == POSE:
        if vector:
            raise BlockError(f"{who}: {kind} port {name!r} must be abstract (a RigidTransform)")
    elif not vector or port.size() != size:
        got = f"size {port.size()}" if vector else "an abstract value"
        raise BlockError(f"{who}: {kind} port {name!r} has {got}, needs size {size}")


def _make_block(slot: str, factory, args: StageArgs, ports: tuple) -> System:
    system = factory(args)
    who = f"blocks[{slot!r}]"
    if not isinstance(system, System):
        raise BlockError(f"{who}: the factory returned {type(system).__name__}, not a pydrake System")
    who = f"{who} ({BlockName(system)})"
    for kind, spec in zip(("input", "output"), ports):
        declared = _ports_of(system, kind)
        for name, size in spec.items():
            _check_port(who, kind, declared, name, size)
    return system


def _resolve_blocks(scenario: Scenario, blocks: Optional[dict]) -> dict:
    factories = DefaultBlocks(scenario)
    unknown = sorted(set(blocks or {}) - set(factories) - set(OPTIONAL_STAGE_PORTS))
    if unknown:
        names = ", ".join([*STAGES, *OPTIONAL_STAGE_PORTS])
        raise BlockError(f"blocks[{unknown[0]!r}]: no such stage (stages: {names})")
    return factories | (blocks or {})


def _add_stages(builder, model: ControllerModel, blocks: Optional[dict]) -> dict:
    """Each stage's block, checked against its ports and added under its slot's name."""
    args = _stage_args(model)
    ports = StagePorts(model.arm.plant.num_velocities())
    if model.scenario.payload.source == "online":  # the online estimate feeds stage 3
        ports["wrist_gravity"][0]["load_mass_com"] = 4
    factories = _resolve_blocks(model.scenario, blocks)
    n = model.arm.plant.num_velocities()
    for slot, (inputs, outputs) in OPTIONAL_STAGE_PORTS.items():
        if slot in factories:
            ports[slot] = ({k: 2 * n if v is None else v for k, v in inputs.items()}, dict(outputs))
    if model.scenario.controller.tare == "weigh":  # the weighed load feeds stages 3 and 4
        ports["sensor_tare"][1]["load_mass_com"] = 4
    return {
        slot: builder.AddNamedSystem(slot, _make_block(slot, factories[slot], args, ports[slot]))
        for slot in ports
    }


def _add_null_space(builder, model: ControllerModel, actuation, readers):
    """J^T F_aw, plus the null-space posture term when controller.null_space is on."""
    ctrl, plant = model.scenario.controller, model.arm.plant
    if ctrl.null_space == "none":
        return actuation
    term = builder.AddNamedSystem(
        "null_space",
        NullSpacePosture(plant, model.arm.sensor_frame, model.q0, ctrl.null_space_stiffness,
                         ctrl.null_space_damping, ctrl.null_space),
    )
    readers["state_estimated"].append(term.get_input_port())
    total = builder.AddNamedSystem("actuation_sum", Adder(2, plant.num_actuators()))
    builder.Connect(actuation, total.get_input_port(0))
    builder.Connect(term.get_output_port(), total.get_input_port(1))
    return total.get_output_port()


def _add_online_estimator(builder, model: ControllerModel, gravity, readers) -> dict:
    """RLS on the sensor while the arm moves; its estimate feeds the gravity model."""
    scenario = model.scenario
    online = builder.AddNamedSystem(
        "payload_estimator",
        OnlinePayloadEstimator(
            model.arm.plant, model.arm.sensor_frame, scenario.sensor.period, model.arm.load,
            offset=model.read_offset,  # after the samples, before the compare-add
        ),
    )
    readers["state_estimated"].append(online.GetInputPort("estimated_state"))
    readers["wrist_wrench"].append(online.GetInputPort("F_S_measured"))
    builder.Connect(online.GetOutputPort("load_mass_com"), gravity.GetInputPort("load_mass_com"))
    return {"load_mass_com": online.GetOutputPort("load_mass_com")}


#: Ticks of history the delay-tolerant loop keeps to pair its two channels.
ALIGNER_DEPTH = 32


def _add_in_flight_model(builder, model: ControllerModel, stage: dict, readers: dict) -> None:
    """The delay-tolerant loop's inputs: the wrench and status of one instant
    (``aligner``), and what was applied then and what the sensor reads of it
    (``applied_wrench``). Whatever read the newest wrench reads the aligned one, and
    the gravity model the aligned state, so that F_o is the reading of one instant."""
    arm, dS = model.arm, model.scenario.sensor.period
    F0 = arm.gravity_wrench(arm.load, model.q0)
    aligner = builder.AddNamedSystem("aligner", SampleAligner(
        dS, 1.5 * model.read_offset, ALIGNER_DEPTH, model.x0, arm.holding_torque(model.q0), F0,
    ))
    applied = builder.AddNamedSystem("applied_wrench", AppliedWrenchModel(
        arm.plant, arm.sensor_frame, arm.load.spatial_inertia_matrix()
    ))
    for port in readers["wrist_wrench"]:
        builder.Connect(aligner.GetOutputPort("F_S_measured"), port)
    gravity_state = stage["wrist_gravity"].GetInputPort("estimated_state")
    readers["state_estimated"] = [p for p in readers["state_estimated"] if p is not gravity_state]
    for sink in (gravity_state, applied.GetInputPort("estimated_state")):
        builder.Connect(aligner.GetOutputPort("estimated_state"), sink)
    builder.Connect(aligner.GetOutputPort("actuation_reported_aligned"), applied.GetInputPort("actuation_reported"))
    for name in ("F_S_reported", "sensor_share"):
        builder.Connect(applied.GetOutputPort(name), stage["estimator"].GetInputPort(name))
    readers["wrist_wrench"] = [aligner.GetInputPort("wrist_wrench")]
    readers["state_estimated"].append(aligner.GetInputPort("state_estimated"))
    for name in REPORT_INPUTS:
        readers[name] = [aligner.GetInputPort(name)]


def _connect_tare(builder, model: ControllerModel, stage: dict, readers: dict) -> None:
    tare = stage["sensor_tare"]
    readers["wrist_wrench"] = [tare.GetInputPort("F_S_raw")]
    readers["state_estimated"].append(tare.GetInputPort("estimated_state"))
    builder.Connect(tare.GetOutputPort("F_S_measured"), stage["estimator"].GetInputPort("F_S_measured"))
    if model.scenario.controller.tare == "weigh":  # its mass replaces the model's in stages 3, 4
        for sink in (stage["wrist_gravity"], stage["estimator"], stage["servo"]):
            if sink.HasInputPort("load_mass_com"):
                builder.Connect(tare.GetOutputPort("load_mass_com"), sink.GetInputPort("load_mass_com"))


def MakeRmfcController(scenario: Scenario = None, blocks: Optional[dict] = None) -> Diagram:
    """RMFC for ``scenario`` (default: the paper's), as a Diagram named ``rmfc_controller``.

    .. pydrake_system::

        name: rmfc_controller
        input_ports:
        - state_estimated
        - wrist_wrench
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        output_ports:
        - actuation
        - F_S_desired
        - F_S_observed
        - F_S_applied
        - load_mass_com (payload.source online only)

    The controller builds its own model from the scenario (the arm's kinematics, the
    payload as it believes it) and never sees the simulated plant. Subsystems, by
    name: ``servo_encoders`` (the state sampled every servo period), the stages
    ``mass_centre_error``, ``servo``, ``wrist_gravity``, ``estimator``,
    ``jacobian_transpose``, and when configured ``null_space``, ``actuation_sum`` and
    ``payload_estimator``. ``docs/algorithm.md`` gives each stage's formulas.

    Ports: ``state_estimated`` [q; v] sampled every dS (2n); ``wrist_wrench`` the
    sensor's [moment; force] about S in S (N m, N); ``X_WC_desired`` (RigidTransform),
    ``V_WC_desired`` and ``A_WC_desired`` ([angular; linear] of C in W); ``actuation``
    the joint torques (n). The F_S_* outputs are F_mw, F_o and F_aw (6 each, in S).

    Args:
        scenario: an ``rmfc.scenario.Scenario`` whose controller is ``Rmfc``.
        blocks: slot -> factory, to replace the scenario's block in that slot. A factory
            takes a ``StageArgs`` and returns a System with the slot's ports
            (``StagePorts``); anything else is refused here with a BlockError naming
            the slot and the port.
    """
    scenario = scenario or Scenario()
    model = MakeControllerModel(scenario)
    builder = DiagramBuilder()
    servo_encoders = AddServoSampler(builder, model)
    stage = _add_stages(builder, model, blocks)
    pairs = (
        ("mass_centre_error", "X_me", "servo"), ("mass_centre_error", "Xdot_me", "servo"),
        ("mass_centre_error", "Xddot_md", "servo"), ("servo", "F_S_desired", "estimator"),
        ("wrist_gravity", "F_S_gravity", "estimator"), ("estimator", "F_S_applied", "jacobian_transpose"),
    )
    for source, port, sink in pairs:
        builder.Connect(stage[source].GetOutputPort(port), stage[sink].GetInputPort(port))
    builder.Connect(servo_encoders.get_output_port(), stage["mass_centre_error"].GetInputPort("estimated_state"))
    error = stage["mass_centre_error"]
    readers = {
        "state_estimated": [
            servo_encoders.get_input_port(),
            stage["wrist_gravity"].GetInputPort("estimated_state"),
            stage["jacobian_transpose"].GetInputPort("estimated_state"),
        ],
        "wrist_wrench": [stage["estimator"].GetInputPort("F_S_measured")],
        **{name: [error.GetInputPort(name)] for name in ("X_WC_desired", "V_WC_desired", "A_WC_desired")},
    }
    if "sensor_tare" in stage:  # the raw reading is tared before the force loop reads it
        _connect_tare(builder, model, stage, readers)
    if stage["estimator"].HasInputPort("F_S_reported"):  # it compares against the wrench in flight
        _add_in_flight_model(builder, model, stage, readers)
    actuation = _add_null_space(builder, model, stage["jacobian_transpose"].GetOutputPort("actuation"), readers)
    outputs = {
        "actuation": actuation,
        "F_S_desired": stage["servo"].GetOutputPort("F_S_desired"),
        "F_S_observed": stage["estimator"].GetOutputPort("F_S_observed"),
        "F_S_applied": stage["estimator"].GetOutputPort("F_S_applied"),
    }
    if scenario.payload.source == "online":
        outputs |= _add_online_estimator(builder, model, stage["wrist_gravity"], readers)
    return BuildController(builder, model, readers, outputs, "rmfc_controller")
