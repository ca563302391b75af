"""Tests of Paul's drive transform and path (Paul 1979, the paper's reference [1])."""

import math

import numpy as np
import pytest
from pydrake.common.eigen_geometry import AngleAxis
from pydrake.math import RigidTransform, RotationMatrix

from rmfc.paul import DriveParams, PaulPath, drive_parameters, drive_transform

INCH = 0.0254
T, TAU = 1.0, 0.2


def _posc(rows):
    """A set point printed as rows [n_i, o_i, a_i, p_i (inch)] of the homogeneous matrix."""
    M = np.array(rows, dtype=float)
    return RigidTransform(RotationMatrix(M[:, :3]), M[:, 3] * INCH)


# Spec, "The paper's scenario": POSC3 carries POSC4's rotation (the printed one is not a rotation).
POSC = [
    _posc([[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 2]]),
    _posc([[0, 1, 0, 30], [0.6, 0, 0.8, 10], [0.8, 0, -0.6, 4]]),
    _posc([[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 4]]),
    _posc([[0, 1, 0, 30], [0.8, 0, -0.6, -10], [-0.6, 0, -0.8, 2]]),
]


def _random_pose(rng):
    q = rng.normal(size=4)
    R = RotationMatrix(AngleAxis(2 * math.atan2(np.linalg.norm(q[1:]), q[0]),
                                 q[1:] / np.linalg.norm(q[1:])))
    return RigidTransform(R, rng.uniform(-1, 1, size=3))


def _random_points(seed, n=5):
    rng = np.random.default_rng(seed)
    return [_random_pose(rng) for _ in range(n)]


def _rotated(X_A, axis_A, angle, p_AB_A=(0.1, -0.2, 0.3)):
    """X_A followed by a rotation of `angle` about `axis_A` (in A) and a translation."""
    axis = np.asarray(axis_A, dtype=float)
    return X_A @ RigidTransform(RotationMatrix(AngleAxis(angle, axis / np.linalg.norm(axis))),
                                np.asarray(p_AB_A))


def _assert_pose_close(X, Y, atol):
    np.testing.assert_allclose(X.GetAsMatrix4(), Y.GetAsMatrix4(), rtol=0, atol=atol)


def _boundaries(path, n):
    """Start and end times of every transition."""
    return sorted({i * T + s for i in range(n) for s in (0.0, 2 * TAU)} - {0.0, path.duration})


def _times_away_from_boundaries(path, n, margin=1e-3):
    ts = np.linspace(0.0, path.duration, 341)[1:-1]
    edges = np.array([i * T + s for i in range(n) for s in (0.0, 2 * TAU)])
    return [t for t in ts if np.min(np.abs(edges - t)) > margin]


def _fd_velocity(path, t, h=1e-6):
    """[w; v] in W by central differences of the pose: R(t+h) R(t-h)^T = exp(2 h [w_W])."""
    X_p, X_m = path.evaluate(t + h)[0], path.evaluate(t - h)[0]
    aa = (X_p.rotation() @ X_m.rotation().inverse()).ToAngleAxis()
    w = aa.angle() * aa.axis() / (2 * h)
    v = (X_p.translation() - X_m.translation()) / (2 * h)
    return np.concatenate([w, v])


# ---------------------------------------------------------------- drive transform

@pytest.mark.parametrize("seed", range(20))
def test_drive_transform_reaches_B_for_random_pairs(seed):
    A, B = _random_points(seed, 2)
    _assert_pose_close(A @ drive_transform(drive_parameters(A, B), 1.0), B, atol=1e-12)


@pytest.mark.parametrize("angle", [0.0, 1e-12, 1e-8, 1e-4, math.pi - 1e-4, math.pi - 1e-8,
                                   math.pi - 1e-12, math.pi])
