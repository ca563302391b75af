"""The paper's payload: a solid cube welded to the hand, sized and placed by the scenario."""

from __future__ import annotations

from pydrake.geometry import Box, ProximityProperties
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import SpatialInertia

# Brushed-steel grey: distinct from the arm's orange and the hand's blue in Meshcat.
CUBE_RGBA = [0.62, 0.64, 0.68, 1.0]


def AddCubePayload(plant, hand_frame, mass: float, edge: float, p_SP, rpy_SP, model_instance):
    """Adds a solid cube of ``mass`` (kg) and ``edge`` (m) welded to ``hand_frame``.

    The cube's centre sits at ``p_SP`` (m) in the hand (sensor) frame S, rotated by
    ``rpy_SP`` (rad). Returns the new body. Call before ``plant.Finalize()``.
    """
    body = plant.AddRigidBody(
        "payload", model_instance, SpatialInertia.SolidBoxWithMass(mass, edge, edge, edge)
    )
    shape = Box(edge, edge, edge)
    plant.RegisterVisualGeometry(body, RigidTransform(), shape, "payload_visual", CUBE_RGBA)
    plant.RegisterCollisionGeometry(
        body, RigidTransform(), shape, "payload_collision", ProximityProperties()
    )
    X_SP = RigidTransform(RollPitchYaw(rpy_SP), p_SP)
    plant.WeldFrames(hand_frame, body.body_frame(), X_SP)
    return body
