"""R. Paul's straight-line Cartesian paths with polynomial transitions (docs/algorithm.md,
section 8; Paul 1979).

Pure math, no LeafSystem. The drive transform ``D(r) = Tr(r) Ra(r) Ro(r)`` rotates by
``r theta`` about ``k = (-sin psi, cos psi, 0)`` and then by ``r phi`` about z, which is
the ZYZ Euler product ``Rz(psi) Ry(r theta) Rz(r phi - psi)``; all rotations and their
time derivatives below are computed in that form.
"""

import dataclasses
import math
from typing import Sequence

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix

# Below this drive angle theta (rad) the rotation axis k, hence psi, is undefined.
_THETA_UNDEFINED_PSI = 1e-9


@dataclasses.dataclass(frozen=True)
class DriveParams:
    """Paul's drive parameters of a motion from pose A to pose B, in A's frame:
    translation (x, y, z) in metres, angles psi, theta, phi in radians."""

    x: float
    y: float
    z: float
    psi: float
    theta: float
    phi: float


def drive_parameters(X_A: RigidTransform, X_B: RigidTransform) -> DriveParams:
    """The drive parameters with ``X_B = X_A D(1)`` (docs/algorithm.md, section 8)."""
    n_A, o_A, a_A = X_A.rotation().matrix().T
    n_B, o_B, a_B = X_B.rotation().matrix().T
    dp = X_B.translation() - X_A.translation()
    psi = math.atan2(o_A @ a_B, n_A @ a_B)
    theta = math.atan2(math.hypot(n_A @ a_B, o_A @ a_B), a_A @ a_B)
    s_psi, c_psi = math.sin(psi), math.cos(psi)
    s_th, c_th = math.sin(theta), math.cos(theta)
    v_th = 1.0 - c_th
    # (u_n, u_o, u_a) is the o-column of Ra(1) in A; phi is the angle of Ra(1)^T n_B
    # (resp. o_B) about z, so S_phi = u . n_B and C_phi = u . o_B.
    u_n = -s_psi * c_psi * v_th
    u_o = c_psi**2 * v_th + c_th
    u_a = -s_psi * s_th
    s_phi = u_n * (n_A @ n_B) + u_o * (o_A @ n_B) + u_a * (a_A @ n_B)
    c_phi = u_n * (n_A @ o_B) + u_o * (o_A @ o_B) + u_a * (a_A @ o_B)
    phi = math.atan2(s_phi, c_phi)
    return DriveParams(float(n_A @ dp), float(o_A @ dp), float(a_A @ dp), psi, theta, phi)


def _zyz(psi: float, theta: float, gamma: float) -> np.ndarray:
    """The matrix Rz(psi) Ry(theta) Rz(gamma)."""
    sp, cp = math.sin(psi), math.cos(psi)
    st, ct = math.sin(theta), math.cos(theta)
    sg, cg = math.sin(gamma), math.cos(gamma)
    return np.array([
        [cp * ct * cg - sp * sg, -cp * ct * sg - sp * cg, cp * st],
        [sp * ct * cg + cp * sg, -sp * ct * sg + cp * cg, sp * st],
        [-st * cg, st * sg, ct],
    ])


def drive_transform(params: DriveParams, r: float) -> RigidTransform:
    """Paul's drive transform ``D(r) = Tr(r) Ra(r) Ro(r)``."""
    R = _zyz(params.psi, r * params.theta, r * params.phi - params.psi)
    p = r * np.array([params.x, params.y, params.z])
    return RigidTransform(RotationMatrix(R), p)


def _as_vector(d: DriveParams) -> np.ndarray:
    """The parameters that the transition polynomial moves: (x, y, z, theta, phi)."""
    return np.array([d.x, d.y, d.z, d.theta, d.phi])


def _wrap(angle: float) -> float:
    """The angle in [-pi, pi)."""
    return (angle + math.pi) % (2.0 * math.pi) - math.pi


def _psi_pair(d_B: DriveParams, d_C: DriveParams) -> tuple[float, float]:
    """The psi at both ends of a transition. Where a drive does not rotate, its psi is
    undefined and that of the other end is used; the end psi is shifted by 2 pi so that
    the linear sweep takes the short way round."""
    B_defined = d_B.theta > _THETA_UNDEFINED_PSI
    C_defined = d_C.theta > _THETA_UNDEFINED_PSI
    psi_B = d_B.psi if B_defined else (d_C.psi if C_defined else 0.0)
    psi_C = d_C.psi if C_defined else psi_B
    return psi_B, psi_B + _wrap(psi_C - psi_B)


@dataclasses.dataclass(frozen=True)
class _Transition:
    """Transition centred on set point B, precomputed (docs/algorithm.md, section 8)."""

    R_WB: np.ndarray
    p_WB: np.ndarray
    d_B: np.ndarray  # (x, y, z, theta, phi) of B -> A'
    K: np.ndarray  # dC tau/T + dB
    psi_B: float
    dpsi: float  # psi_C - psi_B


@dataclasses.dataclass(frozen=True)
class _Segment:
    """Straight segment from set point A to B: the pose is A D(r)."""

    R_WA: np.ndarray
    p_WA: np.ndarray
    d: np.ndarray  # (x, y, z, theta, phi) of A -> B
    psi: float


