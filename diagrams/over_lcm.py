"""The two sides of a run over LCM: the robot (station and driver) and the controller."""

from __future__ import annotations

import dataclasses

import numpy as np
from drake import lcmt_force_torque, lcmt_panda_status
from pydrake.systems.framework import Diagram, DiagramBuilder
from pydrake.systems.lcm import LcmSubscriberSystem
from pydrake.systems.primitives import LogVectorOutput, PassThrough

from rmfc.scenario import Scenario, ScenarioError, require_free_space
from rmfc.systems.lcm.arm_status_receiver import ArmStatusReceiver
from rmfc.systems.lcm.arm_status_sender import ArmStatusSender
from rmfc.systems.robust.applied_wrench_model import sensor_jacobian, wrench_of_forces
from rmfc.systems.lcm.command_watchdog import CommandWatchdog, ReflexBounds
from rmfc.systems.lcm.driver_steps import DriverTick
from rmfc.systems.stages.force_convergent_estimator import ForceConvergentEstimator
from rmfc.systems.lcm.force_torque_receiver import ForceTorqueReceiver
from rmfc.systems.lcm.force_torque_sender import ForceTorqueSender
from rmfc.systems.lcm.joint_gravity import JointGravity
from rmfc.systems.lcm.torque_command_sender import TorqueCommandSender
from rmfc.diagrams.arm_plant import AddArmPlant
from rmfc.diagrams.controller_ports import TRAJECTORY_INPUTS, MakeControllerModel
from rmfc.diagrams.rmfc_diagram import LOGGED_STATION_OUTPUTS, CheckScenario, MakeController
from rmfc.diagrams.signal_log import LogSignals
from rmfc.diagrams.station import MakeArmStation, TorqueLimits
from rmfc.diagrams.trajectory import InitialPositions, MakeTrajectorySource
from rmfc.diagrams.lcm_wire import (
    COMMAND_TIMEOUT, STAMP_FIELD, Channels, EncodedMessage, HoldGains, TickOffsets, check_protocol, gravity_shifted,
)


def MakeLcmRobot(scenario: Scenario, timeout: float = COMMAND_TIMEOUT, gains: HoldGains = HoldGains(),
                 protocol: str = "rmfc") -> Diagram:
    """The robot side: the station behind a driver, named ``robot`` (free space only).

    .. pydrake_system::

        name: robot
        input_ports:
        - lcmt_panda_command
        output_ports:
        - lcmt_panda_status
        - lcmt_force_torque
        - timeouts
        - clamped_ticks
        - holding
        - hold_since
        - stop

    Subsystems: ``station`` (``MakeArmStation``), ``watchdog`` (``CommandWatchdog``:
    commands older than ``timeout`` s hold the arm with the ``gains`` PD plus
    gravity; the scenario's ``reflexes`` stop it; torques clamped to the limits),
    ``status_sender`` and ``wrench_sender``
    (the encoders' and the wrist sensor's samples as LCM messages), and the loggers
    every dS, as in ``MakeRmfcDiagram``: ``state_log`` and ``signals_log`` with the
    driver's ``actuation`` and the station's ``actuation_applied`` and
    ``sensor_dropouts``. With ``protocol`` ``franka`` the driver adds g(q) to each
    command's torques at each tick, as FCI does, and the status reports the applied
    torques without it as ``joint_torque_desired`` (``gravity``, a ``JointGravity`` of
    the robot's plant, and ``torque_desired``). ``rmfc robot``'s direct loop runs the
    same robot as ``MakeRobotPlant``, the station's samples and one ``RobotDriverTick``
    (``rmfc.app.robot_loop``; ``MakeRobotStation`` where the plant alone cannot be).
    """
    check_protocol(protocol)
    builder = DiagramBuilder()
    station, delayed = _AddRobotStation(builder, scenario)
    plant = station.GetSubsystemByName("plant")
    n = plant.num_positions()
    dS = scenario.sensor.period
    watchdog = builder.AddNamedSystem("watchdog", CommandWatchdog(
        plant, dS, TickOffsets(scenario)[1], **_driver_settings(scenario, plant, timeout, gains, protocol)))
    status = builder.AddNamedSystem("status_sender", ArmStatusSender(n, dS))
    wrench = builder.AddNamedSystem("wrench_sender", ForceTorqueSender(dS))
    builder.Connect(station.GetOutputPort("estimated_state"), watchdog.GetInputPort("estimated_state"))
    builder.Connect(station.GetOutputPort("wrist_wrench"), watchdog.GetInputPort("wrist_wrench"))
    _LogRobot(builder, scenario, station, watchdog.GetOutputPort("actuation"))
    builder.Connect(station.GetOutputPort("estimated_state"), status.GetInputPort("estimated_state"))
    applied = _reported(station, delayed)
    builder.Connect(applied, status.GetInputPort("actuation_applied"))
    for name in ("robot_mode", "command_success_rate"):
        builder.Connect(watchdog.GetOutputPort(name), status.GetInputPort(name))
    builder.Connect(station.GetOutputPort("wrist_wrench"), wrench.GetInputPort("wrist_wrench"))
    for sender, name in ((status, "state_time"), (wrench, "wrench_time")) if delayed else ():
        builder.Connect(station.GetOutputPort(name), sender.GetInputPort(name))
    if protocol == "franka":  # FCI reports tau_J_d, without the gravity it adds itself
        gravity = builder.AddNamedSystem("gravity", JointGravity(plant))
        builder.Connect(station.GetOutputPort("estimated_state"), gravity.get_input_port())
        desired = gravity_shifted(builder, "torque_desired", applied, gravity.get_output_port(), -1.0)
        builder.Connect(desired, status.GetInputPort("actuation_desired"))
    builder.ExportInput(watchdog.GetInputPort("lcmt_panda_command"), "lcmt_panda_command")
    builder.ExportOutput(status.get_output_port(), "lcmt_panda_status")
    builder.ExportOutput(wrench.get_output_port(), "lcmt_force_torque")
    for name in ("timeouts", "clamped_ticks", "holding", "hold_since", "stop"):
        builder.ExportOutput(watchdog.GetOutputPort(name), name)
    robot = builder.Build()
    robot.set_name("robot")
    return robot


