"""The robust variant's blocks, each on its own (docs/algorithm.md, sections 14-17)."""

import numpy as np
import pytest

from rmfc.diagrams import BlockError, MakeRmfcController
from rmfc.controller_config import CappedZeta, ForceConvergent, LoadMatched
from rmfc.diagrams.blocks import MakeStageArgs
from rmfc.load import LoadModel
from rmfc.scenario import Scenario, ScenarioError, validate
from rmfc.spatial import wrench_transfer_matrix
from rmfc.systems.robust.mass_centre_pid_servo import MassCentrePidServo
from rmfc.systems.stages.mass_centre_servo import paper_zeta, servo_zeta
from pydrake.math import RigidTransform


def _load():
    return LoadModel(3.5, RigidTransform([0.0, 0.01, 0.084]), np.array([0.01, 0.012, 0.008]))


def _pid(dt=2e-3, Ti=0.5, limit=(200.0, 5.0)):
    dut = MassCentrePidServo(_load(), wn=20.0, zeta=3.0, servo_period=dt, integral_time=Ti, integral_limit=limit)
    context = dut.CreateDefaultContext()
    for name in ("Xdot_me", "Xddot_md"):
        dut.GetInputPort(name).FixValue(context, np.zeros(6))
    return dut, context


def _tick(dut, context, k):
    """k forced discrete updates (every periodic event of the block at once)."""
    for _ in range(k):
        update = dut.AllocateDiscreteVariables()
        dut.CalcForcedDiscreteVariableUpdate(context, update)
        context.SetDiscreteState(update)


def test_pid_integral_after_k_ticks_is_k_dt_e():
    dut, context = _pid()
    e = np.array([1e-3, -2e-3, 0.5e-3, 2e-4, -1e-4, 3e-4])
    dut.GetInputPort("X_me").FixValue(context, e)
    _tick(dut, context, 7)
    np.testing.assert_allclose(context.get_discrete_state_vector().value(), 7 * 2e-3 * e, rtol=1e-12)
    # The output is the PD wrench plus M Ki z, moved to S.
    Kp, Ki = 400.0, 400.0 / 0.5
    expected = wrench_transfer_matrix(_load().X_SM) @ _load().mass_matrix() @ (-Kp * e - Ki * 7 * 2e-3 * e)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_desired").Eval(context), expected, rtol=1e-12)


def test_pid_anti_windup_clamps_the_integral_at_its_bound():
    dut, context = _pid(limit=(200.0, 5.0))
    dut.GetInputPort("X_me").FixValue(context, np.array([1.0, -1.0, 1.0, 0.1, -0.1, 0.1]))
    _tick(dut, context, 5000)  # 10 s of a large error
    Ki = 400.0 / 0.5
    np.testing.assert_allclose(
        Ki * context.get_discrete_state_vector().value(), [200, -200, 200, 5, -5, 5], rtol=1e-12
    )
    # It unwinds at once when the error changes sign: one tick back from the bound.
    dut.GetInputPort("X_me").FixValue(context, np.array([-1.0, 1.0, -1.0, -0.1, 0.1, -0.1]))
    _tick(dut, context, 1)
    np.testing.assert_allclose(
        Ki * context.get_discrete_state_vector().value(),
        [200 - Ki * 2e-3, -200 + Ki * 2e-3, 200 - Ki * 2e-3, 5 - Ki * 2e-4, -5 + Ki * 2e-4, 5 - Ki * 2e-4],
        rtol=1e-12,
    )


def test_capped_zeta_and_load_matched_gain():
    for mass, zeta_paper in ((0.0, (20.77 + 0.5) / 0.5), (8.0, (20.77 + 8.5) / 8.5)):
        scenario = Scenario().with_(**{"payload.mass": mass, "controller.servo.damping": CappedZeta(zeta_max=20.0)})
        args = MakeStageArgs(scenario)
        zeta_of_paper = paper_zeta(args.arm_mass, 0.0, args.load.mass)
        np.testing.assert_allclose(zeta_of_paper, zeta_paper, rtol=2e-3)
        np.testing.assert_allclose(servo_zeta(args, CappedZeta(zeta_max=20.0)), min(zeta_of_paper, 20.0), rtol=1e-12)
        load_matched = LoadMatched(ratio=0.14).build
        np.testing.assert_allclose(load_matched(args).gain(args.load.mass), max(1.0, 0.14 * zeta_of_paper), rtol=1e-12)
        half = MakeStageArgs(scenario.with_(**{"controller.N": 1}))  # half the samples compared
        np.testing.assert_allclose(load_matched(half).gain(args.load.mass), max(1.0, 0.07 * zeta_of_paper), rtol=1e-12)
        assert type(ForceConvergent().build(args)).__name__ == "ForceConvergentEstimator"