@pytest.mark.parametrize("axis_A", [(1, 0, 0), (0.3, -0.8, 0), (0.2, 0.5, 0.01), (0, 0, 1)])
def test_drive_transform_reaches_B_at_theta_near_0_and_pi(angle, axis_A):
    # A rotation about an axis (nearly) in A's xy plane tilts a by (nearly) `angle`:
    # theta = angle; about z, theta = 0 for every angle.
    A = _random_points(100, 1)[0]
    B = _rotated(A, axis_A, angle)
    d = drive_parameters(A, B)
    _assert_pose_close(A @ drive_transform(d, 1.0), B, atol=1e-12)
    if axis_A[2] == 0:
        np.testing.assert_allclose(d.theta, angle, atol=1e-7)


def test_drive_of_a_pure_translation_is_a_translation():
    A = _random_points(7, 1)[0]
    p_AB_A = np.array([0.3, -0.1, 0.25])
    B = A @ RigidTransform(p_AB_A)
    d = drive_parameters(A, B)
    np.testing.assert_allclose([d.x, d.y, d.z], p_AB_A, rtol=0, atol=1e-15)
    np.testing.assert_allclose([d.theta, d.phi], [0.0, 0.0], atol=1e-15)
    _assert_pose_close(A @ drive_transform(d, 1.0), B, atol=1e-15)
    _assert_pose_close(drive_transform(d, 0.4), RigidTransform(0.4 * p_AB_A), atol=1e-15)


def test_drive_transform_at_zero_is_identity_and_scales_linearly():
    A, B = _random_points(3, 2)
    d = drive_parameters(A, B)
    _assert_pose_close(drive_transform(d, 0.0), RigidTransform(), atol=1e-15)
    # D(r) for d is D(1) for the parameters r d (rotation angles and translation scale).
    for r in (0.25, 0.5, 0.9):
        scaled = DriveParams(r * d.x, r * d.y, r * d.z, d.psi, r * d.theta, r * d.phi)
        _assert_pose_close(drive_transform(d, r), drive_transform(scaled, 1.0), atol=1e-15)


def test_drive_velocity_closed_form_matches_finite_differences():
    # Spec: in the D(r) frame, w = rdot (theta sin(r phi - psi), theta cos(r phi - psi), phi),
    # v = rdot (Ra Ro)^T (x, y, z); here rdot = 1.
    A, B = _random_points(11, 2)
    d = drive_parameters(A, B)
    h = 1e-6
    for r in (0.1, 0.5, 0.77):
        D_p, D_m, D = drive_transform(d, r + h), drive_transform(d, r - h), drive_transform(d, r)
        aa = (D_m.rotation().inverse() @ D_p.rotation()).ToAngleAxis()  # body-frame rotation
        w_D_fd = aa.angle() * aa.axis() / (2 * h)
        v_D_fd = D.rotation().inverse() @ (D_p.translation() - D_m.translation()) / (2 * h)
        w_D = [d.theta * math.sin(r * d.phi - d.psi), d.theta * math.cos(r * d.phi - d.psi), d.phi]
        v_D = D.rotation().inverse() @ np.array([d.x, d.y, d.z])
        np.testing.assert_allclose(w_D_fd, w_D, rtol=0, atol=1e-8)
        np.testing.assert_allclose(v_D_fd, v_D, rtol=0, atol=1e-8)


def test_drive_backwards_is_the_same_path():
    # Why transitions can use parameters relative to B: B D_BA(s) = A D_AB(1 - s).
    A, B = _random_points(5, 2)
    d_AB, d_BA = drive_parameters(A, B), drive_parameters(B, A)
    for s in (0.0, 0.2, 0.5, 0.8, 1.0):
        _assert_pose_close(B @ drive_transform(d_BA, s), A @ drive_transform(d_AB, 1 - s),
                           atol=1e-12)


# ---------------------------------------------------------------- path

def test_path_rejects_bad_arguments():
    with pytest.raises(ValueError, match="at least 2 set points"):
        PaulPath(POSC[:1], T, TAU)
    with pytest.raises(ValueError, match="must be > 0"):
        PaulPath(POSC, 0.0, TAU)
    with pytest.raises(ValueError, match="must be > 0"):
        PaulPath(POSC, T, -0.1)
    with pytest.raises(ValueError, match="2 \\* transition_time"):
        PaulPath(POSC, 0.3, TAU)
    PaulPath(POSC, 2 * TAU, TAU)  # segments may be all transition


