"""The station: the simulated arm with its encoders, wrist sensor and torque limits."""

from __future__ import annotations

import numpy as np
from pydrake.geometry import MeshcatVisualizer
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.primitives import Saturation

from rmfc.controller_config import SENSOR_MODELS
from rmfc.scenario import Scenario, ScenarioError, validate
from rmfc.sensor_faults import SensorFaults
from rmfc.systems.sensors.sample_stamps import SampleStamps
from rmfc.systems.sensors.tick_delay import TickDelay
from rmfc.systems.sensors.zero_order_sampler import SampleAndHold
from rmfc.diagrams.arm_plant import AddArmPlant, ArmPlant
from rmfc.diagrams.trajectory import InitialPositions


def TorqueLimits(scenario: Scenario, arm: ArmPlant) -> np.ndarray:
    """Each actuator's limit (N m or N): plant.torque_limits, else the model's."""
    plant = arm.plant
    limits = np.asarray(scenario.plant.torque_limits or arm.effort_limits(), dtype=float)
    if len(limits) != plant.num_actuators():
        raise ScenarioError(
            f"plant.torque_limits: needs {plant.num_actuators()} numbers, got {len(limits)}"
        )
    unlimited = [
        plant.get_joint_actuator(i).joint().name()
        for i, limit in zip(plant.GetJointActuatorIndices(), limits) if not np.isfinite(limit)
    ]
    if unlimited:
        raise ScenarioError(
            f"plant.model: {scenario.plant.model}: no effort limit on {', '.join(unlimited)}; "
            "give the model's limits, or plant.torque_limits"
        )
    return limits


def _delayed(builder, name: str, source, ticks: int, period: float, offset: float, initial):
    """``source`` handed on ``ticks`` sensor ticks later (``source`` itself for none)."""
    if ticks == 0:
        return source
    delay = builder.AddNamedSystem(f"{name}_delay", TickDelay(name, source.size(), period, offset, ticks, initial))
    builder.Connect(source, delay.get_input_port())
    return delay.get_output_port()


def _export_reports(builder, scenario: Scenario, applied, tau0) -> None:
    """``actuation_reported`` (the applied torques sampled with the encoders, delayed as
    the state) and the stamps ``state_time`` and ``wrench_time``."""
    dS, h, delays = scenario.sensor.period, scenario.plant.time_step, scenario.delays
    sampler = builder.AddNamedSystem("actuation_sampler", SampleAndHold(dS, tau0))
    builder.Connect(applied, sampler.get_input_port())
    builder.ExportOutput(_delayed(
        builder, "actuation_reported", sampler.get_output_port(), delays.state_ticks, dS, 0.125 * h, tau0
    ), "actuation_reported")
    stamps = builder.AddNamedSystem("sample_stamps", SampleStamps(dS, delays.state_ticks, delays.wrench_ticks, 0.125 * h))
    for name in ("state_time", "wrench_time"):
        builder.ExportOutput(stamps.GetOutputPort(name), name)