@pytest.mark.parametrize("key, value, message", [
    ("controller.tare", "!AtRest {samples: 0}", "controller.tare.samples: must be in [1, 100000] sensor ticks, got 0"),
    ("controller.servo", "!Pid {integral_time: 0.0}", "controller.servo.integral_time: must be in (0, 1000] s, got 0"),
    ("controller.servo", "!Pid {integral_limit: [1.0]}", "controller.servo.integral_limit: needs 2 numbers, got 1"),
    ("controller.servo", "!Pid {integral_limit: [1.0, -1.0]}",
     "controller.servo.integral_limit: must be in (0, 1e+06] rad/s^2, m/s^2, got -1"),
    ("controller.servo.damping", "!CappedZeta {zeta_max: 0.5}", "controller.servo.damping.zeta_max: must be in [1, 1000], got 0.5"),
    ("controller.estimator", "!LoadMatched {ratio: 2.0}", "controller.estimator.ratio: must be in (0, 1], got 2"),
    ("controller.estimator", "!ForceConvergent {add_gain: 2.0}", "controller.estimator.add_gain: must be in (0, 2), got 2"),
])
def test_bad_robust_values_are_refused_naming_the_key(key, value, message):
    with pytest.raises(ScenarioError) as e:
        validate(Scenario().with_(**{key: value}), where="s.yaml")
    assert str(e.value) == f"s.yaml: {message}"


@pytest.mark.parametrize("key, value, message", [
    ("controller.servo", "pi", "override controller.servo: 'pi' is the old form; now controller.servo: !Pd | !Pid"),
    ("controller.skip_stale", True, "override controller.skip_stale: an old key; now controller.estimator.skip_stale"),
    ("controller.loop_gain", "load_matched", "override controller.loop_gain: an old key; now controller.estimator: !LoadMatched"),
    ("controller.estimator", "!Adaptive {}", "override controller.estimator: !Adaptive is not one of !ForceConvergent, !LoadMatched"),
    ("controller.estimator.skip_stale", True, "override controller.estimator.skip_stale: no such key for ForceConvergent"),
    ("controller.tare", "!Weigh {sample: 3}", "override controller.tare.sample: unknown key for Weigh (known: samples)"),
])
def test_a_slot_is_chosen_by_its_tag_and_old_keys_name_the_new_one(key, value, message):
    with pytest.raises(ScenarioError) as e:
        Scenario().with_(**{key: value})
    assert str(e.value).startswith(message), str(e.value)


def test_the_paper_scenario_has_no_tare_slot_and_a_bad_tare_block_is_refused():
    controller = MakeRmfcController(Scenario())
    names = {controller.GetSystems()[i].get_name() for i in range(len(controller.GetSystems()))}
    assert "sensor_tare" not in names
    from rmfc.systems.stages.mass_centre_servo import MassCentreServo
    with pytest.raises(BlockError, match=r"blocks\['sensor_tare'\] \(.*MassCentreServo\): no input port 'estimated_state'"):
        MakeRmfcController(Scenario(), blocks={"sensor_tare": lambda a: MassCentreServo(a.load, 10.0, 1.0)})


# --- the sensor tare (section 14) ---------------------------------------------------

from pydrake.multibody.tree import JacobianWrtVariable  # noqa: E402

from rmfc.diagrams.arm_plant import ControlArm  # noqa: E402
from rmfc.spatial import gravity_holding_wrench  # noqa: E402
from rmfc.systems.robust.load_matched_estimator import LoadMatchedEstimator  # noqa: E402
from rmfc.systems.robust.sensor_tare import STATE, SensorTare  # noqa: E402

BIAS = np.array([0.2, -0.1, 0.15, 2.0, -1.5, 1.0])


def _tare(samples, weigh=False, mass=3.0):
    args = MakeStageArgs(Scenario().with_(**{"payload.mass": mass}))
    hand = args.hand if weigh else None
    dut = SensorTare(args.plant, args.sensor_frame, args.load, 1e-3, samples, weigh=weigh, hand=hand, gravity=args.gravity)
    return dut, dut.CreateDefaultContext(), args