class PaulPath:
    """The control-point path through ``set_points`` (poses X_WC in W, at least 2).

    Each segment lasts ``segment_time`` T (s); around each set point a transition of
    ``2 * transition_time`` (tau, s) rounds the corner. The motion starts at rest at the
    first set point at t = 0, passes nominally through set point i at t = tau + i T and
    ends at rest at the last at t = (n - 1) T + 2 tau.
    """

    def __init__(self, set_points: Sequence[RigidTransform], segment_time: float,
                 transition_time: float):
        T, tau = float(segment_time), float(transition_time)
        if len(set_points) < 2:
            raise ValueError(f"PaulPath needs at least 2 set points, got {len(set_points)}")
        if T <= 0 or tau <= 0:
            raise ValueError(f"segment_time ({T}) and transition_time ({tau}) must be > 0")
        if T < 2 * tau:
            raise ValueError(f"segment_time ({T}) must be >= 2 * transition_time ({tau}): "
                             "the transitions at both ends of a segment would overlap")
        self._T, self._tau = T, tau
        self._first = set_points[0]
        self._last = set_points[-1]
        drives = [drive_parameters(A, B) for A, B in zip(set_points[:-1], set_points[1:])]
        self._segments = [
            _Segment(A.rotation().matrix(), A.translation(), _as_vector(d), d.psi)
            for A, d in zip(set_points, drives)]
        self._transitions = [self._make_transition(set_points, drives, i)
                             for i in range(len(set_points))]

    def _make_transition(self, set_points, drives, i) -> _Transition:
        B = set_points[i]
        zero = DriveParams(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        if i == 0:
            d_B = zero  # zero-length incoming segment: start at rest at B
        else:
            A_prime = set_points[i - 1] @ drive_transform(drives[i - 1], 1.0 - self._tau / self._T)
            d_B = drive_parameters(B, A_prime)
        d_C = drives[i] if i < len(drives) else zero
        psi_B, psi_C = _psi_pair(d_B, d_C)
        K = _as_vector(d_C) * (self._tau / self._T) + _as_vector(d_B)
        return _Transition(B.rotation().matrix(), B.translation(), _as_vector(d_B), K,
                           psi_B, psi_C - psi_B)

    @property
    def duration(self) -> float:
        """Time (s) from rest at the first set point to rest at the last."""
        return len(self._segments) * self._T + 2 * self._tau

    def evaluate(self, t: float) -> tuple[RigidTransform, np.ndarray, np.ndarray]:
        """``(X_WC, V_WC, A_WC)`` at time t (s): pose, spatial velocity ``[w; v]`` and its
        time derivative ``[alpha; a]``, all in W. Before 0 and after ``duration`` the
        control point rests at the first, respectively last, set point."""
        if t <= 0.0 or t >= self.duration:
            X = RigidTransform(self._first if t <= 0.0 else self._last)  # a copy
            return X, np.zeros(6), np.zeros(6)
        T, tau = self._T, self._tau
        i = min(int(t // T), len(self._transitions) - 1)
        s = t - i * T  # time since the start of transition i
        if s < 2 * tau:
            tr = self._transitions[i]
            h = s / (2 * tau)
            # Spec polynomials for x, y, z, theta, phi; psi sweeps linearly.
            q = (tr.K * ((2 - h) * h**2) - 2 * tr.d_B) * h + tr.d_B
            qd = (tr.K * ((1.5 - h) * 2 * h**2) - tr.d_B) / tau
            qdd = tr.K * (3 * h * (1 - h) / tau**2)
            psi, psid = tr.psi_B + h * tr.dpsi, tr.dpsi / (2 * tau)
            return _kinematics(tr.R_WB, tr.p_WB, q, qd, qdd, psi, psid)
        seg = self._segments[i]
        r = (s - tau) / T
        return _kinematics(seg.R_WA, seg.p_WA, r * seg.d, seg.d / T, np.zeros(5), seg.psi, 0.0)


def _kinematics(R_WB, p_WB, q, qd, qdd, psi, psid):
    """Pose, spatial velocity and acceleration in W of ``X_WB D(q)``, where D has the
    translation q[0:3] and the rotation Rz(psi) Ry(theta) Rz(gamma), theta = q[3],
    gamma = phi - psi with phi = q[4]. psi moves at the constant rate psid."""
    theta, thetad, thetadd = q[3], qd[3], qdd[3]
    gamma, gammad, gammadd = q[4] - psi, qd[4] - psid, qdd[4]
    sp, cp = math.sin(psi), math.cos(psi)
    st, ct = math.sin(theta), math.cos(theta)
    z = np.array([0.0, 0.0, 1.0])
    k = np.array([-sp, cp, 0.0])  # Rz(psi) y: the axis of the theta rotation
    u = np.array([cp * st, sp * st, ct])  # Rz(psi) Ry(theta) z: the axis of gamma
    w_B = psid * z + thetad * k + gammad * u
    # psidd = 0; d/dt k = psid z x k, d/dt u = (psid z + thetad k) x u = du/dpsi psid +
    # du/dtheta thetad (np.cross is slow on 3-vectors, so the products are written out).
    dk = psid * np.array([-cp, -sp, 0.0])
    du = psid * np.array([-sp * st, cp * st, 0.0]) + thetad * np.array([cp * ct, sp * ct, -st])
    alpha_B = thetadd * k + thetad * dk + gammadd * u + gammad * du
    R_WC = R_WB @ _zyz(psi, theta, gamma)
    X_WC = RigidTransform(RotationMatrix(R_WC), p_WB + R_WB @ q[:3])
    V_WC = np.concatenate([R_WB @ w_B, R_WB @ qd[:3]])
    A_WC = np.concatenate([R_WB @ alpha_B, R_WB @ qdd[:3]])
    return X_WC, V_WC, A_WC
