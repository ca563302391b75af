"""The closed loop, pinned: the paper grid, each ablation and baseline, the faults inside
the loop and the torque clamp, within 10 % of a committed reference, each block moving the
result in its expected direction; and the loop's timing and wiring, exactly."""

import json

import numpy as np
import pytest
from pydrake.systems.analysis import Simulator

from closed_loop_reference import METRICS, REFERENCE, RUNS, measure
from rmfc import MakeRmfcController, MakeRmfcDiagram, Scenario
from rmfc.controller_config import Feedforward, NoEstimator
from rmfc.diagrams.blocks import MakeStageArgs
from rmfc.systems.stages.mass_centre_servo import paper_zeta

PINNED = json.loads(REFERENCE.read_text())["runs"]
ARM_MASS = 20.77  # kg, the Stanford arm's moving links (docs/algorithm.md, section 9)


@pytest.fixture(scope="module")
def measured(tmp_path_factory):
    return measure(tmp_path_factory.mktemp("pinned"))


def test_the_reference_covers_every_run():
    assert set(PINNED) == set(RUNS)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(RUNS))
def test_every_run_is_within_10_percent_of_the_reference(measured, name):
    got, ref = measured[name], PINNED[name]
    assert got["diverged"] == ref["diverged"]
    for key in METRICS:
        if ref[key] is None:  # a baseline has no force loop
            assert got[key] is None, key
            continue
        # 10 % of the reference; 0.1 um (or 1e-4 of a ratio) where it is zero.
        np.testing.assert_allclose(got[key], ref[key], rtol=0.10, atol=1e-4, err_msg=key)


def _peak(m, name):
    return m[name]["peak_error_mm.norm"]


def _final(m, name):
    return m[name]["final_error_mm"]


@pytest.mark.slow
def test_each_block_moves_the_result_in_its_expected_direction(measured):
    m = measured
    for load in ("0kg", "1kg", "3kg", "8kg"):  # claim 1: N = 2 beats N = 1
        assert _peak(m, f"paper_{load}_N2") < _peak(m, f"paper_{load}_N1")
        assert _final(m, f"paper_{load}_N2") < _final(m, f"paper_{load}_N1")
    finals = [_final(m, f"paper_{load}_N2") for load in ("0kg", "1kg", "3kg", "8kg")]
    assert finals == sorted(finals, reverse=True)  # claim 2: heavier, smaller (final)
    clean = "paper_3kg_N2"
    assert m["ablation feedforward 3kg"]["diverged"] and m["ablation none 3kg"]["diverged"]
    assert not m[clean]["diverged"]
    # zeta = 1 underdamps the light load (peak up) but settles a heavy one faster.
    assert _peak(m, "ablation unit damping 3kg") > _peak(m, clean)
    assert _final(m, "ablation unit damping 8kg") < _final(m, "paper_8kg_N2")
    # The full-model baselines track tighter; J^T + gravity with a fixed stiffness, looser.
    assert _peak(m, "baseline osc 3kg") < _peak(m, clean)
    assert _peak(m, "baseline joint_inverse_dynamics 3kg") < _peak(m, clean)
    assert _peak(m, "baseline jt_gravity 3kg") > _peak(m, clean)
    for fault in ("bias 0.5 N", "noise 2 N", "dropout 0.6", "saturation 20 N", "torque limit 50"):
        assert _peak(m, f"fault {fault} 3kg") > _peak(m, clean), fault
    assert m["fault torque limit 50 3kg"]["torque_saturated_fraction"] > 0
    assert m[clean]["torque_saturated_fraction"] == 0


def test_each_compare_add_runs_half_a_plant_step_after_its_samples():
    """F_aw changes between 0.25 and 0.75 plant steps after each sensor sample (so the new
    torque acts from the next plant step), and at no other time."""
    scenario = Scenario().with_(**{"payload.mass": 8.0})
    h, dS = scenario.plant.time_step, scenario.sensor.period
    diagram = MakeRmfcDiagram(scenario)
    simulator = Simulator(diagram)
    port = diagram.GetOutputPort("F_S_applied")

    def F_aw(t):
        simulator.AdvanceTo(t)
        return port.Eval(simulator.get_context()).copy()

    for sample in (0.100, 0.101):  # the two compare-adds of one servo period (N = 2)
        before, early, late, next_step = (F_aw(sample + f * h) for f in (-0.25, 0.25, 0.75, 1.25))
        np.testing.assert_array_equal(early, before)  # nothing at the sample instant
        assert np.linalg.norm(late - early) > 1e-3  # the compare-add, half a step in
        np.testing.assert_array_equal(next_step, late)
    assert sample + dS < 0.103


@pytest.mark.parametrize("load, damping, zeta", [
    (0.0, "!PaperZeta {}", paper_zeta(ARM_MASS, 0.0, 0.5)),
    (8.0, "!PaperZeta {}", paper_zeta(ARM_MASS, 0.0, 8.5)),
    (8.0, "!UnitDamping {}", 1.0),
])
def test_the_servo_in_the_controller_has_the_damping_rules_gain(load, damping, zeta):
    """A unit velocity error of M along M's x asks for m_e Kv, Kv = 2 zeta wn."""
    scenario = Scenario().with_(**{"payload.mass": load, "controller.servo.damping": damping})
    servo = MakeRmfcController(scenario).GetSubsystemByName("servo")
    context = servo.CreateDefaultContext()
    for name, value in (("X_me", np.zeros(6)), ("Xdot_me", [0, 0, 0, 1.0, 0, 0]), ("Xddot_md", np.zeros(6))):
        servo.GetInputPort(name).FixValue(context, value)
    force = servo.GetOutputPort("F_S_desired").Eval(context)[3:]
    m_e, wn = load + 0.5, scenario.controller.wn
    np.testing.assert_allclose(np.linalg.norm(force), m_e * 2 * zeta * wn, rtol=1e-3)


@pytest.mark.parametrize("estimator, gravity_gain", [(Feedforward(), 1.0), (NoEstimator(), 0.0)])
def test_the_feedforward_ablations_apply_F_mw_plus_their_share_of_F_gw(estimator, gravity_gain):
    dut = estimator.build(MakeStageArgs(Scenario()))
    context = dut.CreateDefaultContext()
    F_mw, F_meas, F_gw = np.arange(6.0), np.full(6, 10.0), np.array([0.1, -0.2, 0.3, 0.0, 0.0, 4.905])
    for name, value in (("F_S_desired", F_mw), ("F_S_measured", F_meas), ("F_S_gravity", F_gw)):
        dut.GetInputPort(name).FixValue(context, value)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_applied").Eval(context), F_mw + gravity_gain * F_gw, rtol=1e-15)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_observed").Eval(context), F_meas - F_gw, rtol=1e-15)


@pytest.mark.slow
@pytest.mark.parametrize("arm", ["panda", "ur5"])
def test_the_real_arms_end_within_a_millimetre_of_the_path(measured, arm):
    assert _final(measured, f"{arm} rmfc 1kg") < 1.0
    assert not measured[f"{arm} rmfc 1kg"]["diverged"]