def MakeRobotStation(scenario: Scenario) -> Diagram:
    """``MakeLcmRobot``'s station and loggers without its driver and senders, named
    ``robot``: for ``rmfc robot``'s direct loop, which runs the driver's tick
    (``RobotDriverTick``) and encodes the messages itself between the Simulator's steps
    (and whose loggers hold the run's logs when it runs ``MakeRobotPlant`` instead).

    .. pydrake_system::

        name: robot
        input_ports:
        - actuation
        output_ports:
        - estimated_state
        - wrist_wrench
        - actuation_reported
        - state_time (with delays)
        - wrench_time (with delays)

    ``actuation`` is the driver's torque, held between its ticks; ``driver`` passes it on
    under that name (for ``signals_log``). ``actuation_reported`` is what the status
    reports the torques as (the station's ``actuation_reported`` with delays, else
    ``actuation_applied``), and ``state_time`` and ``wrench_time`` the samples' stamps.
    """
    builder = DiagramBuilder()
    station, delayed = _AddRobotStation(builder, scenario)
    inner = DiagramBuilder()  # a Diagram, so that its ports carry the driver's names
    through = inner.AddSystem(PassThrough(station.GetInputPort("actuation").size()))
    inner.ExportInput(through.get_input_port(), "actuation")
    inner.ExportOutput(through.get_output_port(), "actuation")
    driver = builder.AddNamedSystem("driver", inner.Build())
    _LogRobot(builder, scenario, station, driver.GetOutputPort("actuation"))
    builder.ExportInput(driver.GetInputPort("actuation"), "actuation")
    for name in ("estimated_state", "wrist_wrench") + (("state_time", "wrench_time") if delayed else ()):
        builder.ExportOutput(station.GetOutputPort(name), name)
    builder.ExportOutput(_reported(station, delayed), "actuation_reported")
    robot = builder.Build()
    robot.set_name("robot")
    return robot


def MakeRobotPlant(scenario: Scenario) -> Diagram:
    """The robot station's plant (and its scene graph) alone, at the station's start,
    named ``robot_plant``: for ``rmfc robot``'s direct loop, which takes the station's
    samples itself between the plant's steps. Its ``plant`` has its actuation input to fix,
    and live output ports: the loop reads the reactions a sample takes before the step
    whose reactions the station's sampled port reports after it, and steps it with its
    discrete update, without the sampled ports' state copied and its reactions computed
    at every step."""
    require_free_space(scenario, "rmfc robot")
    builder = DiagramBuilder()
    arm = AddArmPlant(builder, scenario, sampled_outputs=False)
    arm.plant.SetDefaultPositions(InitialPositions(scenario, arm))  # as MakeArmStation
    robot = builder.Build()
    robot.set_name("robot_plant")
    return robot


