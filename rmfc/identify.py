"""Payload identification from the wrist sensor: mass, centre of mass, bias, inertia.

Sign convention (docs/algorithm.md, section 4): ``F_S = [n; f]`` is the wrench **the arm
applies to the load** (everything beyond S), about S's origin, expressed in S, in
Drake's order [moment; force]. Newton-Euler for the load, with ``c = p_SM_S`` its
centre of mass, ``I_S`` its rotational inertia about S's origin (in S), the sensor
frame's angular velocity ``w`` and acceleration ``alpha`` (of S in W), the
acceleration ``a`` of S's origin in W, and gravity ``g``, all expressed in S::

    f = m (a + alpha x c + w x (w x c)) - m g
    n = I_S alpha + w x (I_S w) + m c x (a - g)

The force balance is ``f + m g = m a_M``; the moment balance about the accelerating
point So is ``n + c x m g = I_S alpha + w x I_S w + m c x a``. At rest the arm holds
the load up: ``f = -m g`` (+m|g| upward), as in ``rmfc.spatial.gravity_holding_wrench``.

Both lines are linear in the ten inertial parameters
``phi = [m, m c_x, m c_y, m c_z, Ixx, Ixy, Ixz, Iyy, Iyz, Izz]``, where the I entries
are the entries of the inertia matrix about S's origin in S (Drake's convention:
``Ixy = -sum m x y``). ``F_S = Y(w, alpha, a, g) phi``, plus the sensor's bias ``b``.

Least squares are weighted per row group (moment rows in N m, force rows in N): the
two have different units and noise, so one pooled residual variance would mean
nothing. Each group's variance is estimated from its own residuals
(``rmfc.least_squares``).
"""

from __future__ import annotations

import dataclasses
from typing import Sequence

import numpy as np
from pydrake.math import RotationMatrix
from pydrake.multibody.tree import RotationalInertia, SpatialInertia

from rmfc.least_squares import fit, propagate
from rmfc.load import LoadModel

PARAMETER_NAMES = ("m", "m c_x", "m c_y", "m c_z", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz")
BIAS_NAMES = ("b_nx", "b_ny", "b_nz", "b_fx", "b_fy", "b_fz")
STATIC_NAMES = PARAMETER_NAMES[:4] + BIAS_NAMES
DEFAULT_GRAVITY = (0.0, 0.0, -9.81)


def skew(v) -> np.ndarray:
    """The matrix of ``v x``: ``skew(v) @ u == np.cross(v, u)``."""
    x, y, z = v
    return np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])


def _inertia_map(v) -> np.ndarray:
    """L(v) with ``I v = L(v) @ [Ixx, Ixy, Ixz, Iyy, Iyz, Izz]`` for symmetric I."""
    x, y, z = v
    return np.array([[x, y, z, 0, 0, 0], [0, x, 0, y, z, 0], [0, 0, x, 0, y, z]], float)


def wrench_regressor(w_S, alpha_S, a_S, g_S) -> np.ndarray:
    """Y (6 x 10) with ``F_S = Y @ phi``, the wrench the arm applies to the load.

    Args:
        w_S: angular velocity of S in W, expressed in S (rad/s), shape (3,).
        alpha_S: angular acceleration of S in W, expressed in S (rad/s^2), shape (3,).
        a_S: acceleration of S's origin in W, expressed in S (m/s^2), shape (3,).
        g_S: gravity expressed in S (m/s^2), shape (3,).
    """
    w, alpha = np.asarray(w_S, float), np.asarray(alpha_S, float)
    a_minus_g = np.asarray(a_S, float) - np.asarray(g_S, float)
    Y = np.zeros((6, 10))
    # n = I alpha + w x (I w) + (m c) x (a - g) = L(alpha) I + w^ L(w) I - (a-g)^ (m c)
    Y[:3, 1:4] = -skew(a_minus_g)
    Y[:3, 4:] = _inertia_map(alpha) + skew(w) @ _inertia_map(w)
    # f = m (a - g) + (alpha^ + w^ w^) (m c)
    Y[3:, 0] = a_minus_g
    Y[3:, 1:4] = skew(alpha) + skew(w) @ skew(w)
    return Y


def inertial_parameters(M_SSo_S: SpatialInertia) -> np.ndarray:
    """phi (10) of a spatial inertia about S's origin, expressed in S."""
    m = M_SSo_S.get_mass()
    I = M_SSo_S.CalcRotationalInertia().CopyToFullMatrix3()
    return np.concatenate([[m], m * M_SSo_S.get_com(), _inertia_entries(I)])


def parameters_of_load(load: LoadModel) -> np.ndarray:
    """phi (10) of a LoadModel (principal moments about M, rotated into S, shifted to So)."""
    R_SM = load.X_SM.rotation()
    I_SMcm_S = RotationalInertia(*load.I_M, 0.0, 0.0, 0.0).ReExpress(R_SM)
    return inertial_parameters(
        SpatialInertia.MakeFromCentralInertia(load.mass, load.X_SM.translation(), I_SMcm_S)
    )


