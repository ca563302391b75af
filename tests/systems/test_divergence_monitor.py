"""The divergence monitor stops a simulation at the first sample instant past a bound."""

import numpy as np
from pydrake.systems.analysis import Simulator, SimulatorStatus
from pydrake.systems.framework import DiagramBuilder

from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams.trajectory import InitialPositions, MakePaulPath
from rmfc.scenario import Scenario
from rmfc.systems.monitoring.divergence_monitor import DivergenceMonitor

DS = 1e-3
STOPPED = SimulatorStatus.ReturnReason.kReachedTerminationCondition


def _monitor_at_rest(max_error, max_speed, v=None):
    """(dut, simulator): the monitor fed the arm frozen at the path's start, [q0; v]."""
    scenario = Scenario()
    arm = AddArmPlant(DiagramBuilder(), scenario)
    q0 = InitialPositions(scenario, arm)
    path = MakePaulPath(scenario)
    dut = DivergenceMonitor(arm.plant, arm.control_point, path, DS, max_error, max_speed, path.duration)
    simulator = Simulator(dut)
    velocities = np.zeros(len(q0)) if v is None else v
    dut.get_input_port().FixValue(simulator.get_mutable_context(), np.concatenate([q0, velocities]))
    return dut, simulator, path


def test_a_frozen_arm_is_stopped_at_the_first_sample_its_path_has_left_by_the_bound():
    bound = 2e-3  # m
    dut, simulator, path = _monitor_at_rest(bound, 10.0)
    times = DS * np.arange(1000)
    gone = np.linalg.norm(path.sample(times).p - path.sample(times[:1]).p, axis=1)
    first = times[np.argmax(gone > bound)]  # the desired C moves on, C stays
    status = simulator.AdvanceTo(1.0)
    assert status.reason() == STOPPED
    np.testing.assert_allclose(status.return_time(), first, atol=1e-12)
    assert status.message().startswith(f"diverged at t = {first:.3f} s: control-point error 2.")


def test_a_joint_past_the_speed_bound_stops_the_run_at_its_start():
    v = np.zeros(6)
    v[2] = -10.5  # rad/s on joint 3; the bound is 10
    dut, simulator, path = _monitor_at_rest(0.1, 10.0, v)
    status = simulator.Initialize()
    assert status.reason() == STOPPED and status.return_time() == 0.0
    assert "joint speed 10.50 (bound 10 rad/s or m/s)" in status.message()


def test_within_both_bounds_the_run_goes_on():
    dut, simulator, path = _monitor_at_rest(0.1, 10.0)
    status = simulator.AdvanceTo(0.05)  # by then the path has moved 0.04 mm from the arm
    assert status.reason() == SimulatorStatus.ReturnReason.kReachedBoundaryTime
    np.testing.assert_allclose(simulator.get_context().get_time(), 0.05)
