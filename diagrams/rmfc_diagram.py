"""The whole simulation: station, trajectory and controller, with named loggers."""

from __future__ import annotations

from typing import Optional

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import LogVectorOutput

from rmfc.scenario import Scenario, ScenarioError, validate
from rmfc.systems.monitoring.meshcat_overlay import MeshcatOverlay
from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams.controller_kit import ControllerKit
from rmfc.diagrams.controller_ports import REPORT_INPUTS, TRAJECTORY_INPUTS, ReadsReports
from rmfc.diagrams.slots import BlockError
from rmfc.diagrams.signal_log import LogSignals
from rmfc.diagrams.station import MakeArmStation, TorqueLimits
from rmfc.diagrams.trajectory import (
    CheckContactForce,
    CheckPathFeasible,
    InitialPositions,
    MakePath,
    MakeTrajectorySource,
)

# The station's outputs logged beside its state, and the controller's when it has them.
LOGGED_STATION_OUTPUTS = ("actuation_applied", "sensor_dropouts")
LOGGED_CONTROLLER_OUTPUTS = ("actuation", "F_S_desired", "F_S_observed", "F_S_applied", "load_mass_com")


def MakeController(scenario: Scenario, blocks: Optional[dict] = None) -> Diagram:
    """The controller Diagram of ``scenario.controller``, which its config builds
    (``build(ControllerKit)``); ``blocks`` only for RMFC. ``controller_tick`` chooses the
    stage Diagram (``MakeRmfcController``, a baseline's blocks: the reference) or the fused
    tick (``MakeFusedRmfcController``, ``ControllerKit.controller``).

    With ``payload.source: identified`` the identification experiment runs here, on the
    simulated arm, before the controller is built from its result: the controller
    itself never sees the simulated plant.
    """
    kind = scenario.controller.kind
    if blocks and kind != "rmfc":
        raise BlockError(f"blocks: only the rmfc controller has stages to swap, not {kind}")
    return scenario.controller.build(ControllerKit(scenario, blocks))


def CheckScenario(scenario: Scenario) -> np.ndarray:
    """Raises ScenarioError for anything MakeRmfcDiagram would refuse, building nothing.

    Checks the scenario's values, the model, that the first set point is reachable,
    that the whole path stays reachable within the joint limits, and the torque
    limits. Returns the start configuration q0 (the arm at the first set point).
    """
    validate(scenario)
    arm = AddArmPlant(DiagramBuilder(), scenario)
    q0 = InitialPositions(scenario, arm)
    _require_invertible_mass_matrix(scenario, arm, q0)
    CheckPathFeasible(scenario, arm, q0)
    limits = TorqueLimits(scenario, arm)
    CheckContactForce(scenario, arm, limits, q0)
    return q0


def _require_invertible_mass_matrix(scenario: Scenario, arm, q0) -> None:
    """The plant (and the full-model baselines) need M(q) > 0: a massless link without
    rotor inertia makes it singular."""
    context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(context, q0)
    eigenvalues = np.linalg.eigvalsh(arm.plant.CalcMassMatrix(context))
    if not eigenvalues[0] > 1e-9 * max(eigenvalues[-1], 1e-300):
        raise ScenarioError(
            f"plant.model: {scenario.plant.model}: the mass matrix is singular at the start pose "
            f"(smallest eigenvalue {eigenvalues[0]:.3g}): a massless link without rotor inertia?"
        )


def _add_overlay(builder, scenario, station, trajectory, controller, meshcat):
    """Triads of C, the commanded path and the force arrows, drawn in Meshcat."""
    plant = station.GetSubsystemByName("plant")
    overlay = builder.AddNamedSystem(
        "meshcat_overlay",
        MeshcatOverlay(
            meshcat, plant, plant.GetBodyByName(scenario.plant.hand_body).body_frame(),
            plant.GetFrameByName("control_point"), MakePath(scenario),
        ),
    )
    builder.Connect(station.GetOutputPort("state"), overlay.GetInputPort("plant_state"))
    builder.Connect(trajectory.GetOutputPort("X_WC_desired"), overlay.GetInputPort("X_WC_desired"))
    for name in ("F_S_desired", "F_S_observed"):  # a controller without them: no arrows
        if controller.HasOutputPort(name):
            builder.Connect(controller.GetOutputPort(name), overlay.GetInputPort(name))


