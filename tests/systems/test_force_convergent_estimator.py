"""Stage 4, the force-convergent estimator: its compare-add converges as (1 - s)^k."""

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder, LeafSystem

from rmfc.systems.stages.force_convergent_estimator import ForceConvergentEstimator


class _ProportionalLoad(LeafSystem):
    """A stand-in plant and sensor: the observed wrench is s times the applied one."""

    def __init__(self, s):
        super().__init__()
        self._s = s
        self._F = self.DeclareVectorInputPort("F_S_applied", 6)
        self.DeclareVectorOutputPort(
            "F_S_measured", 6, lambda c, o: o.SetFromVector(self._s * self._F.Eval(c))
        )


def _estimator_loop(s, N, F_mw, F0, servo=2e-3, sensor=1e-3):
    builder = DiagramBuilder()
    dut = builder.AddSystem(ForceConvergentEstimator(servo, sensor, N, F0))
    load = builder.AddSystem(_ProportionalLoad(s))
    builder.Connect(dut.GetOutputPort("F_S_applied"), load.get_input_port())
    builder.Connect(load.get_output_port(), dut.GetInputPort("F_S_measured"))
    diagram = builder.Build()
    context = diagram.CreateDefaultContext()
    dut_context = dut.GetMyMutableContextFromRoot(context)
    dut.GetInputPort("F_S_desired").FixValue(dut_context, F_mw)
    dut.GetInputPort("F_S_gravity").FixValue(dut_context, np.zeros(6))
    return Simulator(diagram, context), dut, dut_context


@pytest.mark.parametrize("s", [0.05, 0.3, 0.9, 1.5])
def test_estimator_converges_as_one_minus_s_to_the_k(s, rng):
    F_mw, F0 = rng.normal(size=6), rng.normal(size=6)
    simulator, dut, dut_context = _estimator_loop(s, 2, F_mw, F0)
    e0 = F_mw - s * F0
    for k in range(1, 30):
        # Step k happens at (k - 1) ms + the compute offset: look just after it.
        simulator.AdvanceTo((k - 1) * 1e-3 + 5e-4)
        F_aw = dut.GetOutputPort("F_S_applied").Eval(dut_context)
        np.testing.assert_allclose(F_mw - s * F_aw, (1 - s) ** k * e0, rtol=1e-9, atol=1e-14)


def test_estimator_with_N_1_steps_once_per_servo_period(rng):
    s, F_mw, F0 = 0.3, rng.normal(size=6), np.zeros(6)
    simulator, dut, dut_context = _estimator_loop(s, 1, F_mw, F0)
    for k in range(1, 10):
        simulator.AdvanceTo((k - 1) * 2e-3 + 1.5e-3)  # after step k, before step k+1
        F_aw = dut.GetOutputPort("F_S_applied").Eval(dut_context)
        np.testing.assert_allclose(F_mw - s * F_aw, (1 - s) ** k * F_mw, rtol=1e-9)


def test_estimator_starts_from_F_gw_and_observes_net_wrench():
    F_gw = np.array([0.1, -0.2, 0.0, 0.0, 0.0, 29.43])
    dut = ForceConvergentEstimator(2e-3, 1e-3, 2, F_gw)
    context = dut.CreateDefaultContext()
    np.testing.assert_allclose(dut.GetOutputPort("F_S_applied").Eval(context), F_gw, rtol=0)
    dut.GetInputPort("F_S_measured").FixValue(context, F_gw + 1.0)
    dut.GetInputPort("F_S_gravity").FixValue(context, F_gw)
    dut.GetInputPort("F_S_desired").FixValue(context, np.zeros(6))
    np.testing.assert_allclose(dut.GetOutputPort("F_S_observed").Eval(context), np.ones(6), rtol=1e-15)


def test_estimator_refuses_N_outside_its_range():
    with pytest.raises(ValueError, match="N = 3 must be in 1..2"):
        ForceConvergentEstimator(2e-3, 1e-3, 3, np.zeros(6))
