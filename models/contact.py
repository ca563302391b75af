"""The contact scene: a box whose top face is the task's surface, and a probe on the hand."""

from __future__ import annotations

from pydrake.geometry import AddContactMaterial, Box, ProximityProperties, Sphere
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction

# Pale wood for the surface, red for the probe: both apart from the arm's colours.
SURFACE_RGBA = [0.80, 0.70, 0.55, 1.0]
PROBE_RGBA = [0.85, 0.15, 0.10, 1.0]


#: The probe's stiffness against the face's: Drake puts two compliances in series, and
#: a far stiffer probe leaves the face's stiffness (and dissipation) as the contact's.
PROBE_STIFFNESS_RATIO = 1e3


def _contact_properties(config, stiffness: float) -> ProximityProperties:
    """Compliant point contact with the face's friction and dissipation."""
    properties = ProximityProperties()
    friction = CoulombFriction(config.friction, config.friction)
    AddContactMaterial(config.dissipation, stiffness, friction, properties)
    return properties


def AddContactScene(plant, hand_frame, X_SC, X_WF, config) -> None:
    """Adds the box of ``config`` (rmfc.contact_config.Surface) to the world, with its
    top face's frame at ``X_WF`` (the simulated face's), and a probe sphere of
    ``config.probe_radius`` on ``hand_frame`` centred at the control point ``X_SC``.
    The probe is massless: the hand's and the load's mass properties stay as they are.
    Call before ``plant.Finalize()``."""
    size = config.size
    X_WB = X_WF @ RigidTransform([0.0, 0.0, -0.5 * size[2]])  # the box's centre
    box = Box(*size)
    world = plant.world_body()
    plant.RegisterVisualGeometry(world, X_WB, box, "surface_visual", SURFACE_RGBA)
    plant.RegisterCollisionGeometry(world, X_WB, box, "surface_collision", _contact_properties(config, config.stiffness))
    probe = Sphere(config.probe_radius)
    hand = hand_frame.body()
    plant.RegisterVisualGeometry(hand, X_SC, probe, "probe_visual", PROBE_RGBA)
    plant.RegisterCollisionGeometry(hand, X_SC, probe, "probe_collision", _contact_properties(
        config, PROBE_STIFFNESS_RATIO * config.stiffness))