def _F_gw(args, load, q):
    context = args.plant.CreateDefaultContext()
    args.plant.SetPositions(context, q)
    R_WS = args.sensor_frame.CalcPoseInWorld(context).rotation()
    return gravity_holding_wrench(R_WS, load[1], load[0], args.gravity)


def _feed(dut, context, x, reading):
    dut.GetInputPort("estimated_state").FixValue(context, x)
    dut.GetInputPort("F_S_raw").FixValue(context, reading)
    _tick(dut, context, 1)


def test_tare_of_one_sample_is_the_reading_minus_F_gw_exactly():
    dut, context, args = _tare(samples=1)
    x0 = np.concatenate([args.q0, np.zeros(6)])
    F_gw = args.initial_F_S_gravity
    _feed(dut, context, x0, F_gw + BIAS)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_offset").Eval(context), BIAS, atol=1e-12)
    # Held from now on: a later reading does not move it, and is tared by it.
    _feed(dut, context, x0, F_gw + 5.0)
    later = F_gw + np.arange(6.0)
    dut.GetInputPort("F_S_raw").FixValue(context, later)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_measured").Eval(context), later - BIAS, atol=1e-12)


def test_tare_keeps_each_part_in_its_own_named_state_group():
    dut, context, args = _tare(samples=2, weigh=True)
    assert [context.get_discrete_state(i).size() for i in range(context.num_discrete_state_groups())] == list(STATE.values())
    x0 = np.concatenate([args.q0, np.zeros(6)])
    reading = args.initial_F_S_gravity + BIAS
    for _ in range(3):  # the third tick finds the tare done and changes nothing
        _feed(dut, context, x0, reading)
    ticks, load, sums = (context.get_discrete_state(list(STATE).index(k)).value() for k in ("ticks", "load", "reading_sum"))
    np.testing.assert_array_equal(ticks, [2.0])
    np.testing.assert_allclose(sums, 2 * reading, rtol=1e-15)
    np.testing.assert_array_equal(load, dut.GetOutputPort("load_mass_com").Eval(context))


def test_tare_averages_and_removes_the_momentum_change_of_a_sagging_hand():
    """The hand accelerates uniformly (the arm sagging at the start): the readings carry
    m a on top of F_gw + b, and the tare still finds b (force part)."""
    dut, context, args = _tare(samples=10)
    plant, S = args.plant, args.sensor_frame
    u = np.array([0.3, -0.2, 0.1, 0.5, -0.4, 0.2])  # joint accelerations, rad/s^2 (m/s^2)
    pc = plant.CreateDefaultContext()
    plant.SetPositions(pc, args.q0)
    J_WM = plant.CalcJacobianTranslationalVelocity(
        pc, JacobianWrtVariable.kV, S, args.load.X_SM.translation(), plant.world_frame(), plant.world_frame())
    R_SW = S.CalcPoseInWorld(pc).rotation().inverse().matrix()
    f_net_S = R_SW @ (args.load.mass * J_WM @ u)  # m a of M, in S: v grows linearly, w x v is second order
    reading = args.initial_F_S_gravity + BIAS + np.concatenate([np.zeros(3), f_net_S])
    for k in range(4):
        _feed(dut, context, np.concatenate([args.q0, k * 1e-3 * u]), reading)
    # Ticks 0..2 averaged, with the momentum change of ticks 0 -> 3 (w x v terms are of
    # order |v|^2, 1e-6 here).
    np.testing.assert_allclose(dut.GetOutputPort("F_S_offset").Eval(context)[3:], BIAS[3:], atol=1e-4)
    assert np.linalg.norm(f_net_S) > 0.5  # the sag would have been taken for bias


def test_weighing_finds_the_load_mass_and_places_it_at_the_payload_centre():
    dut, context, args = _tare(samples=5, weigh=True, mass=3.0)  # the model believes 3 kg
    hand = ControlArm(Scenario()).load
    m_true = 4.5  # kg beyond S: hand 0.5 + payload 4.0
    p_payload = (args.load.mass * args.load.X_SM.translation() - hand.mass * hand.X_SM.translation()) / (args.load.mass - hand.mass)
    p_true = (hand.mass * hand.X_SM.translation() + 4.0 * p_payload) / m_true
    F_true = _F_gw(args, (m_true, p_true), args.q0)
    # A bias across gravity only: all of it is offset, none of it mass.
    g_S = F_true[3:] / np.linalg.norm(F_true[3:])
    bias = BIAS.copy()
    bias[3:] -= (bias[3:] @ g_S) * g_S
    for _ in range(6):
        _feed(dut, context, np.concatenate([args.q0, np.zeros(6)]), F_true + bias)
    m_p = dut.GetOutputPort("load_mass_com").Eval(context)
    np.testing.assert_allclose(m_p[0], m_true, rtol=1e-12)
    np.testing.assert_allclose(m_p[1:], p_true, atol=1e-12)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_offset").Eval(context), bias, atol=1e-10)


