"""Swap RMFC's force-convergent estimator for your own LeafSystem, and compare.

    python examples/custom_estimator.py [SECONDS]     # default: the whole scenario
"""

import sys

from pydrake.systems.framework import BasicVector

from rmfc import load_scenario, metrics, simulate
from rmfc.leaf_system import LeafSystem  # pydrake's, without a lookup at every step


class HalfStepEstimator(LeafSystem):
    """F_aw <- F_aw + 0.5 (F_mw - F_o), F_o = F_measured - F_gw, at every sensor sample."""

    def __init__(self, args, gain=0.5):  # args: rmfc.diagrams.StageArgs
        super().__init__()
        self._gain = gain
        self._in = {n: self.DeclareVectorInputPort(n, 6) for n in ("F_S_desired", "F_S_measured", "F_S_gravity")}
        state = self.DeclareDiscreteState(BasicVector(args.initial_F_S_gravity))
        self.DeclarePeriodicDiscreteUpdateEvent(args.sensor_period, args.compute_offset, self._add)
        self.DeclareStateOutputPort("F_S_applied", state)
        self.DeclareVectorOutputPort("F_S_observed", 6, lambda c, o: o.SetFromVector(self._observed(c)))

    def _observed(self, context):
        return self._in["F_S_measured"].Eval(context) - self._in["F_S_gravity"].Eval(context)

    def _add(self, context, state):
        F_aw = context.get_discrete_state_vector().value()
        state.set_value(F_aw + self._gain * (self._in["F_S_desired"].Eval(context) - self._observed(context)))


if __name__ == "__main__":
    scenario = load_scenario("paper").with_(**{"payload.mass": 8.0})
    duration = float(sys.argv[1]) if len(sys.argv) > 1 else None
    for blocks in (None, {"estimator": HalfStepEstimator}):
        m = metrics(simulate(scenario, duration=duration, blocks=blocks))
        print(f"{m['controller']}: peak {m['peak_error_mm']['norm']:.4f} mm, final {m['final_error_mm']:.4f} mm, "
              f"estimator {m['blocks']['estimator']}")
