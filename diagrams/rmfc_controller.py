"""The RMFC controller as a Diagram: five stages, each a named block a script can swap."""

from __future__ import annotations

from typing import Optional

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder

from rmfc.controller_config import PAYLOAD_SOURCES
from rmfc.load import LoadModel
from rmfc.scenario import Scenario, ScenarioError
from rmfc.systems.extensions.null_space_posture import NullSpacePosture
from rmfc.systems.robust.applied_wrench_model import AppliedWrenchModel
from rmfc.systems.robust.delay_tolerant_estimator import DelayTolerantEstimator
from rmfc.systems.robust.load_matched_estimator import LoadMatchedEstimator
from rmfc.systems.robust.mass_centre_pid_servo import MassCentrePidServo
from rmfc.systems.robust.sample_aligner import SampleAligner
from rmfc.systems.contact.hybrid_force_task import HybridForceTask
from rmfc.systems.robust.sensor_tare import SensorTare
from rmfc.systems.stages.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.stages.fused_system import FusedRmfcTick
from rmfc.systems.stages.fused_tick import RmfcTick
from rmfc.systems.stages.jacobian_transpose_map import JacobianTransposeMap
from rmfc.systems.stages.mass_centre_error import MassCentreError
from rmfc.systems.stages.mass_centre_servo import MassCentreServo
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel
from rmfc.systems.stages.wrist_wrench_feedforward import WristWrenchFeedforward
from rmfc.diagrams.blocks import ControllerLoad, DefaultBlocks, StageArgsOf
from rmfc.diagrams.controller_ports import (
    REPORT_INPUTS,
    AddServoSampler,
    BuildController,
    ControllerModel,
    MakeControllerModel,
    ServoSampler,
)
from rmfc.diagrams.slots import FEATURE_BLOCKS, SLOTS, BlockError, BlockName, CheckBlock
from rmfc.diagrams.wiring import Wiring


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


def _add_null_space(builder, model: ControllerModel, stage: dict):
    """J^T F_aw, plus the ``null_space`` block's torques when there is one."""
    actuation = stage["jacobian_transpose"].GetOutputPort("actuation")
    if "null_space" not in stage:
        return actuation
    total = builder.AddNamedSystem("actuation_sum", Adder(2, model.arm.plant.num_actuators()))
    builder.Connect(actuation, total.get_input_port(0))
    builder.Connect(stage["null_space"].GetOutputPort("actuation"), total.get_input_port(1))
    return total.get_output_port()


def _add_payload_estimator(builder, model: ControllerModel, wiring: Wiring) -> dict:
    """The payload source's block, if it has one (``payload.source: online``: RLS on the
    sensor while the arm moves), whose estimate feeds the gravity model."""
    source = model.scenario.payload.source
    block = PAYLOAD_SOURCES[source]().build(model)
    if block is None:
        return {}
    online = builder.AddNamedSystem("payload_estimator", block)
    wiring.add("payload_estimator", FEATURE_BLOCKS["payload_estimator"], online, f"payload.source {source}")
    return {"load_mass_com": online.GetOutputPort("load_mass_com")}


#: Ticks of history the delay-tolerant loop keeps to pair its two channels.
ALIGNER_DEPTH = 32


def _in_flight_model(model: ControllerModel) -> tuple:
    """(``SampleAligner``, ``AppliedWrenchModel``) of the delay-tolerant loop: the wrench and
    status of one instant, and what was applied then and what the sensor reads of it."""
    arm, dS = model.arm, model.scenario.sensor.period
    F0 = arm.gravity_wrench(arm.load, model.q0)
    return (SampleAligner(dS, 1.5 * model.read_offset, ALIGNER_DEPTH, model.x0, arm.holding_torque(model.q0), F0),
            AppliedWrenchModel(arm.plant, arm.sensor_frame, arm.load.spatial_inertia_matrix()))


def _add_in_flight_model(builder, model: ControllerModel, wiring: Wiring) -> None:
    """The delay-tolerant loop's inputs (``_in_flight_model``), added as ``aligner`` and
    ``applied_wrench``. The aligner provides the newest wrench and the state of its
    instant (``FEATURE_BLOCKS``), so whatever reads those reads the aligned ones and F_o
    is the reading of one instant."""
    for name, system in zip(("aligner", "applied_wrench"), _in_flight_model(model)):
        wiring.add(name, FEATURE_BLOCKS[name], builder.AddNamedSystem(name, system))


def _check_force_task(scenario: Scenario, stage: dict) -> None:
    """A ``force_task`` block (between the servo and the estimator, its ports declared in
    its slot) needs a contact task whose source commands its force."""
    if "force_task" in stage and "force_task" not in scenario.contact.blocks():
        raise BlockError(f"blocks['force_task'] ({BlockName(stage['force_task'])}): needs contact: !Surface, "
                         "whose task source commands its force_command")


