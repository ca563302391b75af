"""The RMFC controller as a Diagram: five stages, each a named block a script can swap."""

from __future__ import annotations

from typing import Optional

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder

from rmfc.contact_config import Surface
from rmfc.load import LoadModel
from rmfc.scenario import Scenario, ScenarioError
from rmfc.systems.extensions.online_payload_estimator import OnlinePayloadEstimator
from rmfc.systems.robust.applied_wrench_model import AppliedWrenchModel
from rmfc.systems.robust.sample_aligner import SampleAligner
from rmfc.systems.stages.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.stages.fused_tick import FusedRmfcTick, RmfcTick
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.stages.mass_centre_error import MassCentreError
from rmfc.systems.stages.mass_centre_servo import MassCentreServo
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel
from rmfc.diagrams.blocks import ControllerLoad, DefaultBlocks, StageArgsOf
from rmfc.diagrams.controller_ports import (
    REPORT_INPUTS,
    AddServoSampler,
    BuildController,
    ControllerModel,
    MakeControllerModel,
    ServoSampler,
)
from rmfc.diagrams.slots import LOAD, SLOTS, BlockError, BlockName, CheckBlock


def _resolve_blocks(scenario: Scenario, blocks: Optional[dict]) -> dict:
    factories = DefaultBlocks(scenario)
    unknown = sorted(set(blocks or {}) - set(SLOTS))
    if unknown:
        raise BlockError(f"blocks[{unknown[0]!r}]: no such slot (slots: {', '.join(SLOTS)})")
    return factories | (blocks or {})


def _make_stages(model: ControllerModel, load: LoadModel, blocks: Optional[dict]) -> dict:
    """Each slot's block, checked against its slot's ports."""
    args = StageArgsOf(model, load)
    n = model.arm.plant.num_velocities()
    return {slot: CheckBlock(slot, factory(args), n) for slot, factory in _resolve_blocks(model.scenario, blocks).items()}


def _add_stages(builder, model: ControllerModel, load: LoadModel, blocks: Optional[dict]) -> dict:
    """Each slot's block, checked against its slot's ports and added under its name."""
    return {slot: builder.AddNamedSystem(slot, block) for slot, block in _make_stages(model, load, blocks).items()}


def _add_null_space(builder, model: ControllerModel, stage: dict, readers):
    """J^T F_aw, plus the ``null_space`` block's torques when there is one."""
    actuation = stage["jacobian_transpose"].GetOutputPort("actuation")
    if "null_space" not in stage:
        return actuation
    term = stage["null_space"]
    readers["estimated_state"].append(term.GetInputPort("estimated_state"))
    total = builder.AddNamedSystem("actuation_sum", Adder(2, model.arm.plant.num_actuators()))
    builder.Connect(actuation, total.get_input_port(0))
    builder.Connect(term.GetOutputPort("actuation"), total.get_input_port(1))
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
    readers["estimated_state"].append(online.GetInputPort("estimated_state"))
    readers["wrist_wrench"].append(online.GetInputPort("F_S_measured"))
    _connect_load(builder, online.GetOutputPort("load_mass_com"), [gravity], "payload.source online")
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
    readers["estimated_state"] = [p for p in readers["estimated_state"] if p is not gravity_state]
    for sink in (gravity_state, applied.GetInputPort("estimated_state")):
        builder.Connect(aligner.GetOutputPort("estimated_state"), sink)
    builder.Connect(aligner.GetOutputPort("actuation_reported_aligned"), applied.GetInputPort("actuation_reported"))
    for name in ("F_S_reported", "sensor_share"):
        builder.Connect(applied.GetOutputPort(name), stage["estimator"].GetInputPort(name))
    readers["wrist_wrench"] = [aligner.GetInputPort("wrist_wrench")]
    readers["estimated_state"].append(aligner.GetInputPort("estimated_state"))
    for name in REPORT_INPUTS:
        readers[name] = [aligner.GetInputPort(name)]


def _connect_force_task(builder, servo_encoders, stage: dict, readers: dict, applied):
    """The force task between the servo and the estimator, reading the state at the
    servo's instants as the servo does; returns F_aw with the task's damping added."""
    task = stage["force_task"]
    builder.Connect(stage["servo"].GetOutputPort("F_S_desired"), task.GetInputPort("F_S_motion"))
    builder.Connect(servo_encoders.get_output_port(), task.GetInputPort("estimated_state"))
    readers["force_command"] = [task.GetInputPort("force_command")]
    readers["V_WC_desired"].append(task.GetInputPort("V_WC_desired"))
    builder.Connect(applied, task.GetInputPort("F_S_applied"))
    return task.GetOutputPort("F_S_damped")


