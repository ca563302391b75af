"""Spatial-vector algebra shared by the stages (docs/algorithm.md, sections 2-4).

Convention everywhere in code (Drake's): a twist is ``[w; v]`` (angular first), a
wrench is ``[n; f]`` (moment first), both 6-vectors. The paper writes force first; the
only place its order appears is in the prose of the docs.
"""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform, RotationMatrix


def cross(a, b) -> np.ndarray:
    """a x b of two 3-vectors, written out: np.cross costs ~30 us a call, this ~2 us,
    and the stages call it several times per tick."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def skew(p) -> np.ndarray:
    """[p]x, the matrix of p x (.)."""
    return np.array([[0.0, -p[2], p[1]], [p[2], 0.0, -p[0]], [-p[1], p[0], 0.0]])


def motion_transfer_matrix(X_EM: RigidTransform) -> np.ndarray:
    """The 6 x 6 matrix of ``transfer_motion(., X_EM)``; a stage keeps it, to move a
    motion with one product."""
    R_ME = X_EM.rotation().matrix().T
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R_ME
    T[3:, :3] = -R_ME @ skew(X_EM.translation())  # d + delta x p = d - [p]x delta
    return T


def wrench_transfer_matrix(X_SM: RigidTransform) -> np.ndarray:
    """The 6 x 6 matrix of ``transfer_wrench(., X_SM)``."""
    R_SM = X_SM.rotation().matrix()
    T = np.zeros((6, 6))
    T[:3, :3] = T[3:, 3:] = R_SM
    T[:3, 3:] = skew(X_SM.translation()) @ R_SM  # n_S = R n + p x (R f)
    return T


def rotation_vector(R: RotationMatrix) -> np.ndarray:
    """The exact log map of a rotation: axis times angle (rad), in R's frame."""
    angle_axis = R.ToAngleAxis()
    return angle_axis.angle() * angle_axis.axis()


def rotation_angles(R: np.ndarray) -> np.ndarray:
    """The angles (rad, in [0, pi]) of rotation matrices R (k, 3, 3): the norm of each
    one's ``rotation_vector``, from sin and cos together so that small angles keep their
    relative precision."""
    vee = np.stack([R[:, 2, 1] - R[:, 1, 2], R[:, 0, 2] - R[:, 2, 0], R[:, 1, 0] - R[:, 0, 1]], axis=1)
    cos = (np.trace(R, axis1=1, axis2=2) - 1.0) / 2.0
    return np.arctan2(np.linalg.norm(vee, axis=1) / 2.0, cos)


def small_angle_vector(R: RotationMatrix) -> np.ndarray:
    """The paper's eq. 2-3 reading of a near-identity rotation: [R32, R13, R21]."""
    m = R.matrix()
    return np.array([m[2, 1], m[0, 2], m[1, 0]])


def transfer_motion(delta_d: np.ndarray, X_EM: RigidTransform) -> np.ndarray:
    """Moves a small motion or twist ``[delta; d]`` of frame E to frame M.

    Paul's differential transform (the paper's eq. 4, also eqs. 6-7 for twists): the input is
    expressed in E, the result is the motion of M's origin, expressed in M:
    ``delta_M = R_EM^T delta``, ``d_M = R_EM^T (d + delta x p_EM)``.
    """
    return motion_transfer_matrix(X_EM) @ delta_d


def transfer_wrench(F_M: np.ndarray, X_SM: RigidTransform) -> np.ndarray:
    """Moves a wrench ``[n; f]`` about M, expressed in M, to the origin of S in S (eq. 12):
    ``f_S = R_SM f``, ``n_S = R_SM n + p_SM x f_S``."""
    return wrench_transfer_matrix(X_SM) @ F_M


def gravity_holding_map(mass: float, p_SM_S) -> np.ndarray:
    """G (6 x 3) with ``gravity_holding_wrench = G g_S``, g_S gravity expressed in S."""
    return -mass * np.vstack([skew(p_SM_S), np.eye(3)])


def gravity_holding_wrench(
    R_WS: RotationMatrix, p_SM_S: np.ndarray, mass: float, gravity_W: np.ndarray
) -> np.ndarray:
    """The wrench at S, in S, that holds a mass at p_SM_S still against gravity (eq. 16).

    ``f_S = -R_WS^T (m g_W)``, ``n_S = p_SM_S x f_S``: the load's weight as the sensor
    feels it, with the sign of the wrench the arm applies to the load.
    """
    return gravity_holding_map(mass, p_SM_S) @ (np.asarray(gravity_W) @ R_WS.matrix())
