"""The whole diagram on the paper's scenario: its start, and the plant step's effect.

The tracking itself is pinned to a reference in tests/test_pinned.py."""

import numpy as np
import pytest

from rmfc.diagrams import MakeRmfcDiagram
from rmfc.scenario import Scenario
from rmfc.app.simulate import metrics, simulate


def test_default_context_starts_at_rest_at_the_first_set_point_holding_the_load():
    diagram = MakeRmfcDiagram(Scenario().with_(**{"payload.mass": 3.0}))
    context = diagram.CreateDefaultContext()
    plant = diagram.GetSubsystemByName("station").GetSubsystemByName("plant")
    plant_context = plant.GetMyContextFromRoot(context)
    X_WC = plant.GetFrameByName("control_point").CalcPoseInWorld(plant_context)
    X_WC_d = diagram.GetOutputPort("X_WC_desired").Eval(context)
    np.testing.assert_allclose(X_WC.translation(), X_WC_d.translation(), atol=1e-12)
    np.testing.assert_allclose(X_WC.rotation().matrix(), X_WC_d.rotation().matrix(), atol=1e-12)
    np.testing.assert_allclose(plant.GetVelocities(plant_context), 0, atol=0)
    F_aw = diagram.GetOutputPort("F_S_applied").Eval(context)
    np.testing.assert_allclose(np.linalg.norm(F_aw[3:]), 3.5 * 9.81, rtol=1e-12)


@pytest.mark.slow
def test_halving_the_plant_step_changes_the_peak_error_by_under_5_percent():
    for load in (0.0, 8.0):
        base = Scenario().with_(**{"payload.mass": load, "trajectory.settle_time": 0.0})
        coarse = metrics(simulate(base))["peak_error_mm"]["norm"]
        fine_scenario = base.with_(**{"plant.time_step": base.plant.time_step / 2})
        fine = metrics(simulate(fine_scenario))["peak_error_mm"]["norm"]
        assert abs(fine - coarse) / fine < 0.05, (load, coarse, fine)
