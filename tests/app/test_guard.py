"""What rmfc control stops itself at (ControlGuard): path error, joint speed, joint limits."""

import numpy as np
import pytest

from rmfc.app.guard import ControlGuard
from rmfc.diagrams.controller_ports import MakeControllerModel
from rmfc.diagrams.trajectory import MakePaulPath
from rmfc.scenario import load_scenario


@pytest.fixture(scope="module")
def paper():
    scenario = load_scenario("paper")
    model = MakeControllerModel(scenario)
    return scenario, model, ControlGuard(scenario, model.arm)


def test_the_arm_on_its_path_at_rest_passes(paper):
    _, model, dut = paper
    n = len(model.q0)
    assert dut.path_error(0.0, model.q0) == pytest.approx(0.0, abs=1e-9)
    assert dut.breach(0.0, model.q0, np.zeros(n)) is None


def test_the_path_error_is_the_control_points_distance_from_the_path_at_that_time(paper):
    scenario, model, dut = paper
    path = MakePaulPath(scenario)
    t = 1.5  # mid-way along the second segment: the start pose is off the path by
    expected = np.linalg.norm(path.sample(np.array([t])).p[0] - path.sample(np.array([0.0])).p[0])
    np.testing.assert_allclose(dut.path_error(t, model.q0), expected, rtol=1e-9)
    assert expected > 0.02
    breach = dut.breach(t, model.q0, np.zeros(len(model.q0)))
    assert breach == f"path_error at t = 1.500 s ({expected:.4g} > 0.02 m)"


def test_the_prismatic_joint_moved_21_mm_is_past_the_20_mm_path_bound(paper):
    _, model, dut = paper
    q = model.q0.copy()
    q[2] += 0.019  # the Stanford arm's prismatic joint moves C along its axis, 1:1
    assert dut.breach(0.0, q, np.zeros(len(q))) is None
    q[2] += 0.002
    assert dut.breach(0.0, q, np.zeros(len(q))).startswith("path_error at t = 0.000 s (0.021 > 0.02 m)")


def test_a_joint_faster_than_the_models_limit_or_the_guards_bound_stops_it(paper):
    _, model, dut = paper
    n = len(model.q0)
    v = np.zeros(n)
    v[0] = 1.99  # joint1's URDF limit is 2 rad/s, below the guard's 3
    assert dut.breach(0.0, model.q0, v) is None
    v[0] = -2.01
    assert dut.breach(0.0, model.q0, v) == "joint_velocity of joint1 at t = 0.000 s (2.01 > 2)"
    v[0], v[4] = 0.0, 3.01  # joint5's limit is 3 rad/s, the guard's too
    assert dut.breach(0.0, model.q0, v) == "joint_velocity of joint5 at t = 0.000 s (3.01 > 3)"


def test_a_joint_past_its_position_limit_stops_it():
    scenario = load_scenario("paper").with_(**{"guard.max_path_error": 10.0, "guard.joint_limit_margin": 0.1})
    model = MakeControllerModel(scenario)
    dut = ControlGuard(scenario, model.arm)
    upper = model.arm.plant.GetPositionUpperLimits()
    q = model.q0.copy()
    q[3] = upper[3] - 0.099  # within the 0.1 rad margin of joint4's limit
    breach = dut.breach(0.0, q, np.zeros(len(q)))
    assert breach == f"joint_limit of joint4 at t = 0.000 s (q = {q[3]:.4g}, limit {upper[3] - 0.1:.4g})"
