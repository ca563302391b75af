"""The slot contract: each slot of the RMFC controller declares its ports once.

A slot is a place in the controller's Diagram that one block fills: the five stages of
the paper, and the optional ``sensor_tare``, ``force_task`` and ``null_space``. ``rmfc_controller`` wires the blocks by
these names, and ``CheckBlock`` refuses a block that lacks a required port, has one of
the wrong size, or has a port its slot does not declare.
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


#: The load's mass and centre of mass [m_e; p_SM] (4), when the controller weighs it.
LOAD = {"load_mass_com": 4}

#: The stage slots, in the order of the algorithm (docs/algorithm.md, sections 2-6).
STAGE_SLOTS = {
    "mass_centre_error": Slot(
        inputs={"estimated_state": "2n", "X_WC_desired": POSE, "V_WC_desired": 6, "A_WC_desired": 6},
        outputs={"X_me": 6, "Xdot_me": 6, "Xddot_md": 6},
    ),
    "servo": Slot(
        inputs={"X_me": 6, "Xdot_me": 6, "Xddot_md": 6}, outputs={"F_S_desired": 6},
        optional_inputs=LOAD,
    ),
    "wrist_gravity": Slot(inputs={"estimated_state": "2n"}, outputs={"F_S_gravity": 6}, optional_inputs=LOAD),
    "estimator": Slot(
        inputs={"F_S_desired": 6, "F_S_measured": 6, "F_S_gravity": 6},
        outputs={"F_S_applied": 6, "F_S_observed": 6},
        # F_S_reported and sensor_share: the wrench in flight (docs/algorithm.md, section 20)
        optional_inputs={**LOAD, "F_S_reported": 6, "sensor_share": 36},
        together=(("F_S_reported", "sensor_share"),),
    ),
    "jacobian_transpose": Slot(inputs={"estimated_state": "2n", "F_S_applied": 6}, outputs={"actuation": "n"}),
}

#: Slots that exist only when the scenario (or ``blocks=``) asks for them.
#: ``sensor_tare`` sits between the controller's ``wrist_wrench`` and the estimator;
#: ``force_task`` (a contact task) between the servo and the estimator; ``null_space``
#: (an arm with n > 6) beside ``jacobian_transpose``, its torques added to J^T's.
OPTIONAL_SLOTS = {
    "sensor_tare": Slot(
        inputs={"estimated_state": "2n", "F_S_raw": 6}, outputs={"F_S_measured": 6},
        optional_outputs={"F_S_offset": 6, **LOAD},
    ),
    "force_task": Slot(
        inputs={"F_S_motion": 6, "estimated_state": "2n", "force_command": 2, "V_WC_desired": 6, "F_S_applied": 6},
        outputs={"F_S_desired": 6, "F_S_damped": 6},
    ),
    "null_space": Slot(inputs={"estimated_state": "2n"}, outputs={"actuation": "n"}),
}

SLOTS = {**STAGE_SLOTS, **OPTIONAL_SLOTS}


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
