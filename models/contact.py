"""The contact scene: a box whose top face is the task's surface, and a probe on the hand."""

from __future__ import annotations

import math

from pydrake.geometry import (AddCompliantHydroelasticProperties, AddContactMaterial, AddRigidHydroelasticProperties,
                              Box, ProximityProperties, Sphere)
from pydrake.math import RigidTransform
from pydrake.multibody.plant import CoulombFriction

# Pale wood for the surface, red for the probe: both apart from the arm's colours.
SURFACE_RGBA = [0.80, 0.70, 0.55, 1.0]
PROBE_RGBA = [0.85, 0.15, 0.10, 1.0]


#: The probe's stiffness against the face's: Drake puts two compliances in series, and
#: a far stiffer probe leaves the face's stiffness (and dissipation) as the contact's.
PROBE_STIFFNESS_RATIO = 1e3

#: The rigid-hydroelastic probe is a polyhedron inscribed in the sphere; between its
#: vertices a facet of edge h sags h²/(8R) inside it. Measured on Drake 1.51, the force
#: at depth x falls short of the sphere's (E/H) V by about 2.6 sag/x: a sag of 1/50 of
#: the pressed depth (``Surface.pressed_depth``, some 1.2 times the true depth at rest)
#: keeps the force at rest within 5 % of the sphere's.
PROBE_SAG_PER_DEPTH = 1 / 50
#: ... and a probe no finer than R/40. Drake halves the edges until they are below h, each
#: halving four times the triangles, and each step costs some 0.4 µs a triangle, all of
#: them: the box's tetrahedra span the face, so no bounding volume culls one (R/40: 32768
#: triangles, 14 ms a step; R/80: 131072).
FINEST_PROBE_EDGE = 1 / 40


def _contact_properties(config, stiffness: float) -> ProximityProperties:
    """Compliant point contact with the face's friction and dissipation. Hunt–Crossley
    dissipation acts on hydroelastic contact too (the plant's discrete approximation is
    ``lagged``: Drake's Hydroelastic Contact User Guide, hug_dissipation_and_solver)."""
    properties = ProximityProperties()
    friction = CoulombFriction(config.friction, config.friction)
    AddContactMaterial(config.dissipation, stiffness, friction, properties)
    return properties


def probe_resolution_hint(config) -> float:
    """The rigid probe's tessellation (m): facets whose sag is a small part of the depth
    the commanded force presses it to, no finer than ``FINEST_PROBE_EDGE`` of its radius."""
    radius = config.probe_radius
    sag = PROBE_SAG_PER_DEPTH * config.pressed_depth()
    return max(math.sqrt(8 * radius * sag), FINEST_PROBE_EDGE * radius)


def _face_properties(config) -> ProximityProperties:
    """The face's point contact, and with ``model: hydroelastic`` a compliant-hydroelastic
    box of ``hydroelastic_modulus``: its pressure E d / H at depth d below the face, H
    the box's smallest half size (Drake's MakeBoxPressureField). The resolution hint has
    no effect on a Box (hug_properties) but must be positive: its smallest size. No
    hydroelastic margin (Drake's default 0): the pressure is zero on the face itself."""
    properties = _contact_properties(config, config.stiffness)
    if config.model == "hydroelastic":
        AddCompliantHydroelasticProperties(min(config.size), config.hydroelastic_modulus, properties)
    return properties


def _probe_properties(config) -> ProximityProperties:
    """The probe's point contact, and with ``model: hydroelastic`` a rigid-hydroelastic
    sphere. A box-sphere pair needs one of the two compliant (two rigid geometries have no
    contact surface: Drake's user guide, hug_not_yet_implemented); the face is, so the
    probe is rigid: all the compliance is the face's, as in point contact, where the
    probe is PROBE_STIFFNESS_RATIO times stiffer, and a rigid geometry is cheaper than a
    very stiff compliant one (hug_hydro_practice)."""
    properties = _contact_properties(config, PROBE_STIFFNESS_RATIO * config.stiffness)
    if config.model == "hydroelastic":
        AddRigidHydroelasticProperties(probe_resolution_hint(config), properties)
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
    plant.RegisterCollisionGeometry(world, X_WB, box, "surface_collision", _face_properties(config))
    probe = Sphere(config.probe_radius)
    hand = hand_frame.body()
    plant.RegisterVisualGeometry(hand, X_SC, probe, "probe_visual", PROBE_RGBA)
    plant.RegisterCollisionGeometry(hand, X_SC, probe, "probe_collision", _probe_properties(config))
