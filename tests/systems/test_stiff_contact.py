"""The stiff face's blocks, step by step: k̂ on touch, tau_n of k̂, the touch speed, the
force integral (docs/contact.md, "Stiff faces")."""

import dataclasses

import numpy as np
import pytest

from rmfc.contact_task import ContactPlan
from rmfc.diagrams.blocks import MakeStageArgs
from rmfc.scenario import load_scenario, set_point_pose
from rmfc.systems.contact.force_integral import ForceIntegralStep, integral_gain
from rmfc.systems.contact.impact_approach import SlowTouch, touch_speed_limit
from rmfc.systems.contact.normal_damping import StiffnessDamping, damping_time_for
from rmfc.systems.contact.stiffness_estimate import OnTouch, line_slope


def _touch(step, depths, forces):
    """The estimate's groups after one tick per (depth, force), pressing throughout."""
    held = {name: value.copy() for name, value in step.initial.items()}
    for depth, force in zip(depths, forces):
        held = held | step.update(held, depth, force, True)
    return held


def test_k_hat_of_a_linear_spring_is_its_stiffness():
    """A spring of 3e5 N/m pressed from 2 N, 1 um a tick: the force of each tick is the
    penetration of the one before (the servo's sample lags the sensor's by a tick)."""
    k, ticks = 3e5, 10
    step = OnTouch(window=ticks * 0.002).build(expected=1e6, servo_period=0.002, min_force=2.0)
    depth = 0.03 + 1e-6 * np.arange(ticks + 1)
    force = 2.0 + k * (depth - depth[0])
    held = _touch(step, depth[:-1], force[1:])  # tick j: the depth before it, the force after
    np.testing.assert_allclose(step.stiffness(held), k, rtol=0.01)


def test_k_hat_is_the_expected_stiffness_until_the_window_is_over_and_skips_the_bounce():
    step = OnTouch(window=0.02).build(expected=1e6, servo_period=0.002, min_force=2.0)
    depth = 1e-6 * np.arange(10)
    early = _touch(step, depth[:5], 2.0 + 1e5 * depth[:5])
    np.testing.assert_allclose(step.stiffness(early), 1e6)
    forces = 2.0 + 1e5 * depth
    forces[3:6] = 0.1  # off the face: not a sample of the spring
    held = _touch(step, depth[:-1], forces[1:])
    held = held | step.update(held, depth[-1], forces[-1], True)
    np.testing.assert_allclose(step.stiffness(held), 1e5, rtol=0.01)


def test_line_slope_needs_three_spread_samples():
    assert np.isnan(line_slope([2, 0.0, 4.0, 0.0, 0.0]))
    np.testing.assert_allclose(line_slope([3, 3.0, 6.0, 5.0, 10.0]), 2.0)  # f = 2x at x = 0, 1, 2


def test_damping_time_gives_the_ratio_within_the_servo_period_and_the_fixed_time():
    """tau_n = sqrt(Lambda_n / k) / (2 zeta): zeta = 1 for 12 kg on 3e5 N/m is 3.16 ms."""
    np.testing.assert_allclose(damping_time_for(3e5, 12.0, 1.0, 0.002, 0.005), np.sqrt(12 / 3e5) / 2)
    law = StiffnessDamping(damping_time=0.005, zeta=1.0, servo_period=0.002)
    np.testing.assert_allclose([law.time(1e7, 12.0), law.time(5e3, 12.0)], [0.002, 0.005])


def test_touch_speed_limits_the_force_grown_in_one_reaction_time():
    """v = rise f_d / (k_e dt): 0.5 * 10 N / (1e6 N/m * 2 ms) = 2.5 mm/s, which grows the
    force by 5 N over the 2 ms before the loop reacts."""
    v = touch_speed_limit(10.0, 1e6, 0.002, 0.5)
    np.testing.assert_allclose([v, 1e6 * v * 0.002], [2.5e-3, 5.0])


def test_the_slowed_approach_reaches_the_zone_at_the_touch_speed():
    """The approach cruises at approach_speed, is at the touch speed from zone above the
    face on, and reaches the face at the nominal contact time."""
    scenario = load_scenario("contact")
    config = dataclasses.replace(scenario.contact, impact=SlowTouch(zone=0.004))
    plan = ContactPlan(config, set_point_pose(scenario, 0))
    v_t = touch_speed_limit(config.force, config.expected_stiffness, 0.002, 0.5)
    p, v, _ = plan.approach(np.array([0.5, plan.nominal_contact_time]))
    gone = (plan.p0 - p) @ plan.n
    np.testing.assert_allclose(-v @ plan.n, [config.approach_speed, v_t], rtol=1e-9)
    np.testing.assert_allclose(gone[1], plan.gap, rtol=1e-9)
    t_zone = plan.nominal_contact_time - 0.004 / v_t
    np.testing.assert_allclose(-plan.approach([t_zone])[1] @ plan.n, [v_t], rtol=1e-6)


def test_the_integral_update_is_dt_gain_error_clipped_held_off_the_face():
    step = ForceIntegralStep(ratio=0.01, servo_period=0.002, limit=10.0, min_force=2.0)
    gain = integral_gain(0.01, 3e5, 12.0)  # 0.01 sqrt(3e5 / 12) = 1.58 1/s
    held = step.update(step.initial, 10.0, 8.0, 3e5, 12.0, True)
    np.testing.assert_allclose(step.value(held), 0.002 * gain * 2.0)
    np.testing.assert_allclose(step.value(step.update(held, 10.0, 0.5, 3e5, 12.0, True)), step.value(held))
    np.testing.assert_allclose(step.value(step.update({"force_integral": np.array([9.99])}, 1e4, 5.0, 1e9, 1.0, True)),
                               10.0)
    np.testing.assert_allclose(step.value(step.update(held, 10.0, 8.0, 3e5, 12.0, False)), 0.0)


@pytest.mark.parametrize("tick", ["stages", "fused"])
def test_the_force_task_holds_its_blocks_groups_in_either_form(tick):
    """With k̂ on touch and the force integral, the force block has their groups, in the
    Diagram's block and in the fused tick's step alike."""
    from rmfc.diagrams.rmfc_controller import MakeFusedRmfcController, MakeRmfcController
    scenario = load_scenario("contact").with_(**{"contact.stiffness_estimate": "!OnTouch {}",
                                                 "contact.integral": "!ForceIntegral {}"})
    make = MakeRmfcController if tick == "stages" else MakeFusedRmfcController
    controller = make(scenario)
    name = "force_task" if tick == "stages" else "fused_tick"
    system = controller.GetSubsystemByName(name)
    step = system.step if tick == "stages" else system.tick.force_task
    assert set(step.initial) == {"k_sums", "k_origin", "force_integral"}
    assert MakeStageArgs(scenario).controller.servo_period == step.period