def AddClosedLoop(builder, scenario: Scenario, meshcat=None, blocks: Optional[dict] = None):
    """Adds ``controller`` and ``station`` to ``builder``, the loop between them closed:
    (station, controller). The controller's set points (``TRAJECTORY_INPUTS``) are the
    caller's to connect."""
    controller = builder.AddNamedSystem("controller", MakeController(scenario, blocks))
    reports = ReadsReports(controller)
    station = builder.AddNamedSystem("station", MakeArmStation(scenario, meshcat, reports))
    for name in ("estimated_state", "wrist_wrench", *(REPORT_INPUTS if reports else ())):
        builder.Connect(station.GetOutputPort(name), controller.GetInputPort(name))
    builder.Connect(controller.GetOutputPort("actuation"), station.GetInputPort("actuation"))
    return station, controller


def MakeRmfcDiagram(scenario: Scenario = None, meshcat=None, blocks: Optional[dict] = None) -> Diagram:
    """The named diagram of ``scenario`` (default: the paper's RMFC scenario).

    Subsystems: ``station`` (``MakeArmStation``), ``trajectory``
    (``MakeTrajectorySource``), ``controller`` (``MakeRmfcController`` or a baseline's,
    by ``controller.kind``; ``blocks`` swap RMFC's stages), and loggers every dS:
    ``state_log`` (the true plant state) and ``signals_log`` (``LogSignals``), which
    ``LoggedSignals`` reads by name: the station's ``actuation_applied`` (after the
    torque limits) and ``sensor_dropouts``, and each of the controller's
    ``actuation`` (commanded), ``F_S_desired``, ``F_S_observed``, ``F_S_applied`` and
    ``load_mass_com`` it has. With ``meshcat``: the arm, the control point's triads,
    its path and the force arrows.

    The default context is the paper's start: the arm at rest at the first set point,
    ``F_aw(0) = F_gw``.
    """
    scenario = scenario or Scenario()
    CheckScenario(scenario)
    builder = DiagramBuilder()
    station, controller = AddClosedLoop(builder, scenario, meshcat, blocks)
    trajectory = builder.AddNamedSystem("trajectory", MakeTrajectorySource(scenario))
    for name in TRAJECTORY_INPUTS:
        builder.Connect(trajectory.GetOutputPort(name), controller.GetInputPort(name))
    # a contact task's source reads what the controller reads, and commands the force
    task_logged = scenario.contact.add_to_loop(builder, station, trajectory, controller)

    dS = scenario.sensor.period
    LogVectorOutput(station.GetOutputPort("state"), builder, dS).set_name("state_log")
    LogSignals(builder, [station.GetOutputPort(name) for name in LOGGED_STATION_OUTPUTS] + [
        controller.GetOutputPort(name) for name in LOGGED_CONTROLLER_OUTPUTS if controller.HasOutputPort(name)
    ] + task_logged, dS)
    builder.ExportOutput(station.GetOutputPort("state"), "plant_state")
    builder.ExportOutput(trajectory.GetOutputPort("X_WC_desired"), "X_WC_desired")
    builder.ExportOutput(controller.GetOutputPort("actuation"), "actuation")
    if controller.HasOutputPort("F_S_applied"):
        builder.ExportOutput(controller.GetOutputPort("F_S_applied"), "F_S_applied")
    if meshcat is not None:
        _add_overlay(builder, scenario, station, trajectory, controller, meshcat)
    diagram = builder.Build()
    diagram.set_name(f"rmfc_{scenario.name}")
    return diagram
