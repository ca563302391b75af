"""rmfc's LeafSystem base: pydrake's, with the same witness-function behaviour."""

import numpy as np
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import PublishEvent, WitnessFunctionDirection

from rmfc.leaf_system import LeafSystem


class _Plain(LeafSystem):
    pass


class _Alarm(LeafSystem):
    """One witness function, t - 0.3, whose crossing publishes the time it fired."""

    def __init__(self):
        super().__init__()
        self.fired = []
        self._witness = self.MakeWitnessFunction(
            "t - 0.3", WitnessFunctionDirection.kCrossesZero, lambda context: context.get_time() - 0.3,
            PublishEvent(lambda context, event: self.fired.append(context.get_time())),
        )

    def DoGetWitnessFunctions(self, context):
        return [self._witness]


def test_a_system_without_witness_functions_reports_none():
    dut = _Plain()
    assert dut.GetWitnessFunctions(dut.CreateDefaultContext()) == []


def test_a_subclass_that_overrides_the_witness_functions_still_has_them_fire():
    dut = _Alarm()
    assert len(dut.GetWitnessFunctions(dut.CreateDefaultContext())) == 1
    simulator = Simulator(dut)
    simulator.get_mutable_context().SetAccuracy(1e-6)  # the witness isolates its crossing
    simulator.AdvanceTo(1.0)
    assert len(dut.fired) == 1
    np.testing.assert_allclose(dut.fired[0], 0.3, atol=1e-4)
