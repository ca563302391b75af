"""Payload identification: the wrench regressor, static and dynamic least squares, RLS."""

import numpy as np
import pytest
from pydrake.common.eigen_geometry import Quaternion
from pydrake.math import RigidTransform, RollPitchYaw, RotationMatrix
from pydrake.multibody.math import SpatialAcceleration, SpatialForce
from pydrake.multibody.tree import JacobianWrtVariable, SpatialInertia

from rmfc.identify import (
    MotionSample,
    central_inertia,
    identify_dynamic,
    identify_static,
    inertial_parameters,
    load_of,
    parameters_of_load,
    wrench_regressor,
)
from rmfc.load import LoadModel
from rmfc.spatial import gravity_holding_wrench
from rmfc.systems.extensions.online_payload_estimator import OnlinePayloadEstimator

from helpers import make_arm, random_q

G_W = np.array([0.0, 0.0, -9.81])
P_SM = np.array([0.03, -0.02, 0.11])  # an offset centre of mass, in S
BIAS = np.array([0.1, -0.2, 0.05, 1.0, -0.5, 2.0])  # [moment (N m); force (N)]
SIGMA = np.array([0.005] * 3 + [0.05] * 3)  # per-axis sensor noise (N m, N)


def _random_rotation(rng) -> RotationMatrix:
    q = rng.normal(size=4)  # a normalized Gaussian 4-vector is a uniform rotation
    return RotationMatrix(Quaternion(q / np.linalg.norm(q)))


def _box_load(mass, rng) -> SpatialInertia:
    """A solid box, rotated and offset from S: a full inertia matrix about S's origin."""
    M_Bcm = SpatialInertia.SolidBoxWithMass(mass, 0.12, 0.08, 0.05)
    I_Bcm_S = M_Bcm.CalcRotationalInertia().ReExpress(_random_rotation(rng))
    return SpatialInertia.MakeFromCentralInertia(mass, P_SM, I_Bcm_S)


def _newton_euler(M_SSo_S, w, alpha, a, g):
    """The wrench the arm applies to the body, from Euler's equations about the COM."""
    m, c = M_SSo_S.get_mass(), M_SSo_S.get_com()
    I_cm = M_SSo_S.Shift(c).CalcRotationalInertia().CopyToFullMatrix3()
    a_cm = a + np.cross(alpha, c) + np.cross(w, np.cross(w, c))
    # Net wrench on the body at its COM, minus gravity's share, is what the arm applies.
    F_cm = SpatialForce(I_cm @ alpha + np.cross(w, I_cm @ w), m * a_cm - m * g)
    return F_cm.Shift(-c).get_coeffs()  # moved from the COM to S's origin


def test_regressor_reproduces_newton_euler_of_a_rigid_body(rng):
    for _ in range(20):
        M = _box_load(rng.uniform(0.5, 8.0), rng)
        w, alpha, a, g = rng.normal(scale=[2.0, 5.0, 3.0, 9.81], size=(3, 4)).T
        F = wrench_regressor(w, alpha, a, g) @ inertial_parameters(M)
        np.testing.assert_allclose(F, _newton_euler(M, w, alpha, a, g), atol=1e-12)


def test_regressor_without_rotation_rate_is_spatial_inertia_times_acceleration(rng):
    M = _box_load(3.0, rng)
    alpha, a = rng.normal(size=(2, 3))
    F = wrench_regressor(np.zeros(3), alpha, a, np.zeros(3)) @ inertial_parameters(M)
    np.testing.assert_allclose(F, (M * SpatialAcceleration(alpha, a)).get_coeffs(), atol=1e-14)


def test_static_regressor_is_the_gravity_holding_wrench(rng):
    M = _box_load(3.0, rng)
    for _ in range(5):
        R_WS = _random_rotation(rng)
        g_S = R_WS.inverse() @ G_W
        F = wrench_regressor(np.zeros(3), np.zeros(3), np.zeros(3), g_S) @ inertial_parameters(M)
        np.testing.assert_allclose(F, gravity_holding_wrench(R_WS, P_SM, 3.0, G_W), atol=1e-14)
        # The arm pushes the load up: +m|g| along W's z.
        np.testing.assert_allclose((R_WS @ F[3:])[2], 3.0 * 9.81, rtol=1e-14)


