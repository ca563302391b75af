"""The contact section: a surface in the station, and the force task on it.

``contact: !NoContact {}`` (the default) is free space, as the paper's runs. ``contact:
!Surface {...}`` puts a box in the world, a probe sphere on the hand at the control point
C, and replaces the Paul path by the phases of a force task on the surface's top face
(docs/contact.md): a guarded approach, a ramp to the commanded force, a slide along the
face holding it, a ramp down and a lift off.

Each kind is a contact task, in the module of its blocks, with the same methods (what it
adds to the plant, the station, the controller and the loop, and its checks):
``NoContact`` (``rmfc.systems.stages.paul_trajectory_source``) adds nothing,
``Surface`` (``rmfc.systems.contact.surface``) the face and its force task. A kind is
registered by its name in the Union below.
"""

from typing import Union

from rmfc.systems.contact.surface import MAX_EXTENT, MAX_FORCE, Surface  # noqa: F401
from rmfc.systems.stages.paul_trajectory_source import NoContact

#: The contact section: one of these, chosen by its YAML tag (untagged: NoContact).
ContactConfig = Union[NoContact, Surface]
