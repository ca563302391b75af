"""The stand-in robot's hold: a kick to an arm it holds dies out, on every shipped arm."""

import numpy as np
import pytest
from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from rmfc.diagrams.lcm_wire import HoldGains
from rmfc.diagrams.over_lcm import MakeLcmRobot
from rmfc.scenario import load_scenario

#: One free-space scenario per shipped arm: the Stanford arm, the Panda, the UR5, the
#: iiwa-like arm and the 12-joint chain.
ARMS = ("paper", "panda", "ur5", "iiwa_like", "chain12")
KICK = 0.05  # rad/s (m/s), on every joint


@pytest.mark.parametrize("name", ARMS)
def test_a_kick_to_a_held_arm_decays_as_the_holds_second_order(name):
    scenario = load_scenario(name)
    dut = MakeLcmRobot(scenario)
    simulator = Simulator(dut)
    context = simulator.get_mutable_context()
    dut.GetInputPort("lcmt_panda_command").FixValue(context, AbstractValue.Make(lcmt_panda_command().encode()))
    plant = dut.GetSubsystemByName("station").GetSubsystemByName("plant")
    plant_context = plant.GetMyMutableContextFromRoot(context)
    q_hold = plant.GetPositions(plant_context).copy()
    plant.SetVelocities(plant_context, np.full(plant.num_velocities(), KICK))
    peaks = []
    for t in np.arange(0.05, 0.55, 0.05):
        simulator.AdvanceTo(t)
        peaks.append(np.max(np.abs(plant.GetVelocities(plant_context))))
    # Each joint a critically damped second order of wn = 20 rad/s through M(q): from
    # v(0) = KICK, |v(t)| = KICK |1 - wn t| e^(-wn t), 0.0067 KICK at 0.5 s. The
    # discrete plant and the driver's 1 ms ticks leave it within 3x of that.
    wn = HoldGains().wn
    assert max(peaks) <= KICK, peaks
    assert peaks[-1] < 3 * KICK * abs(1 - wn * 0.5) * np.exp(-wn * 0.5), peaks
    # and the arm comes back to the pose held: the kick's drift, KICK / wn, undone
    np.testing.assert_allclose(plant.GetPositions(plant_context), q_hold, atol=0.1 * KICK / wn)
    assert dut.GetOutputPort("holding").Eval(context)[0] == 1.0