def inertia_matrix(phi) -> np.ndarray:
    """The 3 x 3 inertia about S's origin, in S, from phi."""
    xx, xy, xz, yy, yz, zz = phi[4:10]
    return np.array([[xx, xy, xz], [xy, yy, yz], [xz, yz, zz]])


def central_inertia(phi) -> np.ndarray:
    """The 3 x 3 inertia about the centre of mass, in S (parallel-axis theorem)."""
    m, h = phi[0], np.asarray(phi[1:4])
    return inertia_matrix(phi) - (h @ h * np.eye(3) - np.outer(h, h)) / m


def load_of(phi) -> LoadModel | None:
    """The LoadModel of phi, or None if phi is not a physically valid rigid body."""
    m, I_cm = phi[0], central_inertia(phi)
    if not m > 0:
        return None
    moments = np.linalg.eigvalsh(I_cm)
    # A rigid body's principal moments are non-negative and obey the triangle inequality.
    if moments[0] < 0 or moments[2] > moments[0] + moments[1]:
        return None
    I = RotationalInertia(*np.diag(I_cm), I_cm[0, 1], I_cm[0, 2], I_cm[1, 2])
    return LoadModel.from_spatial_inertia(
        SpatialInertia.MakeFromCentralInertia(m, np.asarray(phi[1:4]) / m, I)
    )


def _inertia_entries(I) -> np.ndarray:
    return np.array([I[0, 0], I[0, 1], I[0, 2], I[1, 1], I[1, 2], I[2, 2]])


@dataclasses.dataclass(frozen=True)
class StaticEstimate:
    """Static identification result; every ``*_se`` is one standard error.

    Attributes:
        mass, mass_se: m (kg).
        com, com_se: p_SM_S (m, in S), shape (3,).
        bias, bias_se: the sensor's additive bias [moment; force] (N m, N), shape (6,).
        condition_number: of the regressor with unit-norm columns (unit-free).
        residual_rms: RMS residual of the moment rows (N m) and the force rows (N), (2,).
        covariance: of ``[m, m c, b]`` (10 x 10), in the units of those parameters.
    """

    mass: float
    mass_se: float
    com: np.ndarray
    com_se: np.ndarray
    bias: np.ndarray
    bias_se: np.ndarray
    condition_number: float
    residual_rms: np.ndarray
    covariance: np.ndarray


@dataclasses.dataclass(frozen=True)
class MotionSample:
    """One synchronous sample of the sensor frame's motion and the sensor's reading.

    Attributes:
        R_WS: orientation of S in W (RotationMatrix or 3 x 3).
        w_S, alpha_S: angular velocity and acceleration of S in W, in S (rad/s, rad/s^2).
        a_S: acceleration of S's origin in W, in S (m/s^2), gravity not included.
        F_S: the reading, [moment; force] about S in S (N m, N), shape (6,).
    """

    R_WS: object
    w_S: np.ndarray
    alpha_S: np.ndarray
    a_S: np.ndarray
    F_S: np.ndarray


@dataclasses.dataclass(frozen=True)
class DynamicEstimate:
    """Dynamic identification result; every ``*_se`` is one standard error.

    Attributes:
        phi, phi_se: the ten inertial parameters about S's origin, in S (see module).
        mass, mass_se: m (kg).
        com, com_se: p_SM_S (m, in S), shape (3,).
        bias, bias_se: the sensor's bias [moment; force] (N m, N), shape (6,).
        inertia_com, inertia_com_se: inertia about the centre of mass, in S (kg m^2), 3 x 3.
        load: the principal-axis LoadModel, or None if phi is not physically valid.
        condition_number: of the regressor with unit-norm columns (unit-free).
        residual_rms: RMS residual of the moment rows (N m) and the force rows (N), (2,).
        covariance: of ``[phi, b]`` (16 x 16).
    """

    phi: np.ndarray
    phi_se: np.ndarray
    mass: float
    mass_se: float
    com: np.ndarray
    com_se: np.ndarray
    bias: np.ndarray
    bias_se: np.ndarray
    inertia_com: np.ndarray
    inertia_com_se: np.ndarray
    load: LoadModel | None
    condition_number: float
    residual_rms: np.ndarray
    covariance: np.ndarray


