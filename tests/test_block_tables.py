"""Every scenario choice has exactly one constructor, and swapped blocks share their ports."""

from rmfc.diagrams.rmfc_controller import DAMPING, ESTIMATORS, LOAD_MODELS, MakeStageArgs
from rmfc.diagrams.rmfc_diagram import CONTROLLERS
from rmfc.diagrams.station import SENSOR_MODELS
from rmfc.scenario import CHOICES, Scenario
from rmfc.systems.null_space_posture import PROJECTORS


def test_each_choice_maps_to_one_constructor():
    assert set(CHOICES["controller.kind"]) == set(CONTROLLERS)
    assert set(CHOICES["controller.estimator"]) == set(ESTIMATORS)
    assert set(CHOICES["controller.damping"]) == set(DAMPING)
    assert set(CHOICES["sensor.model"]) == set(SENSOR_MODELS)
    assert set(CHOICES["payload.source"]) == set(LOAD_MODELS)
    assert set(CHOICES["controller.null_space"]) == set(PROJECTORS) | {"none"}


def _ports(system):
    inputs = {system.get_input_port(i).get_name() for i in range(system.num_input_ports())}
    outputs = {system.get_output_port(i).get_name() for i in range(system.num_output_ports())}
    return inputs, outputs


#: The inputs only the delay-tolerant estimator has: the controller wires them from the
#: applied-wrench model when the block has them.
IN_FLIGHT_INPUTS = {"F_S_reported", "sensor_share"}


def test_estimator_swaps_have_the_same_ports():
    args = MakeStageArgs(Scenario())
    ports = {name: _ports(make(args)) for name, make in ESTIMATORS.items()}
    assert ports["delay_tolerant"][0] - ports["force_convergent"][0] == IN_FLIGHT_INPUTS
    ports["delay_tolerant"] = (ports["delay_tolerant"][0] - IN_FLIGHT_INPUTS, ports["delay_tolerant"][1])
    assert len({(frozenset(i), frozenset(o)) for i, o in ports.values()}) == 1, ports
