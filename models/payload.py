"""The paper's payload: a solid cube welded to the hand, sized and placed by the scenario."""

from __future__ import annotations

from pydrake.geometry import Box, ProximityProperties
from pydrake.math import RigidTransform, RollPitchYaw
from pydrake.multibody.tree import SpatialInertia, UnitInertia

# Brushed-steel grey: distinct from the arm's orange and the hand's blue in Meshcat.
CUBE_RGBA = [0.62, 0.64, 0.68, 1.0]


def _inertia(payload) -> SpatialInertia:
    if not payload.inertia:
        e = payload.edge
        return SpatialInertia.SolidBoxWithMass(payload.mass, e, e, e)
    unit = UnitInertia(*(I / payload.mass for I in payload.inertia))
    return SpatialInertia(payload.mass, [0.0, 0.0, 0.0], unit)


def AddCubePayload(plant, hand_frame, payload, model_instance):
    """Adds the cube of ``payload`` (rmfc.scenario.PayloadConfig) welded to ``hand_frame``.

    The cube's centre sits at ``payload.p_SP`` (m) in the hand (sensor) frame S, rotated
    by ``payload.rpy_SP`` (rad); its inertia is a solid cube's unless ``payload.inertia``
    gives principal moments about its centre. Returns the new body. Call before
    ``plant.Finalize()``.
    """
    body = plant.AddRigidBody("payload", model_instance, _inertia(payload))
    shape = Box(payload.edge, payload.edge, payload.edge)
    plant.RegisterVisualGeometry(body, RigidTransform(), shape, "payload_visual", CUBE_RGBA)
    plant.RegisterCollisionGeometry(
        body, RigidTransform(), shape, "payload_collision", ProximityProperties()
    )
    X_SP = RigidTransform(RollPitchYaw(payload.rpy_SP), payload.p_SP)
    plant.WeldFrames(hand_frame, body.body_frame(), X_SP)
    return body
