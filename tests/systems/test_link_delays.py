"""A link's delays in one process, and the blocks of the delay-tolerant force loop."""

import numpy as np
import pytest

from helpers import make_arm
from rmfc.app.simulate import metrics, simulate
from rmfc.scenario import load_scenario
from rmfc.systems.robust.applied_wrench_model import AppliedWrenchModel, sensor_jacobian, wrench_of_forces
from rmfc.systems.robust.delay_tolerant_estimator import DelayTolerantEstimator
from rmfc.systems.robust.sample_aligner import SampleAligner
from rmfc.systems.sensors.sample_stamps import SampleStamps
from rmfc.systems.sensors.tick_delay import TickDelay


def _update(dut, context, t, **inputs):
    context.SetTime(t)
    for name, value in inputs.items():
        dut.GetInputPort(name).FixValue(context, value)
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))


def test_tick_delay_hands_each_sample_on_whole_ticks_later():
    dut = TickDelay("actuation", 2, 1e-3, 1e-4, 3, [7.0, -7.0])
    context = dut.CreateDefaultContext()
    outputs = []
    for k in range(8):
        _update(dut, context, k * 1e-3 + 1e-4, actuation=[k, 10.0 * k])
        outputs.append(dut.GetOutputPort("actuation_delayed").Eval(context).copy())
    expected = [[7.0, -7.0]] * 3 + [[k, 10.0 * k] for k in range(5)]  # the sample of 3 ticks before
    np.testing.assert_array_equal(outputs, expected)
    with pytest.raises(ValueError, match="ticks = 0 must be >= 1"):
        TickDelay("actuation", 2, 1e-3, 1e-4, 0, [0.0, 0.0])


# Before a delayed channel's first real sample its stamp is negative: the real one of
# instant 0 is then newer.
@pytest.mark.parametrize("t, state, wrench", [(5.3e-3, 5e-3, 3e-3), (5.05e-3, 5e-3, 2e-3), (0.5e-3, 0.0, -2e-3)])
def test_sample_stamps_say_which_instant_each_delayed_output_holds(t, state, wrench):
    dut = SampleStamps(1e-3, 0, 2, 1e-4)
    context = dut.CreateDefaultContext()
    context.SetTime(t)
    assert dut.GetOutputPort("state_time").Eval(context)[0] == pytest.approx(state, abs=1e-15)
    assert dut.GetOutputPort("wrench_time").Eval(context)[0] == pytest.approx(wrench, abs=1e-15)


def test_the_aligner_pairs_the_wrench_and_the_status_of_one_instant():
    n = 2
    dut = SampleAligner(1e-3, 1e-4, 8, np.zeros(2 * n), np.zeros(n), np.zeros(6))
    context = dut.CreateDefaultContext()
    # Two histories of [stamp, sample] rows, then one latched group per output.
    assert [context.get_discrete_state(i).size() for i in range(context.num_discrete_state_groups())] == [
        8 * 7, 8 * (1 + 3 * n), 6, 2 * n, n, 1]
    for k in range(6):  # the wrench arrives on time, the status two ticks late
        stamp_s = max(k - 2, 0) * 1e-3
        _update(dut, context, k * 1e-3 + 1e-4, wrist_wrench=np.full(6, float(k)), wrench_time=[k * 1e-3],
                estimated_state=np.full(2 * n, 10.0 + stamp_s * 1e3), actuation_reported=np.full(n, -stamp_s * 1e3),
                state_time=[stamp_s])
    out = {name: dut.GetOutputPort(name).Eval(context) for name in
           ("F_S_measured", "estimated_state", "actuation_reported_aligned", "loop_age")}
    np.testing.assert_array_equal(out["F_S_measured"], np.full(6, 3.0))  # the wrench of the status's instant
    np.testing.assert_array_equal(out["estimated_state"], np.full(2 * n, 13.0))
    np.testing.assert_array_equal(out["actuation_reported_aligned"], np.full(n, -3.0))
    assert out["loop_age"][0] == pytest.approx(2e-3, abs=1e-12)
    # The status catches up: a lost wrench sample of that instant pairs with the one before.
    _update(dut, context, 6.1e-3, wrist_wrench=np.full(6, 6.0), wrench_time=[6e-3],
            estimated_state=np.full(2 * n, 20.0), actuation_reported=np.full(n, 0.5), state_time=[6e-3])
    np.testing.assert_array_equal(dut.GetOutputPort("F_S_measured").Eval(context), np.full(6, 6.0))
    assert dut.GetOutputPort("loop_age").Eval(context)[0] == pytest.approx(0.0, abs=1e-12)


@pytest.fixture(scope="module")
def arm8():
    return make_arm(payload_mass=8.0)[0]


def _at(plant, q):
    context = plant.CreateDefaultContext()
    plant.SetPositions(context, q)
    return context


def test_the_reported_torques_give_back_the_wrench_they_were_made_of(arm8):
    plant = arm8.plant
    q = np.array([-0.35, 1.75, 0.74, -0.70, -1.75, -1.90])
    context = _at(plant, q)
    F = np.array([1.0, -2.0, 0.5, 30.0, -12.0, 80.0])
    J_S = sensor_jacobian(plant, context, arm8.sensor_frame)
    np.testing.assert_allclose(wrench_of_forces(J_S, J_S.T @ F), F, rtol=1e-10)
    dut = AppliedWrenchModel(plant, arm8.sensor_frame, arm8.load.spatial_inertia_matrix())
    dut_context = dut.CreateDefaultContext()
    dut.GetInputPort("estimated_state").FixValue(dut_context, np.concatenate([q, np.zeros(6)]))
    dut.GetInputPort("actuation_reported").FixValue(dut_context, plant.MakeActuationMatrix().T @ (J_S.T @ F))
    np.testing.assert_allclose(dut.GetOutputPort("F_S_reported").Eval(dut_context), F, rtol=1e-10)


