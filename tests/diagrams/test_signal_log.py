"""One logger for many signals: each comes back by name, as it was at each sample."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import ConstantVectorSource, Sine

from rmfc.diagrams import LoggedSignals, LogSignals, MakeRmfcDiagram
from rmfc.diagrams.station import TorqueLimits
from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.scenario import Scenario


def test_each_signal_comes_back_by_its_port_name_at_every_sample():
    builder = DiagramBuilder()
    a, w, phase = np.array([2.0, 0.5]), np.array([3.0, 5.0]), np.array([0.0, 1.0])
    sine = builder.AddNamedSystem("sine", Sine(amplitudes=a, frequencies=w, phases=phase))
    LogSignals(builder, [sine.GetOutputPort("y0"), sine.GetOutputPort("y1")], 0.01)
    dut = builder.Build()
    simulator = Simulator(dut)
    simulator.AdvanceTo(0.1)
    times, logged = LoggedSignals(dut, simulator.get_context())
    np.testing.assert_allclose(times, 0.01 * np.arange(11), atol=1e-12)
    assert list(logged) == ["y0", "y1"]
    angle = w[:, None] * times + phase[:, None]
    np.testing.assert_allclose(logged["y0"], a[:, None] * np.sin(angle), atol=1e-12)
    np.testing.assert_allclose(logged["y1"], (a * w)[:, None] * np.cos(angle), atol=1e-12)


def test_two_ports_of_one_name_are_refused():
    builder = DiagramBuilder()
    first = builder.AddNamedSystem("first", ConstantVectorSource([1.0]))
    second = builder.AddNamedSystem("second", ConstantVectorSource([2.0]))
    with pytest.raises(ValueError, match="share a name"):
        LogSignals(builder, [first.get_output_port(), second.get_output_port()], 0.01)


def test_the_paper_run_logs_the_torque_limits_applied_to_the_commanded_torque():
    scenario = Scenario().with_(**{"payload.mass": 8.0})
    dut = MakeRmfcDiagram(scenario)
    simulator = Simulator(dut)
    simulator.AdvanceTo(0.05)
    times, logged = LoggedSignals(dut, simulator.get_context())
    assert set(logged) == {
        "actuation_applied", "sensor_dropouts", "actuation", "F_S_desired", "F_S_observed", "F_S_applied",
    }
    np.testing.assert_allclose(times, 1e-3 * np.arange(51), atol=1e-12)
    limits = TorqueLimits(scenario, AddArmPlant(DiagramBuilder(), scenario))
    np.testing.assert_allclose(logged["actuation_applied"], np.clip(logged["actuation"], -limits[:, None], limits[:, None]))
    np.testing.assert_allclose(logged["sensor_dropouts"], 0.0)
