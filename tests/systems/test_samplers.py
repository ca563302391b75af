"""The holds: encoders in C++ and the trajectory source's held samples, exactly."""

import numpy as np
from pydrake.systems.analysis import Simulator

from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.scenario import Scenario
from rmfc.systems.stages.paul_trajectory_source import PaulTrajectorySource
from rmfc.systems.sensors.zero_order_sampler import SampleAndHold

DT = 2e-3  # s, the paper's servo period


def test_sample_and_hold_holds_its_initial_value_then_each_sample_bit_for_bit():
    x0, u = np.array([0.1, -2.0, 3.5]), np.array([np.pi, -1e-300, 7.25])
    dut = SampleAndHold(1e-3, x0)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.get_input_port().FixValue(context, u)
    np.testing.assert_array_equal(dut.get_output_port().Eval(context), x0)
    simulator.AdvanceTo(0.5e-3)  # the sample at t = 0 is taken
    np.testing.assert_array_equal(dut.get_output_port().Eval(context), u)


def _outputs(dut, context):
    X = dut.GetOutputPort("X_WC_desired").Eval(context)
    return X.GetAsMatrix4(), dut.GetOutputPort("V_WC_desired").Eval(context), dut.GetOutputPort("A_WC_desired").Eval(context)


def _assert_holds_path_at(dut, context, path, t):
    """dut's outputs are the path's pose, twist and acceleration at t, bit for bit."""
    sample = path.sample(np.array([t]))
    for got, want in zip(_outputs(dut, context), (sample.pose(0).GetAsMatrix4(), sample.V[0], sample.A[0])):
        np.testing.assert_array_equal(got, want)


def test_trajectory_source_holds_the_path_at_each_servo_tick():
    path = MakePaulPath(Scenario())
    dut = PaulTrajectorySource(path, DT)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    _assert_holds_path_at(dut, context, path, 0.0)
    simulator.AdvanceTo(0.3 + 0.5 * DT)  # between ticks: the tick at 0.3 s is held
    _assert_holds_path_at(dut, context, path, 150 * DT)


def test_a_new_start_time_re_holds_the_samples_at_once():
    path = MakePaulPath(Scenario())
    dut = PaulTrajectorySource(path, DT)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    simulator.AdvanceTo(0.3 + 0.5 * DT)
    dut.SetStartTime(context, 0.1)  # the held tick (0.3 s) is now 0.2 s into the path
    _assert_holds_path_at(dut, context, path, 150 * DT - 0.1)
    assert np.linalg.norm(_outputs(dut, context)[1]) > 0  # moving there: not a rest pose