def _connect_tare(builder, model: ControllerModel, stage: dict, readers: dict) -> None:
    tare = stage["sensor_tare"]
    readers["wrist_wrench"] = [tare.GetInputPort("F_S_raw")]
    readers["estimated_state"].append(tare.GetInputPort("estimated_state"))
    builder.Connect(tare.GetOutputPort("F_S_measured"), stage["estimator"].GetInputPort("F_S_measured"))
    if model.scenario.controller.tare.weigh:  # its mass replaces the model's
        if not tare.HasOutputPort("load_mass_com"):
            raise BlockError(f"blocks['sensor_tare'] ({BlockName(tare)}): controller.tare !Weigh reads "
                             "its optional output 'load_mass_com', which it lacks")
        sinks = [stage[s] for s in ("wrist_gravity", "estimator", "servo")]
        _connect_load(builder, tare.GetOutputPort("load_mass_com"), sinks, "controller.tare !Weigh")


def _connect_load(builder, source, sinks, why: str) -> None:
    """A weighed load to each block that takes its slot's optional ``load_mass_com``;
    the gravity model (the first sink) must: the load is what it models."""
    (name,) = LOAD
    if not sinks[0].HasInputPort(name):
        raise BlockError(f"blocks['wrist_gravity'] ({BlockName(sinks[0])}): {why} feeds its {name!r}, which it lacks")
    for sink in sinks:
        if sink.HasInputPort(name):
            builder.Connect(source, sink.GetInputPort(name))


def MakeRmfcController(scenario: Optional[Scenario] = None, blocks: Optional[dict] = None,
                       load: Optional[LoadModel] = None) -> Diagram:
    """RMFC for ``scenario`` (default: the paper's), as a Diagram named ``rmfc_controller``.

    .. pydrake_system::

        name: rmfc_controller
        input_ports:
        - estimated_state
        - wrist_wrench
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        - actuation_reported
        - state_time
        - wrench_time
        - force_command
        output_ports:
        - actuation
        - F_S_desired
        - F_S_observed
        - F_S_applied
        - load_mass_com (optional)

    The controller builds its own model from the scenario (the arm's kinematics, the
    payload as it believes it) and never sees the simulated plant. Subsystems, by
    name: ``servo_encoders`` (the state sampled every servo period), the slots
    ``mass_centre_error``, ``servo``, ``wrist_gravity``, ``estimator``,
    ``jacobian_transpose``, with ``controller.tare`` ``sensor_tare`` and with
    ``contact: !Surface`` ``force_task`` (between the servo and the estimator), with
    ``controller.null_space`` ``null_space`` and ``actuation_sum``; when configured
    ``payload_estimator``
    (``payload.source: online``), ``aligner`` and ``applied_wrench`` (an estimator that
    reads the wrench in flight); an ``unused_<input>`` sink for each input this
    controller does not read. ``docs/algorithm.md`` gives each stage's formulas.

    Ports: ``estimated_state`` [q; v] sampled every dS (2n); ``wrist_wrench`` the
    sensor's [moment; force] about S in S (N m, N); ``X_WC_desired`` (RigidTransform),
    ``V_WC_desired`` and ``A_WC_desired`` ([angular; linear] of C in W); the robot's
    reports ``actuation_reported`` (the torques applied, n) and the stamps
    ``state_time`` and ``wrench_time`` (s), read only by the delay-tolerant loop;
    ``force_command`` [s; f_d] of a force task (``contact: !Surface``), read by the
    ``force_task`` block;
    ``actuation`` the joint torques (n). The F_S_* outputs are F_mw, F_o and F_aw (6
    each, in S); ``load_mass_com`` [m_e; p_SM] (4), with ``payload.source: online`` only.

    Args:
        scenario: an ``rmfc.scenario.Scenario`` whose controller is ``Rmfc``.
        blocks: slot -> factory, to replace the scenario's block in that slot. A factory
            takes a ``rmfc.diagrams.blocks.StageArgs`` and returns a System with its
            slot's ports (``rmfc.diagrams.slots.SLOTS``), and only those; anything else
            is refused here with a BlockError naming the slot and the port.
        load: the identified load, for ``payload.source: identified`` only
            (``rmfc.diagrams.IdentifiedLoad``, which MakeRmfcDiagram runs first).
    """
    scenario = scenario or Scenario()
    model = MakeControllerModel(scenario)
    builder = DiagramBuilder()
    servo_encoders = AddServoSampler(builder, model)
    stage = _add_stages(builder, model, ControllerLoad(model, load), blocks)
    # F_mw: the servo's, or with a force task the servo's with the face's normal handed
    # over to the commanded force.
    desired = stage.get("force_task", stage["servo"]).GetOutputPort("F_S_desired")
    pairs = (
        ("mass_centre_error", "X_me", "servo"), ("mass_centre_error", "Xdot_me", "servo"),
        ("mass_centre_error", "Xddot_md", "servo"),
        ("wrist_gravity", "F_S_gravity", "estimator"),
    )
    for source, port, sink in pairs:
        builder.Connect(stage[source].GetOutputPort(port), stage[sink].GetInputPort(port))
    builder.Connect(desired, stage["estimator"].GetInputPort("F_S_desired"))
    applied = stage["estimator"].GetOutputPort("F_S_applied")
    builder.Connect(servo_encoders.get_output_port(), stage["mass_centre_error"].GetInputPort("estimated_state"))
    error = stage["mass_centre_error"]
    readers = {
        "estimated_state": [
            servo_encoders.get_input_port(),
            stage["wrist_gravity"].GetInputPort("estimated_state"),
            stage["jacobian_transpose"].GetInputPort("estimated_state"),
        ],
        "wrist_wrench": [stage["estimator"].GetInputPort("F_S_measured")],
        **{name: [error.GetInputPort(name)] for name in ("X_WC_desired", "V_WC_desired", "A_WC_desired")},
    }
    if "force_task" in stage:
        if not isinstance(scenario.contact, Surface):
            raise BlockError(f"blocks['force_task'] ({BlockName(stage['force_task'])}): needs contact: !Surface, "
                             "whose task source commands its force_command")
        applied = _connect_force_task(builder, servo_encoders, stage, readers, applied)
    builder.Connect(applied, stage["jacobian_transpose"].GetInputPort("F_S_applied"))
    if "sensor_tare" in stage:  # the raw reading is tared before the force loop reads it
        _connect_tare(builder, model, stage, readers)
    if stage["estimator"].HasInputPort("F_S_reported"):  # it compares against the wrench in flight
        _add_in_flight_model(builder, model, stage, readers)
    actuation = _add_null_space(builder, model, stage, readers)
    outputs = {
        "actuation": actuation,
        "F_S_desired": desired,
        "F_S_observed": stage["estimator"].GetOutputPort("F_S_observed"),
        "F_S_applied": stage["estimator"].GetOutputPort("F_S_applied"),
    }
    if scenario.payload.source == "online":
        outputs |= _add_online_estimator(builder, model, stage["wrist_gravity"], readers)
    return BuildController(builder, model, readers, outputs, "rmfc_controller")


