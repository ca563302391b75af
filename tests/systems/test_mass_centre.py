"""Stage 1 (mass-centre error) and stage 2 (servo)."""

import numpy as np
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix

from rmfc.diagrams import MakePaulPath
from rmfc.load import LoadModel
from rmfc.scenario import Scenario
from rmfc.spatial import rotation_vector, small_angle_vector, transfer_motion
from rmfc.systems.stages.mass_centre_error import MassCentreError
from rmfc.systems.stages.mass_centre_servo import MassCentreServo, paper_zeta

from helpers import random_q

X_EM = RigidTransform(RollPitchYaw(0.1, -0.2, 0.3), [0.01, -0.02, 0.12])
X_EC = RigidTransform([0.0254, 0.0254, 0.1616])


def _error_dut(arm, q, v, X_WC_d, V_WC_d=np.zeros(6)):
    dut = MassCentreError(arm.plant, arm.sensor_frame, X_EM, X_EC)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, v]))
    dut.GetInputPort("X_WC_desired").FixValue(context, X_WC_d)
    dut.GetInputPort("V_WC_desired").FixValue(context, V_WC_d)
    dut.GetInputPort("A_WC_desired").FixValue(context, np.zeros(6))
    return dut, context


def _actual_X_WC(arm, q):
    context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(context, q)
    return arm.sensor_frame.CalcPoseInWorld(context) @ X_EC, context


def test_error_is_zero_at_the_desired_pose_and_velocity(arm, rng):
    for _ in range(5):
        q, v = random_q(arm.plant, rng), rng.normal(size=6)
        X_WC, plant_context = _actual_X_WC(arm, q)
        arm.plant.SetVelocities(plant_context, v)
        V_WS = arm.sensor_frame.CalcSpatialVelocityInWorld(plant_context)
        V_WC = V_WS.Shift(X_WC.translation() - arm.sensor_frame.CalcPoseInWorld(plant_context).translation())
        dut, context = _error_dut(arm, q, v, X_WC, V_WC.get_coeffs())
        np.testing.assert_allclose(dut.GetOutputPort("X_me").Eval(context), 0, atol=1e-12)
        np.testing.assert_allclose(dut.GetOutputPort("Xdot_me").Eval(context), 0, atol=1e-12)


def test_error_agrees_with_the_small_angle_form_to_first_order(arm, rng):
    q = random_q(arm.plant, rng)
    X_WC, _ = _actual_X_WC(arm, q)
    X_WE_a = X_WC @ X_EC.inverse()
    for eps in (1e-3, 1e-4):
        # Displace the desired end frame by a small motion (delta, d) in its own frame.
        delta, d = eps * rng.normal(size=3), eps * rng.normal(size=3)
        dT = RigidTransform(RotationMatrix(RollPitchYaw(*delta)), d)
        X_WE_d = X_WE_a @ dT.inverse()  # so that inv(X_WE_d) X_WE_a = dT
        dut, context = _error_dut(arm, q, np.zeros(6), X_WE_d @ X_EC)
        seed = np.concatenate([small_angle_vector(dT.rotation()), dT.translation()])
        exact = np.concatenate([rotation_vector(dT.rotation()), dT.translation()])
        # The exact log map and the paper's eq. 2-3 differ at second order only.
        np.testing.assert_allclose(exact, seed, atol=3 * eps**2)
        np.testing.assert_allclose(
            dut.GetOutputPort("X_me").Eval(context), transfer_motion(seed, X_EM), atol=3 * eps**2
        )


def test_transfer_of_a_known_offset():
    # Rotate E by a small angle about z; M sits 0.1 m along E's x: M moves 0.1 * angle
    # along y (expressed in M = E's axes here).
    X_EM_x = RigidTransform([0.1, 0.0, 0.0])
    angle = 1e-3
    moved = transfer_motion(np.array([0, 0, angle, 0, 0, 0]), X_EM_x)
    np.testing.assert_allclose(moved, [0, 0, angle, 0, 0.1 * angle, 0], atol=1e-15)
    # A translation of E is the same translation of M, expressed in M's axes.
    R = RotationMatrix.MakeZRotation(np.pi / 2)
    moved = transfer_motion(np.array([0, 0, 0, 1.0, 0, 0]), RigidTransform(R, [0.1, 0, 0]))
    np.testing.assert_allclose(moved, [0, 0, 0, 0, -1.0, 0], atol=1e-15)


