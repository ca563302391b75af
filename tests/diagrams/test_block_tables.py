"""Each block choice has one config, which lives with its block and builds the block it
names, and swapped estimators share their ports."""

import dataclasses
from typing import get_args

import numpy as np
import pytest

from rmfc.controller_config import (
    CONTROLLER_KINDS, PAYLOAD_SOURCES, SENSOR_MODELS, SLOT_CONFIGS, ControllerConfig, DampingConfig, Pd,
)
from rmfc.contact_config import ContactConfig
from rmfc.diagrams.blocks import MakeStageArgs
from rmfc.diagrams.controller_ports import CONTROLLER_INPUTS
from rmfc.diagrams.rmfc_diagram import MakeController
from rmfc.scenario import PayloadConfig, Scenario, SensorConfig
from rmfc.systems.extensions.null_space_posture import PROJECTORS
from rmfc.systems.stages.mass_centre_servo import servo_zeta

#: Configs that leave their slot out: no block to build.
EMPTY = {"NoTare", "NoNullSpace"}
MEMBERS = [(slot, member) for slot, union in SLOT_CONFIGS.items() for member in get_args(union)]


KINDS = get_args(ControllerConfig)


@pytest.mark.parametrize("kind", KINDS, ids=[k.__name__ for k in KINDS])
def test_each_controller_kind_is_a_config_that_builds_its_controller_with_every_controllers_ports(kind):
    assert CONTROLLER_KINDS[kind.kind] is kind
    if kind.kind != "rmfc":  # a baseline's config lives with its block
        assert kind.__module__ == kind.block.__module__
    assert kind().model_knowledge(Scenario().contact)
    scenario = Scenario().with_(**{"controller.kind": kind.kind})
    controller = MakeController(scenario)
    assert [controller.get_input_port(i).get_name() for i in range(controller.num_input_ports())] == list(CONTROLLER_INPUTS)
    assert controller.get_output_port(0).get_name() == "actuation"


@pytest.mark.parametrize("config, table", [(SensorConfig, SENSOR_MODELS), (PayloadConfig, PAYLOAD_SOURCES)])
def test_each_string_choice_is_one_class_of_its_table(config, table):
    field = next(f for f in dataclasses.fields(config) if f.name in ("model", "source"))
    assert tuple(field.metadata["choices"]) == tuple(table)
    for name, choice in table.items():
        assert choice.name == name and choice.doc
        if hasattr(choice, "block"):  # a choice with a block lives with it
            assert choice.__module__ == choice.block.__module__


@pytest.mark.parametrize("contact", get_args(ContactConfig), ids=[c.__name__ for c in get_args(ContactConfig)])
def test_each_contact_kind_has_the_contact_task_methods(contact):
    for name in ("path", "trajectory_source", "segment_name", "press", "add_to_plant", "add_to_station",
                 "add_to_meshcat", "blocks", "servo_load", "hybrid_task", "require_free_space",
                 "check_set_points", "validate", "add_to_loop"):
        assert callable(getattr(contact, name)), name


@pytest.mark.parametrize("slot, config", MEMBERS, ids=[m.__name__ for _, m in MEMBERS])
def test_each_config_of_a_slot_builds_the_block_it_names(slot, config):
    if config.__name__ in EMPTY:
        assert not hasattr(config, "build") and not hasattr(config, "block")
        return
    assert config.__module__ == config.block.__module__  # one module: the block and its config
    if slot == "null_space":
        assert config.projector in PROJECTORS
    scenario = Scenario().with_(**{"payload.mass": 3.0})
    block = config().build(MakeStageArgs(scenario))
    assert type(block) is config.block


@pytest.mark.parametrize("rule", get_args(DampingConfig))
def test_each_damping_rule_gives_a_damping_ratio_and_the_servo_built_with_it_uses_it(rule):
    args = MakeStageArgs(Scenario().with_(**{"payload.mass": 3.0}))  # the paper's servo: !Pd {!PaperZeta}
    value = servo_zeta(args, rule())
    assert 1.0 <= value <= 100.0, (rule, value)
    servo = Pd(damping=rule()).build(args)  # the config's own rule, not the scenario's
    context = servo.CreateDefaultContext()
    for name, v in (("X_me", np.zeros(6)), ("Xdot_me", [0, 0, 0, 1.0, 0, 0]), ("Xddot_md", np.zeros(6))):
        servo.GetInputPort(name).FixValue(context, v)
    force = servo.GetOutputPort("F_S_desired").Eval(context)[3:]
    np.testing.assert_allclose(np.linalg.norm(force), args.load.mass * 2 * value * args.controller.wn, rtol=1e-3)


def _ports(system):
    inputs = {system.get_input_port(i).get_name() for i in range(system.num_input_ports())}
    outputs = {system.get_output_port(i).get_name() for i in range(system.num_output_ports())}
    return inputs, outputs


#: The inputs only the delay-tolerant estimator has: the controller wires them from the
#: applied-wrench model when the block has them.
IN_FLIGHT_INPUTS = {"F_S_reported", "sensor_share"}
#: The weighed load's input, which the load-matched estimator takes.
LOAD_INPUT = {"load_mass_com"}


def test_estimator_swaps_have_the_same_ports():
    args = MakeStageArgs(Scenario())
    estimators = [m for s, m in MEMBERS if s == "estimator"]
    ports = {m.__name__: _ports(m().build(args)) for m in estimators}
    extra = {"DelayTolerant": IN_FLIGHT_INPUTS, "LoadMatched": LOAD_INPUT}
    for name, inputs in extra.items():
        assert ports[name][0] - ports["ForceConvergent"][0] == inputs
        ports[name] = (ports[name][0] - inputs, ports[name][1])
    assert len({(frozenset(i), frozenset(o)) for i, o in ports.values()}) == 1, ports
