"""What every controller Diagram shares: its model of the arm, its ports, its servo sampler."""

from __future__ import annotations

import dataclasses

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import PassThrough

from rmfc.scenario import Scenario
from rmfc.systems.sensors.zero_order_sampler import ZeroOrderSampler
from rmfc.diagrams.arm_plant import ArmPlant, ControlArm
from rmfc.diagrams.trajectory import InitialPositions

#: The set points of every controller Diagram, from its trajectory source.
TRAJECTORY_INPUTS = ("X_WC_desired", "V_WC_desired", "A_WC_desired")
#: What a robot reports beside its samples: the torques it applied (with the state)
#: and each channel's stamp. Read only by blocks that need them (the delay-tolerant loop).
REPORT_INPUTS = ("actuation_reported", "state_time", "wrench_time")
#: A force task's command [selection; normal force (N)], from its source (docs/contact.md).
FORCE_INPUTS = ("force_command",)
#: The inputs of every controller Diagram, in this order.
CONTROLLER_INPUTS = ("estimated_state", "wrist_wrench", *TRAJECTORY_INPUTS, *REPORT_INPUTS, *FORCE_INPUTS)


@dataclasses.dataclass
class ControllerModel:
    """What a controller knows, built from the scenario alone.

    ``arm`` is the controller's own plant: the arm's kinematics and inertias, the hand,
    and the payload as the controller believes it (``controller.load_error``); it is
    never simulated. ``q0`` is the start posture (the first set point, at rest).
    """

    scenario: Scenario
    arm: ArmPlant
    q0: np.ndarray

    @property
    def x0(self) -> np.ndarray:
        return np.concatenate([self.q0, np.zeros(self.arm.plant.num_velocities())])

    @property
    def read_offset(self) -> float:
        """Delay (s) after a sample instant at which the controller reads its inputs.

        A quarter plant step: after the station's samples of the same instant, and
        before the compare-add (half a step), so the new torque acts from the next
        plant step and the loop has no hidden one-tick delay.
        """
        return 0.25 * self.scenario.plant.time_step

    @property
    def compute_offset(self) -> float:
        """Delay (s) after a sample instant at which a block that integrates the samples
        (the compare-add) runs: half a plant step, after the read offset."""
        return 0.5 * self.scenario.plant.time_step


def MakeControllerModel(scenario: Scenario) -> ControllerModel:
    arm = ControlArm(scenario)
    return ControllerModel(scenario, arm, InitialPositions(scenario, arm))


def ServoSampler(model: ControllerModel) -> ZeroOrderSampler:
    """The estimated state sampled every servo period, at the read offset."""
    return ZeroOrderSampler(
        model.scenario.controller.servo_period, model.x0, "estimated_state", "estimated_state",
        offset=model.read_offset,
    )


def AddServoSampler(builder: DiagramBuilder, model: ControllerModel) -> ZeroOrderSampler:
    """``servo_encoders``: ``ServoSampler``, added to ``builder``."""
    return builder.AddNamedSystem("servo_encoders", ServoSampler(model))


def _unused_input(builder: DiagramBuilder, name: str, n: int):
    """A sink for an input this controller does not read, so that every controller has
    the same ports."""
    sizes = {"estimated_state": 2 * n, "wrist_wrench": 6, "V_WC_desired": 6, "A_WC_desired": 6,
             "actuation_reported": n, "state_time": 1, "wrench_time": 1, "force_command": 2}
    model = sizes.get(name)
    sink = PassThrough(model) if model else PassThrough(AbstractValue.Make(RigidTransform()))
    return builder.AddNamedSystem(f"unused_{name}", sink).get_input_port()


def ReadsReports(controller: Diagram) -> bool:
    """Whether a controller Diagram reads ``REPORT_INPUTS``, by what ``BuildController``
    recorded of its wiring (``controller.reads``; one built otherwise is taken to read
    every input): a controller that does not sinks them unread."""
    return bool(set(REPORT_INPUTS) & getattr(controller, "reads", set(CONTROLLER_INPUTS)))


def BuildController(builder: DiagramBuilder, model: ControllerModel, readers: dict, outputs: dict, name: str) -> Diagram:
    """Exports ``readers[input name]`` (lists of input ports) as the controller inputs and
    ``outputs`` (name -> output port, ``actuation`` first) and builds the Diagram ``name``,
    whose ``reads`` is the set of the inputs something reads (the others are sunk)."""
    n = model.arm.plant.num_velocities()
    for port_name in CONTROLLER_INPUTS:
        ports = readers.get(port_name) or [_unused_input(builder, port_name, n)]
        builder.ExportInput(ports[0], port_name)
        for port in ports[1:]:
            builder.ConnectInput(port_name, port)
    for port_name, port in outputs.items():
        builder.ExportOutput(port, port_name)
    diagram = builder.Build()
    diagram.set_name(name)
    diagram.reads = frozenset(port_name for port_name in CONTROLLER_INPUTS if readers.get(port_name))
    return diagram