def test_paper_path_lasts_3T_plus_2tau_and_rests_at_its_ends():
    path = PaulPath(POSC, T, TAU)
    np.testing.assert_allclose(path.duration, 3 * T + 2 * TAU, rtol=0, atol=1e-15)
    for t, X_expected in [(-1.0, POSC[0]), (0.0, POSC[0]), (path.duration, POSC[-1]),
                          (path.duration + 2.0, POSC[-1])]:
        X, V, A = path.evaluate(t)
        _assert_pose_close(X, X_expected, atol=1e-15)
        np.testing.assert_allclose(V, np.zeros(6), atol=0)
        np.testing.assert_allclose(A, np.zeros(6), atol=0)
    # Just inside: at rest to first order (q - q_end ~ h^3).
    for t, X_expected in [(1e-6, POSC[0]), (path.duration - 1e-6, POSC[-1])]:
        X, V, _ = path.evaluate(t)
        _assert_pose_close(X, X_expected, atol=1e-15)
        np.testing.assert_allclose(V, np.zeros(6), atol=1e-9)


def test_paper_drives():
    # 1 -> 2 and 3 -> 4: 2 inch along W's z, no rotation; 2 -> 3: -90 deg about W's x = o
    # of POSC2, i.e. theta = pi/2 about k = -y (psi = pi), phi = 0.
    d12, d23, d34 = (drive_parameters(A, B) for A, B in zip(POSC[:-1], POSC[1:]))
    np.testing.assert_allclose(POSC[0].rotation().matrix() @ [d12.x, d12.y, d12.z],
                               [0, 0, 2 * INCH], atol=1e-15)
    np.testing.assert_allclose(POSC[2].rotation().matrix() @ [d34.x, d34.y, d34.z],
                               [0, 0, -2 * INCH], atol=1e-15)
    np.testing.assert_allclose([d12.theta, d34.theta, d12.phi, d34.phi], 0.0, atol=1e-15)
    np.testing.assert_allclose([d23.theta, d23.phi, math.cos(d23.psi)], [math.pi / 2, 0, -1],
                               atol=1e-15)


def _check_continuity(path, n, angular):
    """Pose and velocity agree on both sides of each transition boundary."""
    eps = 1e-9
    rows = slice(0, 6) if angular else slice(3, 6)
    for t in _boundaries(path, n):
        X_m, V_m, _ = path.evaluate(t - eps)
        X_p, V_p, _ = path.evaluate(t + eps)
        _assert_pose_close(X_m, X_p, atol=1e-8)
        np.testing.assert_allclose(V_m[rows], V_p[rows], rtol=0, atol=1e-7, err_msg=f"t={t}")


def test_paper_path_pose_and_velocity_are_continuous():
    # psi is constant in every transition of the paper's path (one side of each is a pure
    # translation), so the angular velocity is continuous too.
    _check_continuity(PaulPath(POSC, T, TAU), 4, angular=True)


@pytest.mark.parametrize("seed", range(5))
def test_random_path_pose_and_translational_velocity_are_continuous(seed):
    _check_continuity(PaulPath(_random_points(seed), T, TAU), 5, angular=False)