def test_load_model_round_trips_through_the_parameters(rng):
    load = LoadModel.from_spatial_inertia(_box_load(3.0, rng))
    back = load_of(parameters_of_load(load))
    np.testing.assert_allclose(back.mass, 3.0, rtol=1e-14)
    np.testing.assert_allclose(back.X_SM.translation(), P_SM, atol=1e-14)
    np.testing.assert_allclose(back.I_M, load.I_M, rtol=1e-12)


def _static_data(mass, rng, poses=12):
    R = [_random_rotation(rng) for _ in range(poses)]
    F = [gravity_holding_wrench(r, P_SM, mass, G_W) + BIAS + SIGMA * rng.normal(size=6) for r in R]
    return R, F


def _z_scores(estimate, mass):
    """Estimation errors in units of the reported standard errors: [m, c (3), b (6)]."""
    return np.concatenate([
        [(estimate.mass - mass) / estimate.mass_se],
        (estimate.com - P_SM) / estimate.com_se,
        (estimate.bias - BIAS) / estimate.bias_se,
    ])


@pytest.mark.parametrize("mass", [1.0, 3.0, 8.0])
def test_static_identification_is_within_three_standard_errors(mass):
    rng = np.random.default_rng(int(mass))
    estimate = identify_static(*_static_data(mass, rng), gravity_W=G_W)
    assert np.all(np.abs(_z_scores(estimate, mass)) < 3.0)
    # Twelve diverse poses: a well-conditioned problem, residuals at the noise level.
    assert estimate.condition_number < 5.0
    np.testing.assert_allclose(estimate.residual_rms, [0.005, 0.05], rtol=0.35)
    # The moment rows see m c with lever |g|: the COM's error shrinks as 1/m.
    assert estimate.com_se.max() < 0.005 / (9.81 * mass)


def test_static_standard_errors_are_calibrated_over_many_seeds():
    # The problem is linear: one seed gives the same z for every mass, so the seeds differ.
    z = np.array([
        _z_scores(identify_static(*_static_data(mass, np.random.default_rng([i, seed]))), mass)
        for i, mass in enumerate((1.0, 3.0, 8.0))
        for seed in range(100)
    ])
    # Normal errors: 99.7 % within 3 SE (t with ~30 dof: 99.5 %), unit spread (t: 1.03).
    assert np.mean(np.abs(z) < 3.0, axis=0).min() > 0.95
    np.testing.assert_allclose(np.std(z, axis=0), 1.0, atol=0.15)


def test_rotations_about_gravity_only_are_refused():
    R = [RotationMatrix(RollPitchYaw(0.4, 0.2, yaw)) for yaw in np.linspace(0, 6, 12)]
    F = [gravity_holding_wrench(r, P_SM, 3.0, G_W) for r in R]
    with pytest.raises(ValueError, match=r"3 distinct gravity directions.*give 1.*mass cannot"):
        identify_static(R, F)


def test_two_gravity_directions_are_refused():
    R = [RotationMatrix(RollPitchYaw(0.5 * (i % 2), 0, yaw)) for i, yaw in enumerate(range(12))]
    F = [gravity_holding_wrench(r, P_SM, 3.0, G_W) for r in R]
    with pytest.raises(ValueError, match=r"give 2 .*centre of mass along the difference"):
        identify_static(R, F)


def test_nearly_parallel_gravity_directions_are_refused_by_the_condition_number():
    tilt = 0.002  # rad: three directions, but barely apart
    R = [
        RotationMatrix(RollPitchYaw(r, p, yaw))
        for r, p in [(0, 0), (tilt, 0), (0, tilt)]
        for yaw in range(4)
    ]
    F = [gravity_holding_wrench(r, P_SM, 3.0, G_W) for r in R]
    with pytest.raises(ValueError, match=r"condition number 3\.\d+e\+03 > 1e\+03.*\(m, b_fz\)"):
        identify_static(R, F, direction_tolerance=1e-4)


