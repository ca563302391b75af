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


def drive_transform(params: DriveParams, r: float) -> RigidTransform:
    """Paul's drive transform ``D(r) = Tr(r) Ra(r) Ro(r)``."""
    R = _zyz(np.array([params.psi]), np.array([r * params.theta]), np.array([r * params.phi - params.psi]))[0]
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
class PathSamples:
    """The path at k instants, as arrays: rotations R_WC (k, 3, 3), positions p_WC
    (k, 3), spatial velocities ``[w; v]`` and accelerations ``[alpha; a]`` (k, 6), in W."""

    R: np.ndarray
    p: np.ndarray
    V: np.ndarray
    A: np.ndarray

    def pose(self, j: int) -> RigidTransform:
        return RigidTransform(RotationMatrix(self.R[j]), self.p[j])


class PaulPath:
    """The control-point path through ``set_points`` (poses X_WC in W, at least 2).

    Each segment lasts ``segment_time`` T (s); around each set point a transition of
    ``2 * transition_time`` (tau, s) rounds the corner. The motion starts at rest at the
    first set point at t = 0, passes nominally through set point i at t = tau + i T and
    ends at rest at the last at t = (n - 1) T + 2 tau.

    ``sample(times)`` evaluates it at many instants at once (numpy over the instants);
    ``evaluate(t)`` is one instant of it.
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
        self._ends = [(X.rotation().matrix(), X.translation()) for X in (set_points[0], set_points[-1])]
        drives = [drive_parameters(A, B) for A, B in zip(set_points[:-1], set_points[1:])]
        # Segment i, from set point i to i + 1: the pose is X_i D(r).
        self._segments = _Pieces(
            R=np.array([A.rotation().matrix() for A in set_points[:-1]]),
            p=np.array([A.translation() for A in set_points[:-1]]),
            d=np.array([_as_vector(d) for d in drives]),
            psi=np.array([d.psi for d in drives]),
        )
        # Transition i, centred on set point i: d_B (B -> A'), K = dC tau/T + dB, psi sweep.
        ends = [self._transition_ends(set_points, drives, i) for i in range(len(set_points))]
        self._transitions = _Pieces(
            R=np.array([B.rotation().matrix() for B in set_points]),
            p=np.array([B.translation() for B in set_points]),
            d=np.array([d_B for d_B, _, _, _ in ends]),
            psi=np.array([psi for _, _, psi, _ in ends]),
            K=np.array([K for _, K, _, _ in ends]),
            dpsi=np.array([dpsi for _, _, _, dpsi in ends]),
        )

    def _transition_ends(self, set_points, drives, i):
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
        return _as_vector(d_B), K, psi_B, psi_C - psi_B

    @property
    def duration(self) -> float:
        """Time (s) from rest at the first set point to rest at the last."""
        return len(self._segments.psi) * self._T + 2 * self._tau

    def evaluate(self, t: float) -> tuple[RigidTransform, np.ndarray, np.ndarray]:
        """``(X_WC, V_WC, A_WC)`` at time t (s): pose, spatial velocity ``[w; v]`` and its
        time derivative ``[alpha; a]``, all in W. Before 0 and after ``duration`` the
        control point rests at the first, respectively last, set point."""
        samples = self.sample([t])
        return samples.pose(0), samples.V[0], samples.A[0]

    def _piece(self, t):
        """(the transition i that time t falls in or follows, time s since its start)."""
        i = np.clip(t // self._T, 0, len(self._transitions.psi) - 1).astype(int)
        return i, t - i * self._T

    def sample(self, times) -> PathSamples:
        """The path at each of ``times`` (s), as ``evaluate`` gives it, in arrays."""
        t = np.asarray(times, dtype=float)
        T, tau = self._T, self._tau
        i, s = self._piece(t)
        in_transition = s < 2 * tau
        # Spec polynomials for x, y, z, theta, phi in a transition; psi sweeps linearly.
        tr = self._transitions.at(i)
        h = (s / (2 * tau))[:, None]
        q = np.where(in_transition[:, None], _transition_q(tr.K, tr.d, h), 0.0)
        qd = np.where(in_transition[:, None], (tr.K * ((1.5 - h) * 2 * h**2) - tr.d) / tau, 0.0)
        qdd = np.where(in_transition[:, None], tr.K * (3 * h * (1 - h) / tau**2), 0.0)
        psi = tr.psi + h[:, 0] * tr.dpsi
        psid = np.where(in_transition, tr.dpsi / (2 * tau), 0.0)
        # On segment i the drive moves linearly: r * d, d / T.
        seg = self._segments.at(np.minimum(i, len(self._segments.psi) - 1))
        on_segment = ~in_transition
        r = ((s - tau) / T)[:, None]
        q = np.where(on_segment[:, None], r * seg.d, q)
        qd = np.where(on_segment[:, None], seg.d / T, qd)
        psi = np.where(on_segment, seg.psi, psi)
        R_WB = np.where(on_segment[:, None, None], seg.R, tr.R)
        p_WB = np.where(on_segment[:, None], seg.p, tr.p)
        samples = _kinematics(R_WB, p_WB, q, qd, qdd, psi, psid)
        for rest, (R, p) in zip((t <= 0.0, t >= self.duration), self._ends):
            samples.R[rest], samples.p[rest], samples.V[rest], samples.A[rest] = R, p, 0.0, 0.0
        return samples


def _transition_q(K, d_B, h):
    """The transition polynomial of (x, y, z, theta, phi) at h = s / (2 tau) in [0, 1]."""
    return (K * ((2 - h) * h**2) - 2 * d_B) * h + d_B


@dataclasses.dataclass(frozen=True)
class _Pieces:
    """The segments or the transitions, stacked: the pose of their start (R, p in W),
    their drive vector d = (x, y, z, theta, phi) and psi; for transitions also K and the
    psi sweep dpsi."""

    R: np.ndarray
    p: np.ndarray
    d: np.ndarray
    psi: np.ndarray
    K: np.ndarray = None
    dpsi: np.ndarray = None

    def at(self, i: np.ndarray) -> "_Pieces":
        """The pieces of index i (one per instant)."""
        return _Pieces(*(None if a is None else a[i] for a in dataclasses.astuple(self)))


def _zyz(psi, theta, gamma) -> np.ndarray:
    """The matrices Rz(psi) Ry(theta) Rz(gamma), (k, 3, 3)."""
    sp, cp = np.sin(psi), np.cos(psi)
    st, ct = np.sin(theta), np.cos(theta)
    sg, cg = np.sin(gamma), np.cos(gamma)
    return np.stack([
        np.stack([cp * ct * cg - sp * sg, -cp * ct * sg - sp * cg, cp * st], axis=-1),
        np.stack([sp * ct * cg + cp * sg, -sp * ct * sg + cp * cg, sp * st], axis=-1),
        np.stack([-st * cg, st * sg, ct], axis=-1),
    ], axis=-2)


def _kinematics(R_WB, p_WB, q, qd, qdd, psi, psid) -> PathSamples:
    """Pose, spatial velocity and acceleration in W of ``X_WB D(q)`` at each instant,
    where D has the translation q[:, 0:3] and the rotation Rz(psi) Ry(theta) Rz(gamma),
    theta = q[:, 3], gamma = phi - psi with phi = q[:, 4]. psi moves at the constant
    rate psid."""
    theta, thetad, thetadd = q[:, 3], qd[:, 3], qdd[:, 3]
    gamma, gammad, gammadd = q[:, 4] - psi, qd[:, 4] - psid, qdd[:, 4]
    sp, cp = np.sin(psi), np.cos(psi)
    st, ct = np.sin(theta), np.cos(theta)
    zero, one = np.zeros_like(psi), np.ones_like(psi)
    z = np.stack([zero, zero, one], axis=-1)
    k = np.stack([-sp, cp, zero], axis=-1)  # Rz(psi) y: the axis of the theta rotation
    u = np.stack([cp * st, sp * st, ct], axis=-1)  # Rz(psi) Ry(theta) z: the axis of gamma
    w_B = psid[:, None] * z + thetad[:, None] * k + gammad[:, None] * u
    # psidd = 0; d/dt k = psid z x k, d/dt u = (psid z + thetad k) x u = du/dpsi psid +
    # du/dtheta thetad.
    dk = psid[:, None] * np.stack([-cp, -sp, zero], axis=-1)
    du = (psid[:, None] * np.stack([-sp * st, cp * st, zero], axis=-1)
          + thetad[:, None] * np.stack([cp * ct, sp * ct, -st], axis=-1))
    alpha_B = thetadd[:, None] * k + thetad[:, None] * dk + gammadd[:, None] * u + gammad[:, None] * du

    def in_W(v):
        return (R_WB @ v[:, :, None])[:, :, 0]

    return PathSamples(
        R=R_WB @ _zyz(psi, theta, gamma),
        p=p_WB + in_W(q[:, :3]),
        V=np.concatenate([in_W(w_B), in_W(qd[:, :3])], axis=1),
        A=np.concatenate([in_W(alpha_B), in_W(qdd[:, :3])], axis=1),
    )