def identify_static(
    R_WS_list: Sequence,
    F_S_list: Sequence,
    gravity_W=DEFAULT_GRAVITY,
    max_condition: float = 1e3,
    direction_tolerance: float = 0.01,
) -> StaticEstimate:
    """Mass, centre of mass and sensor bias from readings of a load held still.

    ``F_S = [g_S x (m c) + b_n; -m g_S + b_f]`` with ``g_S = R_WS^T g_W``: ten unknowns.

    Args:
        R_WS_list: orientation of S in W at each pose (RotationMatrix or 3 x 3).
        F_S_list: the reading at each pose, [moment; force] about S in S (N m, N).
        gravity_W: gravity in W (m/s^2), shape (3,).
        max_condition: refuse a regressor (unit-norm columns) less well conditioned.
        direction_tolerance: angle (rad) below which two gravity directions count as one.

    Raises:
        ValueError: fewer than 3 distinct gravity directions in S, or ill-conditioned.
    """
    g_S = np.array([_matrix(R).T @ np.asarray(gravity_W, float) for R in R_WS_list])
    F = _readings(F_S_list, len(g_S))
    _require_gravity_directions(g_S, direction_tolerance)
    zero = np.zeros(3)
    A = np.vstack(
        [np.hstack([wrench_regressor(zero, zero, zero, g)[:, :4], np.eye(6)]) for g in g_S]
    )
    x, cov, cond, rms = fit(A, F.ravel(), STATIC_NAMES, max_condition)
    com, com_cov = propagate(lambda p: p[1:4] / p[0], x[:4], cov[:4, :4])
    se = np.sqrt(np.diag(cov))
    return StaticEstimate(
        mass=x[0], mass_se=se[0], com=com, com_se=np.sqrt(np.diag(com_cov)),
        bias=x[4:], bias_se=se[4:], condition_number=cond, residual_rms=rms, covariance=cov,
    )


def identify_dynamic(
    samples: Sequence[MotionSample],
    gravity_W=DEFAULT_GRAVITY,
    max_condition: float = 1e3,
) -> DynamicEstimate:
    """All ten inertial parameters and the sensor bias (16 unknowns) from moving data.

    Args:
        samples: MotionSample-like objects (attributes R_WS, w_S, alpha_S, a_S, F_S).
        gravity_W: gravity in W (m/s^2), shape (3,).
        max_condition: refuse a regressor (unit-norm columns) less well conditioned.

    Raises:
        ValueError: the motion does not excite every parameter; the message names them.
    """
    g_W = np.asarray(gravity_W, float)
    rows = [
        np.hstack([wrench_regressor(s.w_S, s.alpha_S, s.a_S, _matrix(s.R_WS).T @ g_W), np.eye(6)])
        for s in samples
    ]
    F = _readings([s.F_S for s in samples], len(rows))
    names = PARAMETER_NAMES + BIAS_NAMES
    x, cov, cond, rms = fit(np.vstack(rows), F.ravel(), names, max_condition)
    phi, se = x[:10], np.sqrt(np.diag(cov))
    com, com_cov = propagate(lambda p: p[1:4] / p[0], phi, cov[:10, :10])
    I_cm, I_cm_cov = propagate(lambda p: central_inertia(p).ravel(), phi, cov[:10, :10])
    return DynamicEstimate(
        phi=phi, phi_se=se[:10], mass=phi[0], mass_se=se[0], com=com,
        com_se=np.sqrt(np.diag(com_cov)), bias=x[10:], bias_se=se[10:],
        inertia_com=I_cm.reshape(3, 3), inertia_com_se=np.sqrt(np.diag(I_cm_cov)).reshape(3, 3),
        load=load_of(phi), condition_number=cond, residual_rms=rms, covariance=cov,
    )


def _matrix(R) -> np.ndarray:
    return R.matrix() if isinstance(R, RotationMatrix) else np.asarray(R, float)


def _readings(F_S_list, count: int) -> np.ndarray:
    F = np.asarray(F_S_list, float)
    if F.shape != (count, 6):
        raise ValueError(f"expected {count} readings of shape (6,), got an array of {F.shape}")
    return F


def _require_gravity_directions(g_S: np.ndarray, tolerance: float) -> None:
    """Refuses pose sets whose gravity, seen from S, takes fewer than 3 directions."""
    u = g_S / np.linalg.norm(g_S, axis=1, keepdims=True)
    distinct = []
    for d in u:
        if all(np.arccos(np.clip(d @ e, -1, 1)) > tolerance for e in distinct):
            distinct.append(d)
    if len(distinct) >= 3:
        return
    # With one direction, -m g_S + b_f cannot split m from b_f, nor g_S x (m c) + b_n
    # split m c from b_n; with two, m c along g_1 - g_2 still hides in b_n.
    why = (
        "the poses differ only by rotations about gravity, so the mass cannot be told "
        "from the force bias, nor the centre of mass from the moment bias"
        if len(distinct) == 1
        else "the centre of mass along the difference of the two directions cannot be "
        "told from the moment bias"
    )
    raise ValueError(
        f"static identification needs at least 3 distinct gravity directions in the "
        f"sensor frame; the {len(g_S)} poses give {len(distinct)} (tolerance "
        f"{tolerance} rad): {why}"
    )