def test_error_transfers_a_pure_offset_of_the_desired_pose(arm, rng):
    q = random_q(arm.plant, rng)
    X_WC, _ = _actual_X_WC(arm, q)
    shift_W = np.array([0.002, -0.001, 0.003])
    X_WC_d = RigidTransform(X_WC.rotation(), X_WC.translation() - shift_W)
    dut, context = _error_dut(arm, q, np.zeros(6), X_WC_d)
    R_WM = (X_WC @ X_EC.inverse() @ X_EM).rotation()
    expected = np.concatenate([np.zeros(3), R_WM.inverse() @ shift_W])
    np.testing.assert_allclose(dut.GetOutputPort("X_me").Eval(context), expected, atol=1e-12)


def test_servo_with_zero_error_commands_M_times_the_feedforward():
    load = LoadModel(3.0, X_EM, np.array([0.01, 0.02, 0.03]))
    dut = MassCentreServo(load, wn=20.0, zeta=paper_zeta(20.77, 0.0, 3.0))
    context = dut.CreateDefaultContext()
    Xddot_md = np.array([0.1, -0.2, 0.3, 1.0, -2.0, 0.5])
    dut.GetInputPort("X_me").FixValue(context, np.zeros(6))
    dut.GetInputPort("Xdot_me").FixValue(context, np.zeros(6))
    dut.GetInputPort("Xddot_md").FixValue(context, Xddot_md)
    F_S = dut.GetOutputPort("F_S_desired").Eval(context)
    F_M = np.diag([0.01, 0.02, 0.03, 3.0, 3.0, 3.0]) @ Xddot_md
    R_SM, p_SM = X_EM.rotation(), X_EM.translation()
    f_S = R_SM @ F_M[3:]
    np.testing.assert_allclose(F_S[3:], f_S, rtol=1e-14)
    np.testing.assert_allclose(F_S[:3], R_SM @ F_M[:3] + np.cross(p_SM, f_S), rtol=1e-14)


def test_servo_gains_are_wn_squared_and_two_zeta_wn():
    load = LoadModel(2.0, RigidTransform(), np.ones(3))
    zeta = paper_zeta(20.77, 1.0, 2.0)
    np.testing.assert_allclose(zeta, (20.77 + 1.0 + 2.0) / 2.0, rtol=1e-15)
    dut = MassCentreServo(load, wn=10.0, zeta=zeta)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("X_me").FixValue(context, [0, 0, 0, 1e-3, 0, 0])
    dut.GetInputPort("Xdot_me").FixValue(context, [0, 0, 0, 0, 1e-3, 0])
    dut.GetInputPort("Xddot_md").FixValue(context, np.zeros(6))
    F = dut.GetOutputPort("F_S_desired").Eval(context)
    np.testing.assert_allclose(F[3:], 2.0 * np.array([-100 * 1e-3, -2 * zeta * 10 * 1e-3, 0]), rtol=1e-14)


def test_feedforward_acceleration_agrees_with_a_finite_difference_of_the_path(arm):
    """Xddot_md from the path's analytic acceleration vs (Xdot_md(t + dt) - Xdot_md(t)) / dt."""
    path = MakePaulPath(Scenario())
    q = 0.5 * (arm.plant.GetPositionLowerLimits() + arm.plant.GetPositionUpperLimits())
    dut = MassCentreError(arm.plant, arm.sensor_frame, X_EM, X_EC)
    context = dut.CreateDefaultContext()
    dut.GetInputPort("estimated_state").FixValue(context, np.concatenate([q, np.zeros(6)]))
    X_CM = X_EC.inverse() @ X_EM

    def desired(t):
        """Xdot_md (from Xdot_me at rest: Xdot_ma = 0) in W, and Xddot_md, at time t."""
        X_WC, V_WC, A_WC = path.evaluate(t)
        for name, value in (("X_WC_desired", X_WC), ("V_WC_desired", V_WC), ("A_WC_desired", A_WC)):
            dut.GetInputPort(name).FixValue(context, value)
        R_WM = (X_WC @ X_CM).rotation().matrix()
        Xdot_md = -dut.GetOutputPort("Xdot_me").Eval(context)
        V_W = np.concatenate([R_WM @ Xdot_md[:3], R_WM @ Xdot_md[3:]])
        return V_W, dut.GetOutputPort("Xddot_md").Eval(context), R_WM

    dt = 1e-6
    for t in (0.1, 0.3, 1.2, 1.5, 2.3):  # transitions and segments
        V0, Xddot_md, R_WM = desired(t)
        V1 = desired(t + dt)[0]
        fd = (V1 - V0) / dt  # differenced in W, then expressed in M
        expected = np.concatenate([R_WM.T @ fd[:3], R_WM.T @ fd[3:]])
        np.testing.assert_allclose(Xddot_md, expected, atol=1e-5 * max(1.0, np.abs(expected).max()))
