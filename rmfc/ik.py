"""Inverse kinematics of a frame pose, used only to place the arm at the first set point."""

from __future__ import annotations

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.spatial import rotation_vector


def solve_pose_ik(
    plant, frame, X_WF_target: RigidTransform, q_guess, iterations: int = 100, tol=1e-12,
    clip: bool = True,
):
    """Damped Newton iterations on the plant's kinematics, from ``q_guess``.

    Returns (q, residual) where residual is the norm of the 6-vector pose error
    (rad, m) left at the end; the caller decides what is close enough. With ``clip``
    the iterates stay within the joint limits; without, the caller can measure by how
    much a pose needs to leave them.
    """
    context = plant.CreateDefaultContext()
    lower, upper = plant.GetPositionLowerLimits(), plant.GetPositionUpperLimits()
    if not clip:
        lower, upper = np.full_like(lower, -np.inf), np.full_like(upper, np.inf)
    q = np.clip(np.asarray(q_guess, dtype=float), lower, upper)
    for _ in range(iterations):
        plant.SetPositions(context, q)
        X_WF = frame.CalcPoseInWorld(context)
        error = np.concatenate(
            [
                rotation_vector(X_WF_target.rotation() @ X_WF.rotation().inverse()),
                X_WF_target.translation() - X_WF.translation(),
            ]
        )
        if np.linalg.norm(error) < tol:
            break
        J = plant.CalcJacobianSpatialVelocity(
            context, JacobianWrtVariable.kQDot, frame, np.zeros(3), plant.world_frame(),
            plant.world_frame(),
        )
        step = J.T @ np.linalg.solve(J @ J.T + 1e-10 * np.eye(6), error)
        q = np.clip(q + step, lower, upper)
    return q, float(np.linalg.norm(error))
