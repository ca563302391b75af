"""The baseline controllers: operational space, Jacobian-transpose PD, joint references."""

import numpy as np
import pytest
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.analysis import Simulator
from pydrake.systems.framework import DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from rmfc.app.simulate import control_point_errors
from rmfc.diagrams import MakeArmStation, MakeOscController, MakeTrajectorySource
from rmfc.diagrams.controller_ports import TRAJECTORY_INPUTS
from rmfc.diagrams.trajectory import InitialPositions, MakePaulPath
from rmfc.scenario import Scenario, set_point_poses
from rmfc.spatial import rotation_vector
from rmfc.systems.baselines.hybrid_operational_space_controller import HybridOperationalSpaceController
from rmfc.systems.baselines.jacobian_transpose_pd import JacobianTransposePD
from rmfc.systems.baselines.joint_reference_ik import JointReferenceIK
from rmfc.systems.baselines.operational_space_controller import (
    OperationalSpaceController,
    task_space_inertia,
)

from helpers import random_q, spatial_chain

WN = 10.0


class _Dynamics:
    """The plant's own terms at a state, computed independently of the controllers."""

    def __init__(self, plant, frame, x):
        self.plant = plant
        self.context = plant.CreateDefaultContext()
        plant.SetPositionsAndVelocities(self.context, x)
        W = plant.world_frame()
        self.v = plant.GetVelocities(self.context)
        self.M = plant.CalcMassMatrix(self.context)
        self.Cv = plant.CalcBiasTerm(self.context)
        self.tau_g = plant.CalcGravityGeneralizedForces(self.context)
        self.J = plant.CalcJacobianSpatialVelocity(
            self.context, JacobianWrtVariable.kV, frame, np.zeros(3), W, W
        )
        self.Jdot_v = plant.CalcBiasSpatialAcceleration(
            self.context, JacobianWrtVariable.kV, frame, np.zeros(3), W, W
        ).get_coeffs()
        self.X_WC = frame.CalcPoseInWorld(self.context)
        self.R = np.kron(np.eye(2), self.X_WC.rotation().matrix())

    def vdot(self, u):
        """M vdot + C v = tau_g + B u."""
        B = self.plant.MakeActuationMatrix()
        return np.linalg.solve(self.M, B @ u + self.tau_g - self.Cv)

    def task_acceleration(self, u):
        return self.J @ self.vdot(u) + self.Jdot_v


def _actuation(dut, x, X_WC_d, V_WC_d, A_WC_d=None):
    context = dut.CreateDefaultContext()
    dut.GetInputPort("estimated_state").FixValue(context, x)
    dut.GetInputPort("X_WC_desired").FixValue(context, X_WC_d)
    dut.GetInputPort("V_WC_desired").FixValue(context, V_WC_d)
    if A_WC_d is not None:
        dut.GetInputPort("A_WC_desired").FixValue(context, A_WC_d)
    return dut.GetOutputPort("actuation").Eval(context)


def _random_state(plant, rng, q=None):
    q = random_q(plant, rng) if q is None else q
    return np.concatenate([q, rng.normal(size=plant.num_velocities())])


def test_osc_produces_the_commanded_task_acceleration(arm, rng):
    dut = OperationalSpaceController(arm.plant, arm.control_point, WN)
    for _ in range(5):
        x = _random_state(arm.plant, rng)
        plant = _Dynamics(arm.plant, arm.control_point, x)
        a_d = rng.normal(size=6)
        u = _actuation(dut, x, plant.X_WC, plant.J @ plant.v, a_d)
        np.testing.assert_allclose(plant.task_acceleration(u), a_d, atol=1e-9)