def RobotDriverTick(scenario: Scenario, plant, timeout: float = COMMAND_TIMEOUT, gains: HoldGains = HoldGains(),
                    protocol: str = "rmfc") -> DriverTick:
    """The tick of ``MakeLcmRobot``'s ``watchdog``, on ``plant`` (the robot's)."""
    return DriverTick(plant, scenario.sensor.period, **_driver_settings(scenario, plant, timeout, gains, protocol))


def _AddRobotStation(builder, scenario: Scenario):
    """(the robot's station, whether its samples are delayed); free space only."""
    require_free_space(scenario, "rmfc robot")
    CheckScenario(scenario)
    delayed = any(dataclasses.astuple(scenario.delays))  # the senders then stamp the samples' own instants
    return builder.AddNamedSystem("station", MakeArmStation(scenario, reports=delayed)), delayed


def _reported(station, delayed: bool):
    """The torques a status reports: with a delayed state, those of its instant."""
    return station.GetOutputPort("actuation_reported" if delayed else "actuation_applied")


def _driver_settings(scenario: Scenario, plant, timeout: float, gains: HoldGains, protocol: str) -> dict:
    """The driver's arguments after its plant, period (and offset): ``DriverTick``'s. It
    holds the station's start (its ``plant``'s default positions) until the first command."""
    q0 = plant.GetDefaultPositions()
    n = len(q0)
    return dict(
        timeout=timeout, kp=np.full(n, gains.wn**2), kd=np.full(n, 2 * gains.zeta * gains.wn),
        limits=TorqueLimits(scenario, AddArmPlant(DiagramBuilder(), scenario)), q_start=q0,
        bounds=ReflexBounds(**dataclasses.asdict(scenario.reflexes)),
        adds_gravity=protocol == "franka",  # FCI adds g(q) to the torques it is sent
    )


def _LogRobot(builder, scenario: Scenario, station, actuation) -> None:
    """The driver's ``actuation`` into the station, and the loggers every dS, as in
    ``MakeRmfcDiagram``: ``state_log``, and ``signals_log`` with ``actuation`` and the
    station's ``LOGGED_STATION_OUTPUTS``."""
    dS = scenario.sensor.period
    builder.Connect(actuation, station.GetInputPort("actuation"))
    LogVectorOutput(station.GetOutputPort("state"), builder, dS).set_name("state_log")
    LogSignals(builder, [actuation] + [station.GetOutputPort(name) for name in LOGGED_STATION_OUTPUTS], dS)


def _applied_wrench_state(controller: Diagram):
    """(system, discrete state group) of F_aw in an RMFC controller Diagram, stage or
    fused (``controller_tick``), or None for a controller without one."""
    if controller.HasSubsystemNamed("fused_tick"):  # None with the open loop, which has no F_aw state
        fused = controller.GetSubsystemByName("fused_tick")
        return None if fused.applied_state is None else (fused, fused.applied_state)
    estimator = controller.GetSubsystemByName("estimator") if controller.HasSubsystemNamed("estimator") else None
    return (estimator, 0) if isinstance(estimator, ForceConvergentEstimator) else None


def StartBumpless(arm, diagram: Diagram, context, q, tau) -> bool:
    """Sets the force-convergent estimator's F_aw in ``context`` (of ``MakeLcmController``'s
    ``diagram``, or of ``MakeRmfcDiagram``'s) to the wrench at S that the robot's applied
    torques ``tau`` amount to at ``q`` (``wrench_of_forces`` on ``arm``, the controller's
    model), so that the first command continues what the robot was applying (it held the
    arm against gravity) instead of jumping to the paper's F_gw. Returns False, changing
    nothing, for a controller without an estimator state.
    """
    found = _applied_wrench_state(diagram.GetSubsystemByName("controller"))
    if found is None:
        return False
    system, group = found
    plant_context = arm.plant.CreateDefaultContext()
    arm.plant.SetPositions(plant_context, q)
    J_S = sensor_jacobian(arm.plant, plant_context, arm.sensor_frame)
    F = wrench_of_forces(J_S, arm.plant.MakeActuationMatrix() @ tau)
    system.GetMyMutableContextFromRoot(context).SetDiscreteState(group, F)
    return True


