"""Resolved motion force control on Drake.

The public API; ``docs/algorithm.md`` describes the algorithm, the README its use::

    from rmfc import MakeArmStation, MakeRmfcController, MakeTrajectorySource, load_scenario

Layers, each importing only from those before it: the math (``rmfc.schema``,
``rmfc.spatial``, ``rmfc.paul``, ``rmfc.load``, ``rmfc.ik``, ``rmfc.identify``,
``rmfc.sensor_faults``, ``rmfc.contact_config``, ``rmfc.contact_task``) and the models
(``rmfc.models``, ``rmfc.scenarios``); the systems (``rmfc.systems``, in folders by role,
each block with its config); the scenario's schema (``rmfc.controller_config``, which
gathers each slot's configs, and ``rmfc.scenario``); the builders (``rmfc.diagrams``: the
slot contract ``slots``, what a block is built from ``blocks``, the wiring); the
application (``rmfc.app``: simulate, report, sweep, viewer, the ``rmfc`` command).
"""

from rmfc.scenario import Scenario, load_scenario  # noqa: F401
from rmfc.diagrams import (  # noqa: F401
    MakeArmStation,
    MakeRmfcController,
    MakeRmfcDiagram,
    MakeTrajectorySource,
)
from rmfc.app.simulate import metrics, simulate  # noqa: F401

__all__ = [
    "Scenario", "load_scenario", "MakeArmStation", "MakeRmfcController",
    "MakeTrajectorySource", "MakeRmfcDiagram", "simulate", "metrics",
]
