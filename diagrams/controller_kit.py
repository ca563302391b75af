"""What a controller kind's config builds its Diagram with (``ControllerKit``).

A controller kind is a config class in the module of its block (``!Osc`` in
``systems/baselines/hybrid_operational_space_controller.py``, ...), registered by its name in
``ControllerConfig`` (``rmfc/controller_config.py``). Its ``build(kit)`` makes the controller
Diagram from the kit, which it reads by name and does not import (``systems/`` sits below
``diagrams/``), as a slot config reads its ``StageArgs``: the controller's model, the
servo sampler, the observed wrench a force task reads, the ports every controller has, and
the stage Diagram or, for ``controller_tick: fused``, the fused tick (``controller``, ``rmfc``).
"""

from __future__ import annotations

import functools
from typing import Optional

from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Adder, Gain

from rmfc.controller_config import PAYLOAD_SOURCES
from rmfc.scenario import Scenario
from rmfc.systems.baselines.fused_baseline_tick import FusedBaselineTick
from rmfc.systems.stages.wrist_gravity_model import WristGravityModel
from rmfc.diagrams.controller_ports import (
    CONTROLLER_INPUTS,
    FORCE_INPUTS,
    TRAJECTORY_INPUTS,
    AddServoSampler,
    BuildController,
    ControllerModel,
    MakeControllerModel,
    ServoSampler,
)
from rmfc.diagrams.payload_experiment import IdentifiedLoad
from rmfc.diagrams.rmfc_controller import MakeFusedRmfcController, MakeRmfcController


class ControllerKit:
    """The scenario's controller, to be built: ``scenario``, ``blocks`` (RMFC's swaps) and
    ``model`` (``ControllerModel``: the controller's own arm, q0, its offsets)."""

    trajectory_inputs = TRAJECTORY_INPUTS

    def __init__(self, scenario: Scenario, blocks: Optional[dict] = None):
        self.scenario = scenario
        self.blocks = blocks

    @functools.cached_property
    def model(self) -> ControllerModel:
        return MakeControllerModel(self.scenario)

    @property
    def fused(self) -> bool:
        """Whether the scenario asks for the fused tick (``controller_tick: fused``)."""
        return self.scenario.controller_tick == "fused"

    @property
    def _observes(self) -> bool:
        """Whether a contact task reads ``F_S_observed``, which the controller then provides."""
        return "F_S_observed" in self.scenario.contact.reads

    def _wrist_gravity(self) -> WristGravityModel:
        """F_gw of the controller's load, for ``F_S_observed``."""
        arm = self.model.arm
        return WristGravityModel(arm.plant, arm.sensor_frame, arm.load, arm.gravity())

    def add_servo_sampler(self, builder: DiagramBuilder):
        """``servo_encoders``: the state sampled every servo period, added to ``builder``."""
        return AddServoSampler(builder, self.model)

    def observed_wrench(self, builder: DiagramBuilder, readers: dict) -> dict:
        """With a contact task that reads it, ``F_S_observed`` = reading - F_gw
        (``wrist_gravity``, the controller's load): the net wrench that the task's guard
        reads, and a force loop, as RMFC's estimator observes it. Otherwise nothing."""
        if not self._observes:
            return {}
        gravity = builder.AddNamedSystem("wrist_gravity", self._wrist_gravity())
        negated = builder.AddNamedSystem("gravity_negated", Gain(-1.0, 6))
        observed = builder.AddNamedSystem("wrench_observed", Adder(2, 6))
        builder.Connect(gravity.GetOutputPort("F_S_gravity"), negated.get_input_port())
        builder.Connect(negated.get_output_port(), observed.get_input_port(1))
        readers["estimated_state"].append(gravity.GetInputPort("estimated_state"))
        readers["wrist_wrench"] = [observed.get_input_port(0)]
        return {"F_S_observed": observed.get_output_port()}

    def controller(self, name: str, step, stages) -> Diagram:
        """The controller Diagram ``<name>_controller`` of a baseline: ``stages()``, its
        stage Diagram, or for ``controller_tick: fused`` its ``step`` (a ``TaskSpaceStep``'s
        protocol) as one system, ``fused_tick`` (a ``FusedBaselineTick``: the servo
        sampler's state, the step, and the observed wrench when the task reads it)."""
        if not self.fused:
            return stages()
        gravity = self._wrist_gravity().step if self._observes else None
        builder = DiagramBuilder()
        fused = builder.AddNamedSystem("fused_tick", FusedBaselineTick(
            self.model.arm.plant, step, ServoSampler(self.model).step, gravity))
        readers = {port: [fused.GetInputPort(port)] for port in CONTROLLER_INPUTS if fused.HasInputPort(port)}
        outputs = {port: fused.GetOutputPort(port) for port in ("actuation", "F_S_observed") if fused.HasOutputPort(port)}
        return self.finish(builder, readers, outputs, f"{name}_controller")

    def task_space(self, name: str, system) -> Diagram:
        """``system`` (a ``TaskSpaceController``) as a controller Diagram
        ``<name>_controller`` (``controller``): state and desired motion sampled every servo
        period, as RMFC's servo sees them."""
        return self.controller(name, system.step, lambda: self._task_space_stages(name, system))

    def _task_space_stages(self, name: str, system) -> Diagram:
        """``task_space``'s stage Diagram: ``servo_encoders``, ``system`` named ``name``,
        and the observed wrench when the task reads it."""
        builder = DiagramBuilder()
        sampler = self.add_servo_sampler(builder)
        controller = builder.AddNamedSystem(name, system)
        builder.Connect(sampler.get_output_port(), controller.GetInputPort("estimated_state"))
        readers = {"estimated_state": [sampler.get_input_port()]}
        for port in TRAJECTORY_INPUTS + FORCE_INPUTS:
            if controller.HasInputPort(port):
                readers[port] = [controller.GetInputPort(port)]
        outputs = {"actuation": controller.GetOutputPort("actuation")} | self.observed_wrench(builder, readers)
        if controller.HasInputPort("F_S_observed"):
            builder.Connect(outputs["F_S_observed"], controller.GetInputPort("F_S_observed"))
        return self.finish(builder, readers, outputs, f"{name}_controller")

    def finish(self, builder: DiagramBuilder, readers: dict, outputs: dict, name: str) -> Diagram:
        """``BuildController``: every controller's ports, the unread ones sunk."""
        return BuildController(builder, self.model, readers, outputs, name)

    def identified_load(self):
        """The identification experiment on the simulated arm (``IdentifiedLoad``)."""
        return IdentifiedLoad(self.scenario)

    def rmfc(self) -> Diagram:
        """RMFC: ``MakeRmfcController`` or, for ``controller_tick: fused``,
        ``MakeFusedRmfcController``, with the load the payload source finds first."""
        load = PAYLOAD_SOURCES[self.scenario.payload.source]().identify(self)
        return (MakeFusedRmfcController if self.fused else MakeRmfcController)(self.scenario, self.blocks, load)