def test_random_path_angular_velocity_jumps_only_by_the_linear_psi_sweep():
    # The spec sweeps psi linearly in a transition; at an end where the drive angle is
    # theta_q, the psi rate psid changes the angular velocity by psid (z - u), u the
    # gamma axis, of size |psid| 2 sin(theta_q / 2). Nothing else jumps. The sweep takes
    # the short way round: seed 34 has raw psi differences -5.03 and -4.21 rad.
    points = _random_points(34)
    path = PaulPath(points, T, TAU)
    eps = 1e-9
    for i in range(1, len(points) - 1):
        B = points[i]
        d_C = drive_parameters(B, points[i + 1])
        A_prime = points[i - 1] @ drive_transform(drive_parameters(points[i - 1], B), 1 - TAU / T)
        d_B = drive_parameters(B, A_prime)
        dpsi = (d_C.psi - d_B.psi + math.pi) % (2 * math.pi) - math.pi
        for t, theta_q in [(i * T, d_B.theta), (i * T + 2 * TAU, d_C.theta * TAU / T)]:
            jump = path.evaluate(t + eps)[1][:3] - path.evaluate(t - eps)[1][:3]
            expected = abs(dpsi) / (2 * TAU) * 2 * math.sin(theta_q / 2)
            np.testing.assert_allclose(np.linalg.norm(jump), expected, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize("points", [POSC, _random_points(1), _random_points(2)],
                         ids=["paper", "random1", "random2"])
def test_velocity_and_acceleration_match_finite_differences(points):
    path = PaulPath(points, T, TAU)
    h = 1e-6
    for t in _times_away_from_boundaries(path, len(points)):
        _, V, A = path.evaluate(t)
        np.testing.assert_allclose(V, _fd_velocity(path, t, h), rtol=0, atol=1e-7,
                                   err_msg=f"t={t}")
        # Both halves of V are expressed in W, so A is its plain time derivative.
        A_fd = (path.evaluate(t + h)[1] - path.evaluate(t - h)[1]) / (2 * h)
        np.testing.assert_allclose(A, A_fd, rtol=0, atol=1e-6, err_msg=f"t={t}")
        # Linear acceleration straight from the position as well.
        hp = 1e-4
        p = [path.evaluate(t + s)[0].translation() for s in (-hp, 0.0, hp)]
        np.testing.assert_allclose(A[3:], (p[2] - 2 * p[1] + p[0]) / hp**2, rtol=0, atol=1e-5)


@pytest.mark.parametrize("points", [POSC, _random_points(3)], ids=["paper", "random"])
def test_segments_are_straight_paul_drives_at_constant_rate(points):
    path = PaulPath(points, T, TAU)
    for i, (A, B) in enumerate(zip(points[:-1], points[1:])):
        d = drive_parameters(A, B)
        for t in np.linspace(i * T + 2 * TAU, (i + 1) * T, 7)[1:-1]:
            r = (t - TAU - i * T) / T
            X, V, Acc = path.evaluate(t)
            np.testing.assert_allclose(
                X.translation(), A.translation() + r * (B.translation() - A.translation()),
                rtol=0, atol=1e-14)
            _assert_pose_close(X, A @ drive_transform(d, r), atol=1e-14)
            # Spec closed forms, rdot = 1/T: w in the D(r) (= C) frame, v in W.
            w_C = np.array([d.theta * math.sin(r * d.phi - d.psi),
                            d.theta * math.cos(r * d.phi - d.psi), d.phi]) / T
            np.testing.assert_allclose(V[:3], X.rotation() @ w_C, rtol=0, atol=1e-14)
            np.testing.assert_allclose(V[3:], (B.translation() - A.translation()) / T,
                                       rtol=0, atol=1e-14)
            np.testing.assert_allclose(Acc[3:], np.zeros(3), atol=1e-15)


@pytest.mark.parametrize("points", [POSC, _random_points(4)], ids=["paper", "random"])
def test_transition_cuts_the_corner_by_the_spec_polynomial(points):
    # At the nominal arrival (h = 1/2) q = 3/16 (dC tau/T + dB), and the translation of
    # dB is tau/T of B -> A, so p = p_B + 3/16 tau/T ((p_C - p_B) + (p_A - p_B)).
    path = PaulPath(points, T, TAU)
    p = [X.translation() for X in points]
    for i in range(1, len(points) - 1):
        expected = p[i] + 3 / 16 * TAU / T * ((p[i + 1] - p[i]) + (p[i - 1] - p[i]))
        np.testing.assert_allclose(path.evaluate(TAU + i * T)[0].translation(), expected,
                                   rtol=0, atol=1e-14)
