"""The slot contract: each slot of the RMFC controller declares its ports once.

A slot is a place in the controller's Diagram that one block fills: the five stages of
the paper, and the optional ``sensor_tare``, ``force_task`` and ``null_space``. ``rmfc_controller`` wires the blocks by
these names, and ``CheckBlock`` refuses a block that lacks a required port, has one of
the wrong size, or has a port its slot does not declare.

The wiring is these declarations (``rmfc.diagrams.wiring.Wiring``): each input reads the
controller *signal* of its name (or ``fed_by``'s), each required output provides the
signal of its name (or ``provides``'), and an optional input is connected when a block
has it and something provides its signal. The signals are the controller's inputs
(``CONTROLLER_INPUTS``) and what the blocks provide; a feature that puts itself in front
of a signal (the tare before the estimator's reading, the aligner before the newest
wrench) provides that signal again (``SIGNAL_DEFAULTS``).
"""

from __future__ import annotations

import dataclasses
from typing import Dict, Union

from pydrake.systems.framework import PortDataType, System

#: Marks an abstract RigidTransform port; other sizes are ints, or "n" and "2n" for the
#: number of joints n.
POSE = "RigidTransform"

Size = Union[int, str]


class BlockError(ValueError):
    """A block given to MakeRmfcController that cannot take its slot's place."""


@dataclasses.dataclass(frozen=True)
class Slot:
    """The ports of one slot: {name: size}. Optional inputs are connected only when the
    block has them (and the scenario feeds them); optional outputs are read only when
    the scenario needs them."""

    inputs: Dict[str, Size]
    outputs: Dict[str, Size]
    optional_inputs: Dict[str, Size] = dataclasses.field(default_factory=dict)
    optional_outputs: Dict[str, Size] = dataclasses.field(default_factory=dict)
    together: tuple = ()  # groups of optional ports that a block has all of, or none
    #: input -> the signal that feeds it, where that is not the input's own name.
    fed_by: Dict[str, str] = dataclasses.field(default_factory=dict)
    #: required output -> the signal it provides, where that is not the output's own name.
    provides: Dict[str, str] = dataclasses.field(default_factory=dict)
    #: optional inputs a block must have once their signal is provided.
    required_when_fed: tuple = ()


#: The load's mass and centre of mass [m_e; p_SM] (4), when the controller weighs it.
LOAD = {"load_mass_com": 4}

#: The stage slots, in the order of the algorithm (docs/algorithm.md, sections 2-6).
STAGE_SLOTS = {
    "mass_centre_error": Slot(
        inputs={"estimated_state": "2n", "X_WC_desired": POSE, "V_WC_desired": 6, "A_WC_desired": 6},
        outputs={"X_me": 6, "Xdot_me": 6, "Xddot_md": 6},
        fed_by={"estimated_state": "servo_state"},
    ),
    "servo": Slot(
        inputs={"X_me": 6, "Xdot_me": 6, "Xddot_md": 6}, outputs={"F_S_desired": 6},
        optional_inputs=LOAD, provides={"F_S_desired": "F_S_motion"},
    ),
    "wrist_gravity": Slot(
        inputs={"estimated_state": "2n"}, outputs={"F_S_gravity": 6}, optional_inputs=LOAD,
        # the state of the wrench's instant; the load weighed (by the tare) or estimated online
        fed_by={"estimated_state": "wrench_state", "load_mass_com": "gravity_load"},
        required_when_fed=("load_mass_com",),
    ),
    "estimator": Slot(
        inputs={"F_S_desired": 6, "F_S_measured": 6, "F_S_gravity": 6},
        outputs={"F_S_applied": 6, "F_S_observed": 6},
        # F_S_reported and sensor_share: the wrench in flight (docs/algorithm.md, section 20)
        optional_inputs={**LOAD, "F_S_reported": 6, "sensor_share": 36},
        together=(("F_S_reported", "sensor_share"),),
    ),
    "jacobian_transpose": Slot(
        inputs={"estimated_state": "2n", "F_S_applied": 6}, outputs={"actuation": "n"},
        fed_by={"F_S_applied": "F_S_damped"}, provides={"actuation": "actuation_jt"},
    ),
}

#: Slots that exist only when the scenario (or ``blocks=``) asks for them.
#: ``sensor_tare`` sits between the controller's ``wrist_wrench`` and the estimator;
#: ``force_task`` (a contact task) between the servo and the estimator; ``null_space``
#: (an arm with n > 6) beside ``jacobian_transpose``, its torques added to J^T's.
OPTIONAL_SLOTS = {
    "sensor_tare": Slot(
        inputs={"estimated_state": "2n", "F_S_raw": 6}, outputs={"F_S_measured": 6},
        optional_outputs={"F_S_offset": 6, **LOAD}, fed_by={"F_S_raw": "wrench"},
    ),
    "force_task": Slot(
        inputs={"F_S_motion": 6, "estimated_state": "2n", "force_command": 2, "V_WC_desired": 6, "F_S_applied": 6},
        outputs={"F_S_desired": 6, "F_S_damped": 6}, fed_by={"estimated_state": "servo_state"},
        optional_inputs={"F_S_observed": 6},  # F_o, for a stiff face's k̂ and force integral
    ),
    "null_space": Slot(inputs={"estimated_state": "2n"}, outputs={"actuation": "n"},
                       provides={"actuation": "actuation_null_space"}),
}

