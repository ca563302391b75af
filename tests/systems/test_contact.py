"""The force task's blocks alone: the hybrid block's wrenches and the guarded source."""

import numpy as np
import pytest
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.contact_task import PHASES
from rmfc.diagrams.blocks import MakeStageArgs, StageArgs
from rmfc.diagrams.trajectory import MakeTrajectorySource
from rmfc.scenario import load_scenario
from rmfc.systems.contact.contact_task_source import ContactFound
from rmfc.systems.contact.hybrid_force_task import HybridForceTask

N_W = np.array([0.0, 0.0, 1.0])
F_AW = np.array([0.5, -0.4, 0.3, -20.0, 10.0, 30.0])  # the estimator's F_aw, which F_S_damped adds to


@pytest.fixture(scope="module")
def args() -> StageArgs:
    return MakeStageArgs(load_scenario("contact"))


@pytest.fixture(scope="module")
def dut(args):
    return HybridForceTask(args.plant, args.sensor_frame, args.control_point, N_W, 200.0, 0.005)


def _eval(dut, x, command, F=None, V_d=None):
    context = dut.CreateDefaultContext()
    F = np.arange(1.0, 7.0) if F is None else F
    dut.GetInputPort("F_S_motion").FixValue(context, F)
    dut.GetInputPort("estimated_state").FixValue(context, x)
    dut.GetInputPort("force_command").FixValue(context, command)
    dut.GetInputPort("V_WC_desired").FixValue(context, np.zeros(6) if V_d is None else V_d)
    dut.GetInputPort("F_S_applied").FixValue(context, F_AW)
    return dut.GetOutputPort("F_S_desired").Eval(context), dut.GetOutputPort("F_S_damped").Eval(context) - F_AW


def _state(args, v=None):
    n = args.plant.num_velocities()
    return np.concatenate([args.q0, np.zeros(n) if v is None else v])


def _kinematics(args, x):
    plant = args.plant
    context = plant.CreateDefaultContext()
    plant.SetPositionsAndVelocities(context, x)
    R_WS = args.sensor_frame.CalcPoseInWorld(context).rotation().matrix()
    J = plant.CalcJacobianTranslationalVelocity(
        context, JacobianWrtVariable.kV, args.control_point, np.zeros(3), plant.world_frame(), plant.world_frame())
    return R_WS, J, plant.CalcMassMatrix(context)


def test_without_a_force_command_the_servo_wrench_passes_unchanged(dut, args):
    F = np.array([0.3, -0.2, 0.1, 4.0, -5.0, 6.0])
    desired, damping = _eval(dut, _state(args, np.full(args.plant.num_velocities(), 0.1)), [0.0, 10.0], F)
    np.testing.assert_array_equal(desired, F)
    np.testing.assert_array_equal(damping, np.zeros(6))  # F_S_damped is F_aw exactly


def test_pressing_at_rest_replaces_the_normal_force_at_C_by_the_commanded_reaction(dut, args):
    x = _state(args)
    F = np.array([0.3, -0.2, 0.1, 4.0, -5.0, 6.0])
    desired, damping = _eval(dut, x, [1.0, 10.0], F)
    R_WS = _kinematics(args, x)[0]
    n_S = R_WS.T @ N_W
    p_SC = args.control_point.GetFixedPoseInBodyFrame().translation()
    f, f_new = F[3:], desired[3:]
    np.testing.assert_allclose(n_S @ f_new, -10.0, atol=1e-12)  # the arm pushes the hand into the face
    tangent = np.eye(3) - np.outer(n_S, n_S)
    np.testing.assert_allclose(tangent @ f_new, tangent @ f, atol=1e-12)
    # the moment about C is the servo's
    np.testing.assert_allclose(desired[:3] - np.cross(p_SC, f_new), F[:3] - np.cross(p_SC, f), atol=1e-12)
    np.testing.assert_allclose(damping, np.zeros(6), atol=1e-12)


def test_pressing_damps_the_normal_velocity_and_the_velocity_error_by_the_apparent_mass(dut, args):
    n = args.plant.num_velocities()
    x = _state(args, np.linspace(-0.05, 0.05, n))
    R_WS, J, M = _kinematics(args, x)
    v_C = J @ x[n:]
    V_d = np.concatenate([np.zeros(3), [0.02, -0.01, 0.3]])  # the normal part is ignored
    desired, damping = _eval(dut, x, [1.0, 0.0], np.zeros(6), V_d)
    n_S = R_WS.T @ N_W
    np.testing.assert_allclose(desired[3:], -200.0 * (N_W @ v_C) * n_S, atol=1e-12)
    Lambda = np.linalg.inv(J @ np.linalg.solve(M, J.T))
    v_error = v_C - np.array([0.02, -0.01, 0.0])
    np.testing.assert_allclose(damping[3:], R_WS.T @ (-Lambda @ v_error / 0.005), rtol=1e-9)
    p_SC = args.control_point.GetFixedPoseInBodyFrame().translation()
    np.testing.assert_allclose(damping[:3], np.cross(p_SC, damping[3:]), atol=1e-12)


def test_the_task_source_finds_the_contact_only_once_armed_and_past_the_threshold():
    scenario = load_scenario("contact")
    source = MakeTrajectorySource(scenario)
    context = source.CreateDefaultContext()
    args = MakeStageArgs(scenario)
    x = _state(args)
    source.GetInputPort("estimated_state").FixValue(context, x)
    R_WS = _kinematics(args, x)[0]
    threshold = scenario.contact.threshold

    def press(newtons, t):  # the face pushing the probe with this much: the arm pushes back
        source.GetInputPort("F_S_observed").FixValue(context, np.concatenate([np.zeros(3), R_WS.T @ (-newtons * N_W)]))
        context.SetTime(t)
        source.CalcForcedUnrestrictedUpdate(context, context.get_mutable_state())
        return source.GetOutputPort("force_command").Eval(context), PHASES[int(source.GetOutputPort("phase").Eval(context)[0])]

    assert press(5 * threshold, 0.5 * scenario.contact.blend) == (pytest.approx([0.0, 0.0]), "approach")  # not armed
    assert press(0.9 * threshold, 1.0)[1] == "approach"
    command, phase = press(1.1 * threshold, 1.002)
    assert phase == "ramp_up"
    np.testing.assert_allclose(command, [1.0, threshold])
    t_c, p_c = ContactFound(source, context)
    assert t_c == pytest.approx(1.002)
    plant_context = args.plant.CreateDefaultContext()
    args.plant.SetPositions(plant_context, args.q0)
    np.testing.assert_allclose(p_c, args.control_point.CalcPoseInWorld(plant_context).translation())