def MakeArmStation(scenario: Scenario = None, meshcat=None, reports: bool = False) -> Diagram:
    """The plant side of ``scenario`` (default: the paper's), as a Diagram named ``station``.

    .. pydrake_system::

        name: station
        input_ports:
        - actuation
        output_ports:
        - estimated_state
        - wrist_wrench
        - state
        - actuation_applied
        - actuation_reported (with reports)
        - state_time (with reports)
        - wrench_time (with reports)
        - sensor_dropouts
        - f_W_contact (with contact)
        - query_object

    Subsystems: ``plant`` and ``scene_graph`` (the arm with hand and payload, the
    frames ``control_point`` and the hand's S), ``encoders`` (the plant state sampled
    every dS), ``wrist_sensor`` (the ``sensor.model``, with the scenario's faults,
    sampled every dS) and ``torque_limits`` (a saturation before the plant); with
    ``reports`` (for a controller that reads them: each costs the whole run a little),
    ``actuation_sampler`` (the applied torques sampled with the encoders) and
    ``sample_stamps``. With
    ``delays`` in the scenario, ``actuation_delay``, ``state_delay``,
    ``actuation_reported_delay`` and ``wrench_delay`` (``TickDelay``) hand the
    torques to the plant, and the samples to the controller, that many ticks late.

    Ports:
        actuation: commanded joint torques (n; N m, N for prismatic joints).
        estimated_state: [q; v] as the encoders sampled it (2n).
        wrist_wrench: [moment; force] the arm applies to the hand and load, about S, in
            S (N m, N), as sampled, faults included.
        state: the plant's true [q; v], continuous in time (2n).
        actuation_applied: the actuation after the torque limits, as the plant gets
            it (n).
        actuation_reported: ``actuation_applied`` as sampled at each encoder sample,
            the torques that acted up to it, as a robot reports them with its status
            (``joint_torque_desired``); delayed as ``estimated_state`` is (n).
        state_time, wrench_time: the sample instant (s) of ``estimated_state`` and of
            ``wrist_wrench``, as their messages' stamps say (``SampleStamps``, 1 each).
        sensor_dropouts: the count of wrist-sensor samples lost (1).
        f_W_contact: with ``contact: !Surface``, the force the face pushes the hand
            with, in W (N), sampled every dS (``contact_force``): what no controller
            reads, for the metrics.
        query_object: SceneGraph's, for a visualizer outside the station.

    The default context is the scenario's start: the arm at rest at the first set
    point, the encoders and the sensor already holding that state and its reading.
    With ``meshcat``, a MeshcatVisualizer named ``meshcat_visualizer`` draws the arm
    (and the surface and probe of a contact task), and a ContactVisualizer its contact
    forces.
    """
    scenario = scenario or Scenario()
    validate(scenario)
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, scenario)
    plant = arm.plant
    q0 = InitialPositions(scenario, arm)
    plant.SetDefaultPositions(q0)
    x0 = np.concatenate([q0, np.zeros(plant.num_velocities())])
    dS = scenario.sensor.period

    encoders = builder.AddNamedSystem("encoders", SampleAndHold(dS, x0))
    builder.Connect(plant.get_state_output_port(), encoders.get_input_port())
    F0 = arm.gravity_wrench(arm.load, q0)
    faults = SensorFaults.from_config(scenario.sensor)
    sensor, source = SENSOR_MODELS[scenario.sensor.model]().build(arm, dS, F0, faults)
    sensor = builder.AddNamedSystem("wrist_sensor", sensor)
    builder.Connect(source, sensor.get_input_port())
    limits = TorqueLimits(scenario, arm)
    saturation = builder.AddNamedSystem("torque_limits", Saturation(-limits, limits))
    builder.Connect(saturation.get_output_port(), plant.get_actuation_input_port())
    tau0 = arm.holding_torque(q0)

    # The delays sample after the station's own samples of each instant (an eighth of a
    # plant step) and, for the torques, after the compare-add (three quarters of a
    # step), so that whole ticks are added to the one-process timing and nothing else.
    h, delays = scenario.plant.time_step, scenario.delays
    if delays.actuation_ticks:
        delay = builder.AddNamedSystem("actuation_delay", TickDelay(
            "actuation", plant.num_actuators(), dS, 0.75 * h, delays.actuation_ticks, tau0
        ))
        builder.Connect(delay.get_output_port(), saturation.get_input_port())
        builder.ExportInput(delay.get_input_port(), "actuation")
    else:
        builder.ExportInput(saturation.get_input_port(), "actuation")
    sent = {  # station output -> (the delay's name, the sample, its delay, its initial value)
        "estimated_state": ("state", encoders.get_output_port(), delays.state_ticks, x0),
        "wrist_wrench": ("wrench", sensor.GetOutputPort("F_S_measured"), delays.wrench_ticks, F0),
    }
    for name, (delay, port, ticks, initial) in sent.items():
        builder.ExportOutput(_delayed(builder, delay, port, ticks, dS, 0.125 * h, initial), name)
    builder.ExportOutput(plant.get_state_output_port(), "state")
    builder.ExportOutput(saturation.get_output_port(), "actuation_applied")
    if reports:
        _export_reports(builder, scenario, saturation.get_output_port(), tau0)
    builder.ExportOutput(sensor.GetOutputPort("dropouts"), "sensor_dropouts")
    scenario.contact.add_to_station(builder, plant, arm.sensor_frame.body(), dS)  # a task's f_W_contact
    builder.ExportOutput(arm.scene_graph.get_query_output_port(), "query_object")
    if meshcat is not None:
        visualizer = builder.AddNamedSystem("meshcat_visualizer", MeshcatVisualizer(meshcat))
        builder.Connect(arm.scene_graph.get_query_output_port(), visualizer.GetInputPort("query_object"))
        scenario.contact.add_to_meshcat(builder, plant, meshcat)  # a task's contact forces, as arrows
    station = builder.Build()
    station.set_name("station")
    return station
