"""The force task's plan: the moves' profiles, the phases' times and the commanded force;
the friction feedforward along the slide."""

import dataclasses

import numpy as np
import pytest
from pydrake.math import RigidTransform, RotationMatrix

from rmfc.contact_config import Surface
from rmfc.contact_task import PHASES, ContactPlan, cruise, smoothstep, surface_pose
from rmfc.systems.contact.friction_feedforward import CoulombFeedforward, NoFeedforward, coulomb_feedforward

DOWN = RotationMatrix(np.array([[0.0, 1, 0], [1, 0, 0], [0, 0, -1]]))
X_WC0 = RigidTransform(DOWN, [0.70, 0.20, 0.03])
CONFIG = Surface(position=[0.75, 0.25, 0.0])


@pytest.mark.parametrize("length, speed, blend", [(0.1, 0.05, 0.2), (0.01, 0.05, 0.2), (0.1, 0.05, 0.0)])
def test_a_cruise_goes_its_length_at_its_speed_from_rest_to_rest(length, speed, blend):
    t = np.linspace(-0.1, 3.5, 36001)
    s, sd, sdd, T = cruise(t, length, speed, blend)
    np.testing.assert_allclose([s[0], s[-1], sd[0], sd[-1]], [0.0, length, 0.0, 0.0], atol=1e-12)
    assert sd.max() <= speed + 1e-12
    # s is the integral of sd, and sd of sdd (the trapezoidal rule on the fine grid: off
    # by at most a step's worth at a jump of the speed, as a blend of 0 has)
    dt = t[1] - t[0]
    np.testing.assert_allclose(np.concatenate([[0], np.cumsum(0.5 * (sd[1:] + sd[:-1]) * dt)]), s,
                               atol=1e-6 if blend else speed * dt)
    if blend > 0:
        np.testing.assert_allclose(np.concatenate([[0], np.cumsum(0.5 * (sdd[1:] + sdd[:-1]) * dt)]), sd, atol=1e-5)
    assert T == pytest.approx(length / min(speed, length / blend) + blend if blend else length / speed)


def test_smoothstep_runs_from_0_to_1_with_zero_rate_at_both_ends():
    h = np.array([-1.0, 0.0, 0.5, 1.0, 2.0])
    np.testing.assert_allclose(smoothstep(h), [0.0, 0.0, 0.5, 1.0, 1.0])
    eps = 1e-6
    np.testing.assert_allclose([smoothstep(eps) / eps, (1 - smoothstep(1 - eps)) / eps], [0.0, 0.0], atol=1e-5)


def test_the_tilt_turns_the_simulated_face_only():
    tilted = dataclasses.replace(CONFIG, tilt=0.1)
    n_true = surface_pose(tilted, true=True).rotation().matrix()[:, 2]
    np.testing.assert_allclose(surface_pose(tilted).rotation().matrix()[:, 2], [0, 0, 1])
    np.testing.assert_allclose(n_true, [0, -np.sin(0.1), np.cos(0.1)], atol=1e-15)


def test_the_nominal_plan_touches_the_face_where_the_controller_believes_it():
    plan = ContactPlan(CONFIG, X_WC0)
    assert plan.gap == pytest.approx(0.03 - CONFIG.probe_radius)
    t_c = plan.nominal_contact_time
    assert t_c == pytest.approx(plan.gap / CONFIG.approach_speed + CONFIG.blend / 2)
    p_contact = plan.approach([t_c])[0][0]
    np.testing.assert_allclose(p_contact, plan.nominal_contact_point, atol=1e-12)
    np.testing.assert_allclose(p_contact[2] - CONFIG.probe_radius, 0.0, atol=1e-12)


def test_each_phase_starts_after_the_last_and_commands_its_force():
    plan, t_c, p_c = ContactPlan(CONFIG, X_WC0), 1.0, np.array([0.70, 0.20, 0.01])
    starts = plan.phase_starts(t_c)
    assert list(starts) == list(PHASES)
    c = CONFIG
    expected = [0.0, t_c, t_c + c.ramp_time, t_c + c.ramp_time + c.dwell_time]
    np.testing.assert_allclose([starts[name] for name in PHASES[:4]], expected)
    t = np.array([0.5, t_c, starts["press"] + 0.1, starts["slide"] + 0.5, starts["ramp_down"] + c.ramp_time / 2,
                  starts["lift"] + 0.1, starts["done"] + 1])
    _, selection, force, phase = plan.at(t, t_c, p_c)
    assert [PHASES[i] for i in phase] == ["approach", "ramp_up", "press", "slide", "ramp_down", "lift", "done"]
    np.testing.assert_allclose(selection, [0, 1, 1, 1, 1, 0, 0])
    np.testing.assert_allclose(force, [0, c.threshold, c.force, c.force, c.force / 2, 0, 0])


def test_the_slide_and_the_lift_go_from_the_contact_point():
    plan, t_c, p_c = ContactPlan(CONFIG, X_WC0), 1.0, np.array([0.70, 0.20, 0.01])
    starts = plan.phase_starts(t_c)
    samples = plan.at([starts["hold"], starts["done"] + 1.0], t_c, p_c)[0]
    np.testing.assert_allclose(samples.p[0], p_c + [CONFIG.slide[0], CONFIG.slide[1], 0.0], atol=1e-12)
    np.testing.assert_allclose(samples.p[1], p_c + [CONFIG.slide[0], CONFIG.slide[1], CONFIG.lift], atol=1e-12)
    np.testing.assert_allclose(samples.R[1], DOWN.matrix())