def _exciting_samples(M_SSo_S, rng, count=200, noise=True):
    phi = inertial_parameters(M_SSo_S)
    samples = []
    for _ in range(count):
        R_WS = _random_rotation(rng)
        w, alpha, a = rng.normal(scale=[2.0, 8.0, 3.0], size=(3, 3)).T
        F = wrench_regressor(w, alpha, a, R_WS.inverse() @ G_W) @ phi + BIAS
        samples.append(MotionSample(R_WS, w, alpha, a, F + noise * SIGMA * rng.normal(size=6)))
    return samples


def test_dynamic_identification_recovers_the_inertia_about_the_com(rng):
    M = _box_load(3.0, rng)
    estimate = identify_dynamic(_exciting_samples(M, rng))
    I_cm = M.Shift(P_SM).CalcRotationalInertia().CopyToFullMatrix3()
    assert np.all(np.abs(estimate.inertia_com - I_cm) < 3.0 * estimate.inertia_com_se)
    assert np.all(np.abs(estimate.phi - inertial_parameters(M)) < 3.0 * estimate.phi_se)
    assert np.all(np.abs(estimate.bias - BIAS) < 3.0 * estimate.bias_se)
    # Principal moments (about 1e-3..5e-3 kg m^2) to better than 3 %.
    moments = np.sort(np.linalg.eigvalsh(I_cm))
    np.testing.assert_allclose(np.sort(estimate.load.I_M), moments, rtol=0.03)
    np.testing.assert_allclose(estimate.inertia_com, central_inertia(estimate.phi), atol=0)


def test_dynamic_identification_names_the_inertia_a_single_axis_spin_cannot_see(rng):
    spin = [
        MotionSample(s.R_WS, [0, 0, s.w_S[2]], [0, 0, s.alpha_S[2]], s.a_S, s.F_S)
        for s in _exciting_samples(_box_load(3.0, rng), rng, count=50)
    ]
    with pytest.raises(ValueError, match=r"never excite Ixx, Ixy, Iyy$"):
        identify_dynamic(spin)


def _hold_still(plant, context, q):
    plant.SetPositions(context, q)
    plant.SetVelocities(context, np.zeros(plant.num_velocities()))
    plant.get_actuation_input_port().FixValue(context, -plant.CalcGravityGeneralizedForces(context))


def test_static_identification_on_the_plants_weld_reaction(rng):
    arm, diagram = make_arm(3.0, p_SP=(0.03, -0.02, 0.11))
    plant, S = arm.plant, arm.sensor_frame
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    R, F = [], []
    for _ in range(12):
        _hold_still(plant, context, random_q(plant, rng))
        R.append(S.CalcPoseInWorld(context).rotation())
        reactions = plant.get_reaction_forces_output_port().Eval(context)
        F.append(reactions[_slot(arm.weld)].get_coeffs())
    estimate = identify_static(R, F, gravity_W=plant.gravity_field().gravity_vector())
    np.testing.assert_allclose(estimate.mass, arm.load.mass, rtol=1e-6)
    np.testing.assert_allclose(estimate.com, arm.load.X_SM.translation(), atol=1e-6)
    np.testing.assert_allclose(estimate.bias, 0.0, atol=1e-6)


def test_dynamic_identification_on_the_plants_weld_reaction(rng):
    # The arm moving freely under random torques: Drake's own forward dynamics.
    arm, diagram = make_arm(3.0, p_SP=(0.03, -0.02, 0.11))
    plant, S = arm.plant, arm.sensor_frame
    context = plant.GetMyMutableContextFromRoot(diagram.CreateDefaultContext())
    samples = []
    for _ in range(20):
        plant.SetPositions(context, random_q(plant, rng))
        plant.SetVelocities(context, rng.normal(scale=1.0, size=plant.num_velocities()))
        plant.get_actuation_input_port().FixValue(context, rng.normal(scale=20, size=6))
        R_SW = S.CalcPoseInWorld(context).rotation().inverse()
        V, A = S.CalcSpatialVelocityInWorld(context), S.CalcSpatialAccelerationInWorld(context)
        F = plant.get_reaction_forces_output_port().Eval(context)[_slot(arm.weld)]
        samples.append(MotionSample(
            R_SW.inverse(), R_SW @ V.rotational(), R_SW @ A.rotational(),
            R_SW @ A.translational(), F.get_coeffs(),
        ))
    estimate = identify_dynamic(samples, gravity_W=plant.gravity_field().gravity_vector())
    np.testing.assert_allclose(estimate.phi, parameters_of_load(arm.load), atol=1e-6)
    np.testing.assert_allclose(estimate.load.I_M, arm.load.I_M, atol=1e-6)