class FusedRefused(ScenarioError):
    """``controller_tick: fused`` for a controller with a block it has no step for;
    ``reason`` names the block."""

    def __init__(self, reason: str):
        super().__init__(f"controller_tick: fused: {reason}; use controller_tick: stages")
        self.reason = reason


#: slot -> the block whose step ``FusedRmfcTick`` runs in that slot (the paper's), in
#: the order of ``RmfcTick``'s arguments.
FUSED_BLOCKS = {
    "mass_centre_error": MassCentreError, "servo": MassCentreServo, "wrist_gravity": WristGravityModel,
    "estimator": ForceConvergentEstimator, "jacobian_transpose": JacobianTransposeMap,
}


def _fused_tick(model: ControllerModel, load: Optional[LoadModel], blocks: Optional[dict]) -> FusedRmfcTick:
    """The steps of the blocks ``MakeRmfcController`` would wire, as one FusedRmfcTick;
    a block without a step the fused tick runs is refused in one line naming it."""
    if model.scenario.payload.source == "online":
        raise FusedRefused("payload.source online adds payload_estimator "
                           "(rmfc.systems.extensions.online_payload_estimator.OnlinePayloadEstimator), which has no step")
    stage = _make_stages(model, ControllerLoad(model, load), blocks)
    for slot, block in stage.items():
        if type(block) is not FUSED_BLOCKS.get(slot):
            raise FusedRefused(f"blocks[{slot!r}] ({BlockName(block)}) has no step the fused tick runs")
    plant = model.arm.plant
    tick = RmfcTick(plant, ServoSampler(model).step, *(stage[slot].step for slot in FUSED_BLOCKS))
    return FusedRmfcTick(tick, plant.num_multibody_states(), plant.num_actuators())


def MakeFusedRmfcController(scenario: Scenario, blocks: Optional[dict] = None,
                            load: Optional[LoadModel] = None) -> Diagram:
    """``MakeRmfcController``'s controller for ``controller_tick: fused``: the same ports
    and the same outputs, from one system, ``fused_tick`` (a ``FusedRmfcTick`` running
    the steps of the blocks ``MakeRmfcController`` would wire), beside an
    ``unused_<input>`` sink for each input it does not read. A block without a step the
    fused tick runs (``FUSED_BLOCKS``: a kind with none yet, or a LeafSystem of one's
    own) is refused with a FusedRefused, in one line that names it."""
    model = MakeControllerModel(scenario)
    builder = DiagramBuilder()
    fused = builder.AddNamedSystem("fused_tick", _fused_tick(model, load, blocks))
    readers = {name: [fused.GetInputPort(name)]
               for name in ("estimated_state", "wrist_wrench", "X_WC_desired", "V_WC_desired", "A_WC_desired")}
    outputs = {name: fused.GetOutputPort(name) for name in ("actuation", "F_S_desired", "F_S_observed", "F_S_applied")}
    return BuildController(builder, model, readers, outputs, "rmfc_controller")
