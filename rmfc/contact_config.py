"""The contact section: a surface in the station, and the force task on it.

``contact: !NoContact {}`` (the default) is free space, as the paper's runs. ``contact:
!Surface {...}`` puts a box in the world, a probe sphere on the hand at the control point
C, and replaces the Paul path by the phases of a force task on the surface's top face
(docs/contact.md): a guarded approach, a ramp to the commanded force, a slide along the
face holding it, a ramp down and a lift off.
"""

import dataclasses
from typing import Union

from rmfc.schema import ByTag, param

MAX_FORCE = 1000.0  # N, of a commanded or a threshold force
MAX_EXTENT = 10.0  # m, of the surface's position and size


@dataclasses.dataclass
class NoContact(ByTag):
    """Free space: nothing to touch (the paper's scenario)."""


@dataclasses.dataclass
class Surface(ByTag):
    """A box whose top face is the task's surface, and the probe and the task on it.

    The surface frame F sits at the centre of the top face: its z is the face's outward
    normal n, its x and y span the face. The controller plans in F as given here; the
    simulated box is tilted by ``tilt`` about F's x (the controller is not told).
    """

    position: list[float] = param([0.80, 0.25, 0.0], "F's origin in W: the centre of the top face", "m", -MAX_EXTENT, MAX_EXTENT, size=3)
    rpy: list[float] = param([0.0, 0.0, 0.0], "F's orientation in W (roll, pitch, yaw); F's z is the face's normal", "rad", size=3)
    size: list[float] = param([0.4, 0.4, 0.05], "the box's extents along F's x, y, z", "m", 0, MAX_EXTENT, size=3, low_open=True)
    tilt: float = param(0.0, "the simulated box's tilt about F's x, unknown to the controller", "rad", -0.5, 0.5)
    friction: float = param(0.3, "Coulomb friction, static = dynamic, probe on face", "", 0, 10)
    stiffness: float = param(2e4, "point-contact stiffness of the face", "N/m", 0, 1e8, low_open=True)
    dissipation: float = param(20.0, "Hunt-Crossley dissipation of the face", "s/m", 0, 1e4)
    probe_radius: float = param(0.01, "the probe sphere's radius; its centre is the control point C", "m", 0, 1.0, low_open=True)
    force: float = param(10.0, "the commanded normal force while sliding", "N", 0, MAX_FORCE, low_open=True)
    threshold: float = param(2.0, "the normal force that ends the guarded approach", "N", 0, MAX_FORCE, low_open=True)
    approach_speed: float = param(0.02, "of C towards the face, and of the lift off", "m/s", 0, 1.0, low_open=True)
    ramp_time: float = param(0.5, "of each force ramp, up and down", "s", 0, 60, low_open=True)
    dwell_time: float = param(0.5, "at the commanded force before and after the slide", "s", 0, 60)
    slide: list[float] = param([0.1, 0.0], "the slide along the face, along F's x and y", "m", -MAX_EXTENT, MAX_EXTENT, size=2)
    slide_speed: float = param(0.05, "the slide's cruise speed", "m/s", 0, 1.0, low_open=True)
    blend: float = param(0.2, "each move's speed-up and slow-down (approach, slide, lift); the approach's guard is armed once it cruises", "s", 0, 60)
    lift: float = param(0.03, "how far C rises off the face at the end", "m", 0, 1.0)
    normal_damping: float = param(400.0, "b: while pressing, the commanded reaction damps C's normal velocity with b m_e (m_e the load's mass)", "1/s", 0, 1e4)
    damping_time: float = param(0.005, "tau_d: while pressing, C's velocity error is damped by its apparent mass over tau_d, after the compare-add", "s", 0, 10, low_open=True)
    push_depth: float = param(0.0, "0: the normal under force control; > 0: an impedance push: no force control, C's target this far into the face, ramped in and out as the force would be (needed by a controller without a force loop: !JtGravity, !JointInverseDynamics)", "m", 0, 0.1)
    lost_below: float = param(0.5, "contact counts as lost while the surface's normal force is below this", "N", 0, MAX_FORCE, low_open=True)
    max_lost_ms: float = param(20.0, "the task misses when contact is lost for longer than this in all, from the end of the force's ramp up to the end of the hold", "ms", 0, 1e6)
    tolerance_N: float = param(1.0, "the task misses when the normal force's RMS error over the slide exceeds this", "N", 0, MAX_FORCE, low_open=True)


#: The contact section: one of these, chosen by its YAML tag (untagged: NoContact).
ContactConfig = Union[NoContact, Surface]