def test_an_impedance_push_puts_the_target_into_the_face_and_commands_no_force():
    push = dataclasses.replace(CONFIG, push_depth=0.005)
    plan, t_c, p_c = ContactPlan(push, X_WC0), 1.0, np.array([0.70, 0.20, 0.01])
    starts = plan.phase_starts(t_c)
    t = np.array([starts["press"] + 0.1, starts["ramp_up"] + push.ramp_time / 2, starts["lift"] + 0.1])
    samples, selection, force, _ = plan.at(t, t_c, p_c)
    np.testing.assert_allclose(samples.p[:2, 2], p_c[2] - np.array([0.005, 0.0025]), atol=1e-15)
    assert samples.p[2, 2] > p_c[2]  # the push is out once the lift starts, and C rises
    np.testing.assert_array_equal(np.concatenate([selection, force]), np.zeros(6))
    # the depth's rates are its derivatives
    dt = 1e-6
    tt = starts["ramp_up"] + np.array([0.2, 0.2 + dt])
    p = plan.at(tt, t_c, p_c)[0]
    np.testing.assert_allclose((p.p[1, 2] - p.p[0, 2]) / dt, p.V[0, 5], rtol=1e-4)


@pytest.mark.parametrize("change, key", [
    ({"position": [0.75, 0.25, 0.025]}, "contact"),  # the probe's surface 5 mm into the face
    ({"position": [0.75, 0.25, 0.0195]}, "contact.blend"),  # 0.5 mm above: inside the speed-up
    ({"slide": [0.3, 0.0]}, "contact.slide"),
    ({"position": [0.95, 0.25, 0.0], "size": [0.2, 0.2, 0.05]}, "contact.position"),
])
def test_an_impossible_plan_names_its_key(change, key):
    assert ContactPlan(dataclasses.replace(CONFIG, **change), X_WC0).problem()[0] == key
    assert ContactPlan(CONFIG, X_WC0).problem() is None


def test_the_friction_feedforward_is_mu_f_d_along_the_desired_slide():
    """0.3 x 20 N = 6 N along a 5 cm/s slide, split 3:4 along a slide at (3, 4) cm/s; below
    the smoothing speed (5 mm/s) its share: 1 mm/s is 1/5 of it, 1.2 N; none at rest."""
    dut = CoulombFeedforward(friction=0.3, speed=0.005).build()
    np.testing.assert_allclose(dut.force(20.0, [0.05, 0.0, 0.0]), [6.0, 0.0, 0.0])
    np.testing.assert_allclose(dut.force(20.0, [0.03, 0.04, 0.0]), [3.6, 4.8, 0.0])
    np.testing.assert_allclose(dut.force(20.0, [0.0, -0.001, 0.0]), [0.0, -1.2, 0.0])
    np.testing.assert_array_equal(dut.force(20.0, np.zeros(3)), np.zeros(3))
    np.testing.assert_allclose(coulomb_feedforward(0.5, 10.0, [0.0, 0.0, 0.02], 0.01), [0.0, 0.0, 5.0])
    np.testing.assert_array_equal(NoFeedforward().build().force(20.0, [0.05, 0.0, 0.0]), np.zeros(3))


@pytest.mark.parametrize("tick", ["stages", "fused"])
def test_the_force_task_adds_the_friction_feedforward_at_C_along_the_face(tick):
    """The shipped task's force block, in the Diagram and in the fused tick: a slide at
    5 cm/s along W's x (with 1 cm/s into the face, which the feedforward leaves out) adds
    6 N along it to F_mw at C, in S, with its moment about S, p_SC x f; none at s = 0."""
    from rmfc.diagrams.rmfc_controller import MakeFusedRmfcController, MakeRmfcController
    from rmfc.scenario import load_scenario
    scenario = load_scenario("contact").with_(**{"contact.force": 20.0})
    make = MakeRmfcController if tick == "stages" else MakeFusedRmfcController
    system = make(scenario).GetSubsystemByName("force_task" if tick == "stages" else "fused_tick")
    dut = system.step if tick == "stages" else system.tick.force_task
    plant = dut._plant
    context = plant.CreateDefaultContext()
    x = np.zeros(plant.num_multibody_states())
    F = np.array([0.1, -0.2, 0.3, 1.0, 2.0, 3.0])
    V_d = np.array([0.0, 0.0, 0.0, 0.05, 0.0, -0.01])  # the face's normal is W's z
    none = dut.desired(context, F, x, [1.0, 20.0], None)
    added = dut.desired(context, F, x, [1.0, 20.0], None, V_d) - none
    R_WS = dut._S.CalcPoseInWorld(context).rotation().matrix()
    f_S = R_WS.T @ np.array([6.0, 0.0, 0.0])
    p_SC = np.asarray(scenario.controller.p_SC)
    np.testing.assert_allclose(added, np.concatenate([np.cross(p_SC, f_S), f_S]), atol=1e-12)
    np.testing.assert_array_equal(dut.desired(context, F, x, [0.0, 20.0], None, V_d), F)