SLOTS = {**STAGE_SLOTS, **OPTIONAL_SLOTS}

#: The blocks a feature adds beside the slots (not swapped by ``blocks=``), declared and
#: wired the same way: the delay-tolerant loop's ``aligner`` and ``applied_wrench``, added
#: when a block reads ``F_S_reported`` (docs/algorithm.md, section 20), and
#: ``payload.source: online``'s ``payload_estimator``, whose load only the gravity model reads.
FEATURE_BLOCKS = {
    "aligner": Slot(
        inputs={"wrist_wrench": 6, "wrench_time": 1, "estimated_state": "2n", "actuation_reported": "n", "state_time": 1},
        outputs={"F_S_measured": 6, "estimated_state": "2n", "actuation_reported_aligned": "n"},
        provides={"F_S_measured": "wrench", "estimated_state": "wrench_state", "actuation_reported_aligned": "actuation_aligned"},
    ),
    "applied_wrench": Slot(
        inputs={"estimated_state": "2n", "actuation_reported": "n"}, outputs={"F_S_reported": 6, "sensor_share": 36},
        fed_by={"estimated_state": "wrench_state", "actuation_reported": "actuation_aligned"},
    ),
    "payload_estimator": Slot(
        inputs={"estimated_state": "2n", "F_S_measured": 6}, outputs={"load_mass_com": 4},
        fed_by={"F_S_measured": "wrist_wrench"}, provides={"load_mass_com": "gravity_load"},
    ),
}

#: signal -> the signal it is until a block provides it: the newest wrench and the state of
#: its instant (the aligner's, with one), the estimator's reading (the tare's), F_mw (the
#: force task's), the F_aw that Jᵀ maps (the force task's, damped) and the gravity model's
#: load (a weighed one, or the online estimate).
SIGNAL_DEFAULTS = {
    "wrench": "wrist_wrench", "wrench_state": "estimated_state", "F_S_measured": "wrench",
    "F_S_desired": "F_S_motion", "F_S_damped": "F_S_applied", "gravity_load": "load_mass_com",
}


def PortSize(size: Size, n: int) -> Union[int, str]:
    """A declared size for an arm of n joints: an int, or POSE."""
    return {"n": n, "2n": 2 * n}.get(size, size)


def StagePorts(n: int) -> Dict[str, tuple]:
    """slot -> (required inputs, outputs), each {port name: size or POSE}, for n joints."""
    return {
        name: tuple({k: PortSize(v, n) for k, v in ports.items()} for ports in (slot.inputs, slot.outputs))
        for name, slot in STAGE_SLOTS.items()
    }


def BlockName(system: System) -> str:
    """``module.Class`` of a block, as metrics.json reports it."""
    kind = type(system)
    return f"{kind.__module__}.{kind.__qualname__}"


def _ports_of(system: System, kind: str) -> dict:
    """name -> port, of the system's inputs or outputs."""
    count, get = (
        (system.num_input_ports(), system.get_input_port) if kind == "input"
        else (system.num_output_ports(), system.get_output_port)
    )
    return {get(i).get_name(): get(i) for i in range(count)}


def _check_port(who: str, kind: str, port, name: str, size) -> None:
    vector = port.get_data_type() == PortDataType.kVectorValued
    if size == POSE:
        if vector:
            raise BlockError(f"{who}: {kind} port {name!r} must be abstract (a RigidTransform)")
    elif not vector or port.size() != size:
        got = f"size {port.size()}" if vector else "an abstract value"
        raise BlockError(f"{who}: {kind} port {name!r} has {got}, needs size {size}")


def CheckBlock(slot_name: str, system, n: int) -> System:
    """``system`` if it fits slot ``slot_name`` of an n-joint arm, else a BlockError
    naming the slot, the block and the port."""
    slot, who = SLOTS[slot_name], f"blocks[{slot_name!r}]"
    if not isinstance(system, System):
        raise BlockError(f"{who}: the factory returned {type(system).__name__}, not a pydrake System")
    who = f"{who} ({BlockName(system)})"
    for kind, required, optional in (("input", slot.inputs, slot.optional_inputs),
                                     ("output", slot.outputs, slot.optional_outputs)):
        declared = _ports_of(system, kind)
        for name, size in required.items():
            if name not in declared:
                raise BlockError(f"{who}: no {kind} port {name!r} (it has: {', '.join(declared) or 'none'})")
        for name, port in declared.items():
            if name not in required and name not in optional:
                allowed = ", ".join([*required, *optional])
                raise BlockError(f"{who}: {kind} port {name!r} is not one of its slot's ({allowed})")
            _check_port(who, kind, port, name, PortSize({**required, **optional}[name], n))
    for group in slot.together:
        has = [system.HasInputPort(name) or system.HasOutputPort(name) for name in group]
        if any(has) and not all(has):
            missing = [name for name, h in zip(group, has) if not h]
            raise BlockError(f"{who}: has {', '.join(n for n, h in zip(group, has) if h)} but not "
                             f"{', '.join(missing)}: the slot's ports {', '.join(group)} come together")
    return system
