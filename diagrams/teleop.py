"""Teleoperation: the arm follows a target the user moves with Meshcat's pose sliders."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.visualization import MeshcatPoseSliders

from rmfc.scenario import Scenario, require_free_space, set_point_pose
from rmfc.systems.teleop.teleop_panel import ERROR_SLIDER, TeleopPanel
from rmfc.systems.teleop.reachable_target import ReachableTarget
from rmfc.diagrams.controller_ports import TRAJECTORY_INPUTS, MakeControllerModel
from rmfc.diagrams.rmfc_diagram import AddClosedLoop, CheckScenario

#: How far (m, rad) the pose sliders reach from the first set point, and their steps.
SLIDER_RANGE = np.array([np.pi, np.pi, np.pi, 0.5, 0.5, 0.5])
SLIDER_STEP = np.array([0.01, 0.01, 0.01, 0.002, 0.002, 0.002])
#: The sliders' names (MeshcatPoseSliders', without a prefix).
POSE_SLIDERS = ("roll", "pitch", "yaw", "x", "y", "z")
#: s between the target's IK solves.
IK_PERIOD = 0.02


def MakeTeleopDiagram(scenario: Scenario, meshcat) -> Diagram:
    """The scenario's arm and controller, following Meshcat's pose sliders (free space only).

    Subsystems: ``station`` and ``controller`` (as ``MakeRmfcDiagram``'s), ``sliders``
    (Drake's ``MeshcatPoseSliders``: roll, pitch, yaw, x, y, z of the control point's
    target, from the first set point; keys Q/E, S/W, A/D, J/L, K/I, U/O), ``target``
    (``ReachableTarget``: the set point, held at the last reachable one) and ``panel``
    (``TeleopPanel``: the live error and the held target in the page). Outputs:
    ``plant_state``, ``X_WC_desired``, ``target_held``.
    """
    require_free_space(scenario, "rmfc teleop")
    CheckScenario(scenario)
    for name in set(meshcat.GetSliderNames()) & {*POSE_SLIDERS, ERROR_SLIDER}:  # a page used before
        meshcat.DeleteSlider(name)
    model = MakeControllerModel(scenario)
    X_WC0 = set_point_pose(scenario, 0)
    builder = DiagramBuilder()
    station, controller = AddClosedLoop(builder, scenario, meshcat)
    initial = np.concatenate([X_WC0.rotation().ToRollPitchYaw().vector(), X_WC0.translation()])
    sliders = builder.AddNamedSystem("sliders", MeshcatPoseSliders(
        meshcat, initial_pose=X_WC0, lower_limit=initial - SLIDER_RANGE, upper_limit=initial + SLIDER_RANGE,
        step=SLIDER_STEP,
    ))
    target = builder.AddNamedSystem(
        "target", ReachableTarget(model.arm.plant, model.arm.control_point, model.q0, X_WC0,
                                  scenario.sensor.period, IK_PERIOD)
    )
    plant = station.GetSubsystemByName("plant")
    panel = builder.AddNamedSystem("panel", TeleopPanel(meshcat, plant, plant.GetFrameByName("control_point")))
    builder.Connect(sliders.get_output_port(), target.GetInputPort("X_WC_requested"))
    for name in TRAJECTORY_INPUTS:
        builder.Connect(target.GetOutputPort(name), controller.GetInputPort(name))
    builder.Connect(station.GetOutputPort("state"), panel.GetInputPort("plant_state"))
    builder.Connect(target.GetOutputPort("X_WC_desired"), panel.GetInputPort("X_WC_desired"))
    builder.Connect(target.GetOutputPort("target_held"), panel.GetInputPort("target_held"))
    builder.ExportOutput(station.GetOutputPort("state"), "plant_state")
    builder.ExportOutput(target.GetOutputPort("X_WC_desired"), "X_WC_desired")
    builder.ExportOutput(target.GetOutputPort("target_held"), "target_held")
    diagram = builder.Build()
    diagram.set_name(f"teleop_{scenario.name}")
    return diagram