# --- the load-matched force loop (section 16) ---------------------------------------

def _matched(skip_stale=False):
    dut = LoadMatchedEstimator(2e-3, 1e-3, 2, np.zeros(6), arm_mass=20.77, load_mass=3.5,
                               ratio=0.14, skip_stale=skip_stale)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("F_S_desired").FixValue(context, np.ones(6))
    dut.GetInputPort("F_S_gravity").FixValue(context, np.zeros(6))
    dut.GetInputPort("F_S_measured").FixValue(context, np.full(6, 0.25))
    return dut, context


def _applied(dut, context):
    return dut.GetOutputPort("F_S_applied").Eval(context)


def test_matched_gain_is_ratio_times_the_paper_share_and_follows_a_weighed_mass():
    dut, context = _matched()
    np.testing.assert_allclose(dut.gain(0.5), 0.14 * 21.27 / 0.5, rtol=1e-12)
    np.testing.assert_allclose(dut.gain(8.5), 1.0, rtol=0)  # never below the paper's step
    _tick(dut, context, 1)
    np.testing.assert_allclose(_applied(dut, context), np.full(6, 0.75 * dut.gain(3.5)), rtol=1e-12)
    dut.GetInputPort("load_mass_com").FixValue(context, [1.5, 0, 0, 0.08])
    _tick(dut, context, 1)
    np.testing.assert_allclose(_applied(dut, context), np.full(6, 0.75 * (dut.gain(3.5) + dut.gain(1.5))), rtol=1e-12)


@pytest.mark.parametrize("skip_stale, steps", [(False, 3), (True, 1)])
def test_a_held_sample_is_compared_once_when_stale_samples_are_skipped(skip_stale, steps):
    dut, context = _matched(skip_stale)
    _tick(dut, context, 3)  # the same (held) sample three times
    np.testing.assert_allclose(_applied(dut, context), np.full(6, steps * 0.75 * dut.gain(3.5)), rtol=1e-12)


def test_the_integral_scales_with_the_payload_share_and_vanishes_for_the_bare_hand():
    load = _load()  # 3.5 kg beyond S
    dut = MassCentrePidServo(load, 20.0, 3.0, 2e-3, 0.2, (200.0, 5.0), hand_mass=0.5)
    context = dut.CreateDefaultContext()
    for name in ("Xdot_me", "Xddot_md"):
        dut.GetInputPort(name).FixValue(context, np.zeros(6))
    e = np.full(6, 1e-4)
    dut.GetInputPort("X_me").FixValue(context, e)
    _tick(dut, context, 3)
    WM = wrench_transfer_matrix(load.X_SM) @ load.mass_matrix()
    Ki = 400.0 / 0.2 * (3.0 / 3.5)
    np.testing.assert_allclose(dut.GetOutputPort("F_S_desired").Eval(context), WM @ (-400.0 * e - Ki * 3 * 2e-3 * e), rtol=1e-12)
    # A weighed load of the hand alone: M scaled to 0.5 kg, no integral left.
    dut.GetInputPort("load_mass_com").FixValue(context, [0.5, 0.0, 0.0, 0.03])
    np.testing.assert_allclose(dut.GetOutputPort("F_S_desired").Eval(context), (0.5 / 3.5) * WM @ (-400.0 * e), rtol=1e-12)


def test_the_matched_gain_is_bounded_however_light_the_load():
    """ratio (m_a + m_e)/m_e grows without bound as m_e goes to 0; g stops at max_gain."""
    args = MakeStageArgs(Scenario())
    dut = LoadMatched().build(args)
    gains = [dut.gain(m_e) for m_e in (1e-3, 0.2, 0.5)]
    np.testing.assert_allclose(gains, [6.0, 6.0, 0.08 * (args.arm_mass + 0.5) / 0.5], rtol=1e-12)
