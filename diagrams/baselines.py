"""The peers' controllers, each a Diagram with RMFC's ports, at the servo rate.

Each kind's config builds its Diagram (``build(kit)``, in the module of its block:
``rmfc.systems.baselines``); these are the builders by name, for a script.
"""

from __future__ import annotations

from pydrake.systems.framework import Diagram

from rmfc.scenario import JointInverseDynamics, JtGravity, Osc, Scenario
from rmfc.diagrams.controller_kit import ControllerKit


def _build(kind, scenario: Scenario) -> Diagram:
    """The ``kind`` controller of ``scenario``, with the keys every kind has from its
    controller section."""
    scenario = scenario or Scenario()
    return kind.like(scenario.controller).build(ControllerKit(scenario))


def MakeOscController(scenario: Scenario = None) -> Diagram:
    """Khatib's operational-space controller on the full model (robosuite's OSC), with
    the ports of ``MakeRmfcController``; its wrist_wrench input is read only by a force
    task's hybrid OSC (``HybridOperationalSpaceController``) and its guard."""
    return _build(Osc, scenario)


def MakeJtGravityController(scenario: Scenario = None) -> Diagram:
    """Jᵀ PD with model gravity (FZI / Franka impedance), with RMFC's ports."""
    return _build(JtGravity, scenario)


def MakeJointInverseDynamicsController(scenario: Scenario = None) -> Diagram:
    """IK of the desired motion to joint references each servo period, then Drake's
    InverseDynamicsController with kp = wn², kd = 2 wn per joint; RMFC's ports."""
    return _build(JointInverseDynamics, scenario)


def ModelKnowledge(scenario: Scenario) -> str:
    """What the controller of ``scenario`` knows and reads of the arm (metrics.json's
    ``model_knowledge``): its kind's declaration, given the contact task."""
    return scenario.controller.model_knowledge(scenario.contact)