def _slot(joint) -> int:
    # Drake >= 1.5x orders the reaction forces by joint ordinal (as PhysicalWristSensor).
    return int(joint.ordinal() if hasattr(joint, "ordinal") else joint.index())


class _SinusoidalArm:
    """Each joint a sinusoid about mid-range; reports the state and a sensor reading."""

    def __init__(self, arm, load: LoadModel):
        self._plant, self._S = arm.plant, arm.sensor_frame
        self._context = self._plant.CreateDefaultContext()
        lower, upper = self._plant.GetPositionLowerLimits(), self._plant.GetPositionUpperLimits()
        self._q0, self._amplitude = (lower + upper) / 2, 0.3 * (upper - lower) / 2
        self._omega, self._phase = np.array([1.3, 1.7, 2.1, 2.9, 2.3, 3.1]), np.arange(6.0)
        self._phi = parameters_of_load(load)

    def sample(self, t, rng):
        s, c = np.sin(self._omega * t + self._phase), np.cos(self._omega * t + self._phase)
        q, v = self._q0 + self._amplitude * s, self._amplitude * self._omega * c
        vdot = -self._amplitude * self._omega**2 * s
        plant, S, W = self._plant, self._S, self._plant.world_frame()
        plant.SetPositionsAndVelocities(self._context, np.concatenate([q, v]))
        R_SW = S.CalcPoseInWorld(self._context).rotation().inverse().matrix()
        kV, So = JacobianWrtVariable.kV, np.zeros(3)
        J = plant.CalcJacobianSpatialVelocity(self._context, kV, S, So, W, W)
        Abias_WS = plant.CalcBiasSpatialAcceleration(self._context, kV, S, So, W, W)
        A_WS = J @ vdot + Abias_WS.get_coeffs()
        Y = wrench_regressor(R_SW @ (J @ v)[:3], R_SW @ A_WS[:3], R_SW @ A_WS[3:], R_SW @ G_W)
        return np.concatenate([q, v]), Y @ self._phi + BIAS + SIGMA * rng.normal(size=6)


@pytest.mark.parametrize("estimate_bias", [False, True])
def test_online_estimator_converges_from_half_the_mass(arm, estimate_bias):
    X_SM = RigidTransform(RollPitchYaw(0.2, -0.1, 0.4), P_SM)
    true = LoadModel(3.5, X_SM, np.array([0.01, 0.02, 0.025]))
    guess = LoadModel(1.75, RigidTransform([0, 0, 0.05]), np.full(3, 0.005))
    dut = OnlinePayloadEstimator(
        arm.plant, arm.sensor_frame, 1e-3, guess, estimate_bias=estimate_bias,
        sensor_bias=np.zeros(6) if estimate_bias else BIAS,
    )
    context = dut.CreateDefaultContext()
    source, rng = _SinusoidalArm(arm, true), np.random.default_rng(7)
    for k in range(2001):  # 2 s of 1 ms ticks
        x, F = source.sample(k * 1e-3, rng)
        dut.GetInputPort("estimated_state").FixValue(context, x)
        dut.GetInputPort("F_S_measured").FixValue(context, F)
        context.SetDiscreteState(dut.EvalUniquePeriodicDiscreteUpdate(context))
    mass_com = dut.GetOutputPort("load_mass_com").Eval(context)
    np.testing.assert_allclose(mass_com[0], 3.5, rtol=0.01)
    np.testing.assert_allclose(mass_com[1:], P_SM, atol=1e-3)
    phi = dut.GetOutputPort("load_parameters").Eval(context)
    np.testing.assert_allclose(phi[1:4] / phi[0], mass_com[1:], rtol=1e-14)
    if estimate_bias:
        np.testing.assert_allclose(dut.GetOutputPort("sensor_bias").Eval(context), BIAS, atol=0.05)