def test_osc_at_rest_at_the_desired_pose_holds_gravity_exactly(arm, rng):
    dut = OperationalSpaceController(arm.plant, arm.control_point, WN)
    x = np.concatenate([random_q(arm.plant, rng), np.zeros(6)])
    plant = _Dynamics(arm.plant, arm.control_point, x)
    u = _actuation(dut, x, plant.X_WC, np.zeros(6), np.zeros(6))
    np.testing.assert_allclose(u, -plant.tau_g, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(plant.vdot(u), 0, atol=1e-10)


def test_osc_null_space_posture_does_not_change_the_task_acceleration(rng):
    chain, tip = spatial_chain(9)
    x = _random_state(chain, rng, q=rng.uniform(-1.0, 1.0, 9))
    plant = _Dynamics(chain, tip, x)
    posture = rng.uniform(-1.0, 1.0, 9)
    a_d = rng.normal(size=6)
    vdots = []
    for gain in (0.0, 5.0):
        dut = OperationalSpaceController(chain, tip, WN, posture_q=posture, posture_gain=gain)
        u = _actuation(dut, x, plant.X_WC, plant.J @ plant.v, a_d)
        np.testing.assert_allclose(plant.task_acceleration(u), a_d, atol=1e-9)
        vdots.append(plant.vdot(u))
    # The posture loop does move the joints, in the 3 redundant directions only.
    assert np.linalg.norm(vdots[1] - vdots[0]) > 1.0


N_W = np.array([0.0, 0.6, 0.8])  # a face's outward normal, in W
B_N, TAU_D = 200.0, 0.005  # N s/m, s


def _hybrid(arm):
    return HybridOperationalSpaceController(arm.plant, arm.control_point, WN, arm.sensor_frame, N_W, B_N, TAU_D,
                                            servo_period=2e-3, offset=0.0)


def _hybrid_context(dut, arm, plant, x, command, f_o_W=np.zeros(3)):
    """dut's context at x, tracking C's pose and twist there; F_o's force f_o_W given in W."""
    context = dut.CreateDefaultContext()
    R_SW = arm.sensor_frame.CalcPoseInWorld(plant.context).rotation().inverse()
    for name, value in (("estimated_state", x), ("X_WC_desired", plant.X_WC), ("V_WC_desired", plant.J @ plant.v),
                        ("A_WC_desired", np.zeros(6)), ("force_command", command),
                        ("F_S_observed", np.concatenate([np.zeros(3), R_SW @ f_o_W]))):
        dut.GetInputPort(name).FixValue(context, value)
    return context


def test_hybrid_osc_without_a_force_command_is_the_osc(arm, rng):
    x = _random_state(arm.plant, rng)
    plant = _Dynamics(arm.plant, arm.control_point, x)
    dut = _hybrid(arm)
    u = dut.GetOutputPort("actuation").Eval(_hybrid_context(dut, arm, plant, x, [0.0, 10.0]))
    osc = OperationalSpaceController(arm.plant, arm.control_point, WN)
    np.testing.assert_array_equal(u, _actuation(osc, x, plant.X_WC, plant.J @ plant.v, np.zeros(6)))


def test_hybrid_osc_hands_the_normal_to_the_force_and_its_damping(arm, rng):
    """J vdot + Jdot v = a*' + Lambda^-1 [0; -(f_d + b v_n + z) n], a*' the task
    acceleration (0 here: on the path) with its normal part -v_n / tau_d."""
    dut = _hybrid(arm)
    for _ in range(3):
        x = _random_state(arm.plant, rng)
        plant = _Dynamics(arm.plant, arm.control_point, x)
        context = _hybrid_context(dut, arm, plant, x, [1.0, 10.0])
        context.SetDiscreteState([2.5])  # z, the force loop's integral
        u = dut.GetOutputPort("actuation").Eval(context)
        v_n = N_W @ (plant.J @ plant.v)[3:]
        Lambda_inv = plant.J @ np.linalg.solve(plant.M, plant.J.T)
        expected = np.concatenate([np.zeros(3), -v_n / TAU_D * N_W])
        expected += Lambda_inv @ np.concatenate([np.zeros(3), -(10.0 + B_N * v_n + 2.5) * N_W])
        np.testing.assert_allclose(plant.task_acceleration(u), expected, atol=1e-8)


def test_hybrid_osc_integrates_the_force_error_and_resets_without_a_command(arm, rng):
    x = _random_state(arm.plant, rng)
    plant = _Dynamics(arm.plant, arm.control_point, x)
    dut = _hybrid(arm)
    # The face pushes the probe with 7 N along n: the arm pushes the sensor with -7 n.
    context = _hybrid_context(dut, arm, plant, x, [1.0, 10.0], f_o_W=-7.0 * N_W)
    context.SetDiscreteState([0.5])
    np.testing.assert_allclose(dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector().get_value(), [3.5],
                               rtol=1e-12)
    dut.GetInputPort("force_command").FixValue(context, [0.0, 10.0])
    np.testing.assert_array_equal(dut.EvalUniquePeriodicDiscreteUpdate(context).get_vector().get_value(), [0.0])


@pytest.fixture(scope="module")
def jt_pd(arm):
    """JacobianTransposePD with Lambda0 taken at ``q_ref``, and that configuration."""
    q_ref = np.array([0.3, -0.5, 0.8, 0.4, 0.9, -0.2])  # within the joint limits
    context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(context, q_ref)
    Lambda0 = task_space_inertia(arm.plant, context, arm.control_point, arm.control_point)
    return JacobianTransposePD(arm.plant, arm.control_point, WN, Lambda0), Lambda0, q_ref


def test_jt_pd_at_rest_at_the_desired_pose_holds_gravity(arm, jt_pd, rng):
    dut, _, _ = jt_pd
    x = np.concatenate([random_q(arm.plant, rng), np.zeros(6)])
    plant = _Dynamics(arm.plant, arm.control_point, x)
    u = _actuation(dut, x, plant.X_WC, np.zeros(6))
    np.testing.assert_allclose(u, -plant.tau_g, rtol=1e-12, atol=1e-12)


def test_jt_pd_pose_error_pulls_with_the_spring_J_transpose_K_e(arm, jt_pd, rng):
    dut, Lambda0, _ = jt_pd
    x = np.concatenate([random_q(arm.plant, rng), np.zeros(6)])
    plant = _Dynamics(arm.plant, arm.control_point, x)
    offset = RigidTransform(RollPitchYaw(0.02, -0.01, 0.03), [0.004, -0.002, 0.003])
    X_WC_d = RigidTransform(
        offset.rotation() @ plant.X_WC.rotation(), plant.X_WC.translation() + offset.translation()
    )
    u = _actuation(dut, x, X_WC_d, np.zeros(6))
    e = np.concatenate([rotation_vector(offset.rotation()), offset.translation()])
    K_W = WN**2 * plant.R @ Lambda0 @ plant.R.T
    np.testing.assert_allclose(u + plant.tau_g, plant.J.T @ K_W @ e, rtol=1e-9, atol=1e-9)
    # Moving C toward the target, the spring does positive work e^T K e.
    v_toward = np.linalg.solve(plant.J, e)
    np.testing.assert_allclose((u + plant.tau_g) @ v_toward, e @ K_W @ e, rtol=1e-9)
    assert e @ K_W @ e > 0


def test_jt_pd_damping_is_critical_in_joint_space_where_lambda0_was_taken(arm, jt_pd, rng):
    # For n = 6, J^T Lambda J = M: there D = 2 wn Lambda0 is the joint damping 2 wn M.
    dut, _, q_ref = jt_pd
    x = _random_state(arm.plant, rng, q=q_ref)
    plant = _Dynamics(arm.plant, arm.control_point, x)
    u = _actuation(dut, x, plant.X_WC, np.zeros(6))
    np.testing.assert_allclose(u + plant.tau_g, -2 * WN * plant.M @ plant.v, rtol=1e-8, atol=1e-8)


@pytest.fixture(scope="module")
def references(arm):
    q0 = InitialPositions(Scenario(), arm)
    return JointReferenceIK(arm.plant, arm.control_point, q0, 2e-3), q0


def _sample(dut, X_WC, V_WC, A_WC, q_previous):
    """One sample of the references for a desired motion, from q_previous."""
    context = dut.CreateDefaultContext()
    context.SetDiscreteState(0, np.concatenate([q_previous, np.zeros(len(q_previous))]))  # [q_d; v_d]
    dut.GetInputPort("X_WC_desired").FixValue(context, X_WC)
    dut.GetInputPort("V_WC_desired").FixValue(context, V_WC)
    dut.GetInputPort("A_WC_desired").FixValue(context, A_WC)
    context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    return dut.GetOutputPort("desired_state").Eval(context), dut.GetOutputPort("desired_acceleration").Eval(context)


def test_joint_references_give_the_desired_pose_twist_and_acceleration(arm, references):
    dut, q0 = references
    path, q = MakePaulPath(Scenario()), q0
    for t in np.linspace(0.0, path.duration, 69):  # |A_WC| reaches 5.9 rad/s^2
        X_WC, V_WC, A_WC = path.evaluate(t)
        x_d, vdot_d = _sample(dut, X_WC, V_WC, A_WC, q)
        q = x_d[:6]
        plant = _Dynamics(arm.plant, arm.control_point, x_d)
        np.testing.assert_allclose(plant.X_WC.translation(), X_WC.translation(), atol=1e-9)
        R_error = X_WC.rotation().inverse() @ plant.X_WC.rotation()
        np.testing.assert_allclose(rotation_vector(R_error), 0, atol=1e-9)
        np.testing.assert_allclose(plant.J @ plant.v, V_WC, atol=1e-9)
        np.testing.assert_allclose(plant.J @ vdot_d + plant.Jdot_v, A_WC, atol=1e-9)


def test_joint_references_start_at_rest_at_q0(references):
    dut, q0 = references
    context = dut.CreateDefaultContext()
    np.testing.assert_allclose(dut.GetOutputPort("desired_state").Eval(context), np.concatenate([q0, np.zeros(6)]), atol=0)
    np.testing.assert_allclose(dut.GetOutputPort("desired_acceleration").Eval(context), 0, atol=0)


def test_joint_references_refuse_an_unreachable_pose_naming_the_time(references):
    dut, q0 = references
    start = set_point_poses(Scenario())[0]
    far = RigidTransform(start.rotation(), start.translation() + [3.0, 0.0, 0.0])
    with pytest.raises(RuntimeError, match=r"at t = 0\.0000 s"):
        _sample(dut, far, np.zeros(6), np.zeros(6), q0)


def test_osc_tracks_the_paper_path_with_3kg_to_under_a_millimetre():
    scenario = Scenario().with_(**{"payload.mass": 3.0, "controller.kind": "osc"})
    builder = DiagramBuilder()
    station = builder.AddNamedSystem("station", MakeArmStation(scenario))
    trajectory = builder.AddSystem(MakeTrajectorySource(scenario))
    dut = builder.AddSystem(MakeOscController(scenario))
    for name in ("estimated_state", "wrist_wrench", *TRAJECTORY_INPUTS):  # OSC reads no reports
        source = trajectory if name in TRAJECTORY_INPUTS else station
        builder.Connect(source.GetOutputPort(name), dut.GetInputPort(name))
    builder.Connect(dut.GetOutputPort("actuation"), station.GetInputPort("actuation"))
    LogVectorOutput(station.GetOutputPort("state"), builder, 1e-3).set_name("state_log")
    diagram = builder.Build()
    simulator = Simulator(diagram)
    simulator.AdvanceTo(MakePaulPath(scenario).duration + 0.2)
    p_error, _ = control_point_errors(scenario, diagram, simulator.get_context())
    norm = np.linalg.norm(p_error, axis=0)
    assert norm.max() < 1e-3, norm.max()
    assert norm[-1] < 1e-5, norm[-1]  # 0.2 s after the end, at rest