def _connect_tare(model: ControllerModel, stage: dict, wiring: Wiring) -> None:
    """The tare provides the estimator's reading (its slot's contract); with !Weigh its
    mass replaces the model's, for every block that declares ``load_mass_com``."""
    tare = stage["sensor_tare"]
    if model.scenario.controller.tare.weigh:
        if not tare.HasOutputPort("load_mass_com"):
            raise BlockError(f"blocks['sensor_tare'] ({BlockName(tare)}): controller.tare !Weigh reads "
                             "its optional output 'load_mass_com', which it lacks")
        wiring.provide("load_mass_com", tare.GetOutputPort("load_mass_com"), "controller.tare !Weigh")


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
    wiring = Wiring(builder)
    servo_encoders = AddServoSampler(builder, model)
    wiring.read(servo_encoders.get_input_port(), "estimated_state")
    wiring.provide("servo_state", servo_encoders.get_output_port())
    stage = _add_stages(builder, model, ControllerLoad(model, load), blocks)
    _check_force_task(scenario, stage)
    for slot, block in stage.items():  # each block reads and provides what its slot declares
        wiring.add(slot, SLOTS[slot], block)
    if "sensor_tare" in stage:  # the raw reading is tared before the force loop reads it
        _connect_tare(model, stage, wiring)
    if wiring.is_read("F_S_reported"):  # a block compares against the wrench in flight
        _add_in_flight_model(builder, model, wiring)
    actuation = _add_null_space(builder, model, stage)
    outputs = {
        "actuation": actuation,
        # F_mw: the servo's, or with a force task the servo's with the face's normal
        # handed over to the commanded force.
        "F_S_desired": wiring.source("F_S_desired"),
        "F_S_observed": stage["estimator"].GetOutputPort("F_S_observed"),
        "F_S_applied": stage["estimator"].GetOutputPort("F_S_applied"),
    }
    outputs |= _add_payload_estimator(builder, model, wiring)
    readers = wiring.connect()
    return BuildController(builder, model, readers, outputs, "rmfc_controller")


class FusedRefused(ScenarioError):
    """``controller_tick: fused`` for a controller with a block it has no step for;
    ``reason`` names the block."""

    def __init__(self, reason: str):
        super().__init__(f"controller_tick: fused: {reason}; use controller_tick: stages")
        self.reason = reason


#: slot -> the blocks whose steps ``FusedRmfcTick`` runs in that slot; the first five
#: slots, in the order of ``RmfcTick``'s arguments, are every controller's.
FUSED_BLOCKS = {
    "mass_centre_error": (MassCentreError,), "servo": (MassCentreServo, MassCentrePidServo),
    "wrist_gravity": (WristGravityModel,),
    "estimator": (ForceConvergentEstimator, LoadMatchedEstimator, DelayTolerantEstimator, WristWrenchFeedforward),
    "jacobian_transpose": (JacobianTransposeMap,), "null_space": (NullSpacePosture,),
    "sensor_tare": (SensorTare,), "force_task": (HybridForceTask,),
}


def _fused_tick(model: ControllerModel, load: Optional[LoadModel], blocks: Optional[dict]) -> FusedRmfcTick:
    """The steps of the blocks ``MakeRmfcController`` would wire, as one FusedRmfcTick;
    a block without a step the fused tick runs is refused in one line naming it."""
    stage = _make_stages(model, ControllerLoad(model, load), blocks)
    _check_force_task(model.scenario, stage)
    for slot, block in stage.items():
        if type(block) not in FUSED_BLOCKS.get(slot, ()):
            raise FusedRefused(f"blocks[{slot!r}] ({BlockName(block)}) has no step the fused tick runs")

    def step_of(slot: str):  # the step of the block in an optional slot, or None without one
        return stage[slot].step if slot in stage else None

    # The delay-tolerant compare-add reads the wrench in flight (MakeRmfcController's test).
    reads_in_flight = stage["estimator"].HasInputPort("F_S_reported")
    in_flight = tuple(system.step for system in _in_flight_model(model)) if reads_in_flight else None
    online = PAYLOAD_SOURCES[model.scenario.payload.source]().build(model)  # a block, or None
    plant = model.arm.plant
    tick = RmfcTick(plant, ServoSampler(model).step, *(stage[slot].step for slot in list(FUSED_BLOCKS)[:5]),
                    in_flight=in_flight, null_space=step_of("null_space"), tare=step_of("sensor_tare"),
                    online=online and online.step, force_task=step_of("force_task"))
    return FusedRmfcTick(tick, plant.num_multibody_states(), plant.num_actuators())


def MakeFusedRmfcController(scenario: Scenario, blocks: Optional[dict] = None,
                            load: Optional[LoadModel] = None) -> Diagram:
    """``MakeRmfcController``'s controller for ``controller_tick: fused``: the same ports
    and the same outputs, from one system, ``fused_tick`` (a ``FusedRmfcTick`` running
    the steps of the blocks ``MakeRmfcController`` would wire), beside an
    ``unused_<input>`` sink for each input it does not read. A block without a step the
    fused tick runs (``FUSED_BLOCKS``: a LeafSystem of one's own) is refused with a FusedRefused, in one line that names
    it."""
    model = MakeControllerModel(scenario)
    builder = DiagramBuilder()
    fused = builder.AddNamedSystem("fused_tick", _fused_tick(model, load, blocks))
    readers = {name: [fused.GetInputPort(name)]
               for name in ("estimated_state", "wrist_wrench", "X_WC_desired", "V_WC_desired", "A_WC_desired",
                            *REPORT_INPUTS, "force_command") if fused.HasInputPort(name)}
    outputs = {name: fused.GetOutputPort(name)
               for name in ("actuation", "F_S_desired", "F_S_observed", "F_S_applied", "load_mass_com")
               if fused.HasOutputPort(name)}
    return BuildController(builder, model, readers, outputs, "rmfc_controller")