def test_the_sensor_share_is_what_the_load_needs_of_a_wrench_added_at_S(arm8):
    """S dF is the wrench the load beyond S needs for the acceleration dF causes: the arm at
    rest, J_S^T dF added to the torques, Drake's forward dynamics, M_e times A_S."""
    plant = arm8.plant
    q = np.array([-0.35, 1.75, 0.74, -0.70, -1.75, -1.90])
    dut = AppliedWrenchModel(plant, arm8.sensor_frame, arm8.load.spatial_inertia_matrix())
    dut_context = dut.CreateDefaultContext()
    dut.GetInputPort("estimated_state").FixValue(dut_context, np.concatenate([q, np.zeros(6)]))
    S = dut.GetOutputPort("sensor_share").Eval(dut_context).reshape(6, 6)
    context = _at(plant, q)
    J_S = sensor_jacobian(plant, context, arm8.sensor_frame)
    dF = np.array([0.3, -0.1, 0.2, 5.0, 2.0, -4.0])
    vdot = np.linalg.solve(plant.CalcMassMatrix(context), J_S.T @ dF)  # at rest, the bias cancels out
    A_S = J_S @ vdot  # the spatial acceleration of S's origin, in S (J_S-dot v = 0 at rest)
    np.testing.assert_allclose(S @ dF, arm8.load.spatial_inertia_matrix() @ A_S, rtol=1e-10)
    eigenvalues = np.sort(np.linalg.eigvals(S).real)
    assert 0.0 < eigenvalues[0] and eigenvalues[-1] < 1.0  # a share: the arm takes the rest


def _estimator(F_aw0):
    return DelayTolerantEstimator(2e-3, 1e-3, 1, F_aw0, gain=1.0, compute_offset=1.25e-4)


def test_with_nothing_in_flight_the_step_is_the_papers_compare_add():
    F_aw0, F_mw, F_meas, F_gw = (np.arange(6.0) + c for c in (1.0, 0.5, 3.0, 1.0))
    dut = _estimator(F_aw0)
    context = dut.CreateDefaultContext()
    _update(dut, context, 1.25e-4, F_S_desired=F_mw, F_S_measured=F_meas, F_S_gravity=F_gw,
            F_S_reported=F_aw0, sensor_share=np.full(36, 0.3))
    np.testing.assert_allclose(dut.GetOutputPort("F_S_applied").Eval(context), F_aw0 + F_mw - (F_meas - F_gw), rtol=1e-15)


def test_the_wrench_in_flight_is_counted_as_the_sensor_will_read_it():
    F_aw0 = np.full(6, 10.0)
    S = np.diag([0.1, 0.2, 0.3, 0.4, 0.5, 0.6])
    F_rep = np.full(6, 4.0)  # 6 of each component still in flight
    dut = _estimator(F_aw0)
    context = dut.CreateDefaultContext()
    _update(dut, context, 1.25e-4, F_S_desired=np.ones(6), F_S_measured=np.full(6, 2.0), F_S_gravity=np.zeros(6),
            F_S_reported=F_rep, sensor_share=S.ravel())
    predicted = 2.0 + S @ (F_aw0 - F_rep)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_applied").Eval(context), F_aw0 + 1.0 - predicted, rtol=1e-15)


#: Peak control-point error (mm) of the delay-tolerant loop on `paper_8kg` in one
#: process (`rmfc sweep link_delays`, 2026-12-17): no delay, and each channel delayed.
REFERENCE_PEAK_MM = {"none": 1.015, "actuation_ticks": 0.763, "state_ticks": 1.628, "wrench_ticks": 0.883}
DELAYS = {"actuation_ticks": 3, "state_ticks": 3, "wrench_ticks": 2}


def _peak_mm(**delays):
    scenario = load_scenario("link_8kg").with_(**{f"delays.{k}": v for k, v in delays.items()})
    return metrics(simulate(scenario))


@pytest.mark.slow
@pytest.mark.parametrize("channel", ["none", *DELAYS])
def test_the_delay_tolerant_loop_tracks_within_twice_the_undelayed_peak(channel):
    run = _peak_mm(**({} if channel == "none" else {channel: DELAYS[channel]}))
    assert not run["diverged"], run["diverged_reason"]
    np.testing.assert_allclose(run["peak_error_mm"]["norm"], REFERENCE_PEAK_MM[channel], rtol=0.1)
    assert run["peak_error_mm"]["norm"] <= 2 * REFERENCE_PEAK_MM["none"]


@pytest.mark.slow
def test_the_papers_compare_add_diverges_with_two_ticks_of_actuation_delay():
    scenario = load_scenario("paper_8kg").with_(**{"delays.actuation_ticks": 2})
    run = metrics(simulate(scenario))
    assert run["diverged"], run  # the loop of section 20: g s = 0.9 > 0.62 on the strong axes
    one_tick = metrics(simulate(scenario.with_(**{"delays.actuation_ticks": 1})))
    assert not one_tick["diverged"]
    np.testing.assert_allclose(one_tick["peak_error_mm"]["norm"], 1.044, rtol=0.1)
