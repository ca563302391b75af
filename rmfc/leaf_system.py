"""The base of rmfc's Python systems: pydrake's LeafSystem, without a cost at every step."""

from __future__ import annotations

from pydrake.systems.framework import LeafSystem as _DrakeLeafSystem


class LeafSystem(_DrakeLeafSystem):
    """pydrake's ``LeafSystem``, for subclassing exactly as it is.

    After every unrestricted update (a discrete MultibodyPlant makes one at each of its
    steps) the simulator asks each system for its witness functions. For a Python
    system, pybind11 then looks for a Python override of ``DoGetWitnessFunctions`` by
    name, fails, and formats an AttributeError: about 3 us per system per simulated ms
    here. It remembers "not overridden" only when the name resolves to a C++ function,
    so this class names one (System's own ``GetWitnessFunctions``): the lookup then
    happens once per class. A subclass that has witness functions overrides
    ``DoGetWitnessFunctions`` as usual.
    """

    # Only where pydrake is built on pybind11 (drake 1.51; its methods are
    # "instancemethod"s). nanobind, under drake 1.58, remembers a missed lookup itself (a
    # no-op Python output there costs 3.4 us per simulated ms, as here with this line),
    # and would take the name given here for an override that calls itself.
    if type(_DrakeLeafSystem.GetWitnessFunctions).__name__ == "instancemethod":
        DoGetWitnessFunctions = _DrakeLeafSystem.GetWitnessFunctions