def MakeLcmController(scenario: Scenario, lcm, channels: Channels = Channels(), protocol: str = "rmfc") -> Diagram:
    """The controller side: the controller Diagram on LCM, named ``lcm_controller`` (free
    space only).

    .. pydrake_system::

        name: lcm_controller
        output_ports:
        - lcmt_panda_command

    Subsystems: ``status_subscriber`` and ``wrench_subscriber`` (Drake's
    ``LcmSubscriberSystem`` on ``lcm``, messages kept encoded; the caller handles the
    subscriptions),
    ``status_receiver`` (``ArmStatusReceiver``: ``estimated_state`` and the status's
    stamp), ``wrench_receiver`` (``ForceTorqueReceiver``: ``wrist_wrench``),
    ``trajectory`` (``MakeTrajectorySource``; its start is set to the robot's clock at
    the first command, ``SetStartTime``), ``controller`` (``MakeController``) and
    ``command_sender`` (``TorqueCommandSender``: the torques, stamped with the status
    they answer). The caller publishes ``lcmt_panda_command`` (encoded).

    With ``protocol`` ``franka`` the status's stamp is its ``robot_utime``, and
    ``gravity`` (a ``JointGravity`` of the controller's model) adds the model's g(q) to
    the torques the robot reports (``reported_with_gravity``) and leaves it out of the
    command (``command_torque``), as FCI adds it. The caller sets the command's ``utime``
    to the answered status's, on the driver's wall clock.
    """
    check_protocol(protocol)
    require_free_space(scenario, "rmfc control")
    CheckScenario(scenario)
    if scenario.payload.source == "identified":  # its experiment would run on a simulated arm
        raise ScenarioError(
            "payload.source: identified is not available over LCM: the controller cannot run the "
            "experiment on the robot; run `rmfc identify` and configure payload, or use online"
        )
    model = MakeControllerModel(scenario)
    builder = DiagramBuilder()
    status_sub = builder.AddNamedSystem(
        "status_subscriber", LcmSubscriberSystem(channels.status, EncodedMessage(lcmt_panda_status), lcm)
    )
    wrench_sub = builder.AddNamedSystem(
        "wrench_subscriber", LcmSubscriberSystem(channels.wrench, EncodedMessage(lcmt_force_torque), lcm)
    )
    # Before the first status, the torques that hold the start: FCI's report them without g.
    tau0 = np.zeros(len(model.q0)) if protocol == "franka" else model.arm.holding_torque(model.q0)
    status = builder.AddNamedSystem("status_receiver", ArmStatusReceiver(model.x0, tau0, STAMP_FIELD[protocol]))
    F0 = model.arm.gravity_wrench(model.arm.load, model.q0)
    wrench = builder.AddNamedSystem("wrench_receiver", ForceTorqueReceiver(F0))
    trajectory = builder.AddNamedSystem("trajectory", MakeTrajectorySource(scenario))
    controller = builder.AddNamedSystem("controller", MakeController(scenario))
    sender = builder.AddNamedSystem("command_sender", TorqueCommandSender(len(model.q0)))
    builder.Connect(status_sub.get_output_port(), status.get_input_port())
    builder.Connect(wrench_sub.get_output_port(), wrench.get_input_port())
    builder.Connect(status.GetOutputPort("estimated_state"), controller.GetInputPort("estimated_state"))
    builder.Connect(wrench.GetOutputPort("wrist_wrench"), controller.GetInputPort("wrist_wrench"))
    builder.Connect(wrench.GetOutputPort("wrench_time"), controller.GetInputPort("wrench_time"))
    reported, actuation = status.GetOutputPort("actuation_reported"), controller.GetOutputPort("actuation")
    if protocol == "franka":
        gravity = builder.AddNamedSystem("gravity", JointGravity(model.arm.plant))
        builder.Connect(status.GetOutputPort("estimated_state"), gravity.get_input_port())
        reported = gravity_shifted(builder, "reported_with_gravity", reported, gravity.get_output_port(), 1.0)
        actuation = gravity_shifted(builder, "command_torque", actuation, gravity.get_output_port(), -1.0)
    builder.Connect(reported, controller.GetInputPort("actuation_reported"))
    builder.Connect(status.GetOutputPort("status_time"), controller.GetInputPort("state_time"))
    for name in TRAJECTORY_INPUTS:
        builder.Connect(trajectory.GetOutputPort(name), controller.GetInputPort(name))
    builder.Connect(actuation, sender.GetInputPort("actuation"))
    builder.Connect(status.GetOutputPort("status_time"), sender.GetInputPort("status_time"))
    builder.ExportOutput(sender.get_output_port(), "lcmt_panda_command")
    diagram = builder.Build()
    diagram.set_name("lcm_controller")
    return diagram
