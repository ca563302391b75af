"""``rmfc robot``'s tick: the station's plant stepped alone with the station's
samples taken, and the driver's tick called, directly at their instants (``DirectRobot``),
or the whole robot Diagram under a Simulator (``SimulatorRobot``, the reference the direct
loop is tested against).

Both advance to an instant, follow a command from then on, and encode the status and the
wrench of that instant; ``output`` reads the driver's counts, hold and stop."""

from __future__ import annotations

import collections

import numpy as np
from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from rmfc.diagrams.lcm_wire import TickOffsets
from rmfc.diagrams.over_lcm import MakeLcmRobot, MakeRobotPlant, MakeRobotStation, RobotDriverTick
from rmfc.diagrams.signal_log import SIGNALS_LOG
from rmfc.scenario import Scenario
from rmfc.systems.lcm.arm_status_sender import sample_utime, status_message
from rmfc.systems.lcm.driver_steps import saturate, success_rate
from rmfc.systems.lcm.force_torque_sender import wrench_message
from rmfc.systems.sensors.physical_wrist_sensor import PhysicalWristSensor

#: The driver's outputs ``output`` reads, as ``MakeLcmRobot`` exports them.
DRIVER_OUTPUTS = ("timeouts", "clamped_ticks", "holding", "hold_since", "stop")


class SimulatorRobot:
    """``MakeLcmRobot``'s Diagram under a Simulator: its watchdog takes the command fixed
    on its input, its senders encode the messages."""

    name = "simulator"

    def __init__(self, scenario: Scenario, timeout: float, protocol: str):
        self.diagram = MakeLcmRobot(scenario, timeout, protocol=protocol)
        self._simulator = Simulator(self.diagram)
        self.context = self._simulator.get_mutable_context()
        self.n = self.diagram.GetSubsystemByName("station").GetInputPort("actuation").size()
        self._command = self.diagram.GetInputPort("lcmt_panda_command")
        self.follow(lcmt_panda_command().encode())  # none yet: the driver holds the start
        self._ports = {name: self.diagram.GetOutputPort(name)
                       for name in ("lcmt_panda_status", "lcmt_force_torque") + DRIVER_OUTPUTS}
        self._simulator.Initialize()

    def follow(self, data: bytes) -> None:
        """The driver takes the encoded command ``data`` at its ticks from now on."""
        self._command.FixValue(self.context, AbstractValue.Make(data))

    def advance_to(self, t: float) -> None:
        self._simulator.AdvanceTo(t)

    def status(self) -> bytes:
        return self._ports["lcmt_panda_status"].Eval(self.context)

    def wrench(self) -> bytes:
        return self._ports["lcmt_force_torque"].Eval(self.context)

    def output(self, name: str):
        """The driver's output ``name`` (one of ``DRIVER_OUTPUTS``) now."""
        return self._ports[name].Eval(self.context)


class DirectRobot:
    """The driver's tick (``RobotDriverTick``) called at the instants the Simulator runs
    ``MakeLcmRobot``'s watchdog at (k dS plus its offset), with the same state, on the
    station's samples; its torque acts until the next. The station is ``PlantStation``
    (its plant stepped alone, the samples taken in Python) when it can be,
    else (a paper sensor, an actuation delay) ``SimulatedStation``, the whole station
    Diagram under a Simulator, as before. The messages are encoded as the
    senders do. Its numbers, and its logs, are those of ``SimulatorRobot``
    (tests/app/test_robot_loop.py). ``diagram`` and ``context`` hold the run's logs.
    """

    name = "direct"

    def __init__(self, scenario: Scenario, timeout: float, protocol: str):
        self.diagram = MakeRobotStation(scenario)
        self.context = self.diagram.CreateDefaultContext()
        station = self.diagram.GetSubsystemByName("station")
        self.n = station.GetInputPort("actuation").size()
        self._tick = RobotDriverTick(scenario, station.GetSubsystemByName("plant"), timeout, protocol=protocol)
        self._state = self._tick.initial()
        self._franka = protocol == "franka"  # the status reports the torques without gravity
        self._period, self._offset, self._k = scenario.sensor.period, TickOffsets(scenario)[1], 0
        self._next = self._offset  # the driver's next instant, as Drake computes it: offset + k period
        if PlantStation.covers(scenario, self.diagram):
            self.station = PlantStation(scenario, self.diagram, self.context, self._tick.limits, self._state.actuation)
        else:
            self.station = SimulatedStation(scenario, self.diagram, self.context, self._state.actuation)
        self.follow(lcmt_panda_command().encode())

    def follow(self, data: bytes) -> None:
        self._command = lcmt_panda_command.decode(data)

    def advance_to(self, t: float) -> None:
        """Advances to ``t``, the driver ticking at each of its instants on the way."""
        while self._next <= t:
            self.station.advance_to(self._next)
            self._drive(self._next)
            self._k += 1
            self._next = self._offset + self._k * self._period
        self.station.advance_to(t)

    def _drive(self, t: float) -> None:
        station = self.station
        self._state = self._tick(self._state, self._command, station.estimated_state(), station.wrist_wrench(), t)
        station.actuate(self._state.actuation)

    def status(self) -> bytes:
        station, state = self.station, self._state
        x, torque = station.estimated_state(), station.actuation_reported()
        # as MakeLcmRobot's torque_desired over Drake's Franka protocol: the Adder's sum of the negated gravity
        desired = torque + -self._tick.gravity(x[:len(x) // 2]) if self._franka else torque
        return status_message(station.stamp("state_time"), x, torque, desired, int(state.robot_mode[0]),
                              success_rate(state.taken))

    def wrench(self) -> bytes:
        return wrench_message(self.station.stamp("wrench_time"), self.station.wrist_wrench())

    def output(self, name: str):
        return getattr(self._state, name)


class SimulatedStation:
    """``MakeRobotStation``'s Diagram (``diagram``, in ``context``) under a Simulator, the
    torque fixed on its ``actuation``: every station the robot runs (any sensor model,
    fault or delay), its loggers logging in ``context``."""

    def __init__(self, scenario: Scenario, diagram, context, actuation):
        self._simulator = Simulator(diagram, context)
        self._context = context
        self._period = scenario.sensor.period
        self._ports = {port.get_name(): port for port in map(diagram.get_output_port,
                                                              range(diagram.num_output_ports()))}
        self._delayed = "state_time" in self._ports  # the stamps are then the samples' own
        self._actuation = diagram.GetInputPort("actuation")
        self.actuate(actuation)
        self._simulator.Initialize()

    def advance_to(self, t: float) -> None:
        self._simulator.AdvanceTo(t)

    def actuate(self, tau) -> None:
        """``tau`` is the driver's torque from now on."""
        self._actuation.FixValue(self._context, tau)

    def estimated_state(self):
        return self._ports["estimated_state"].Eval(self._context)

    def wrist_wrench(self):
        return self._ports["wrist_wrench"].Eval(self._context)

    def actuation_reported(self):
        return self._ports["actuation_reported"].Eval(self._context)

    def stamp(self, name: str) -> int:
        """A sample's stamp (us), as ``sample_stamp`` gives the senders."""
        if self._delayed:
            return round(self._ports[name].Eval(self._context)[0] * 1e6)
        return sample_utime(self._context.get_time(), self._period)


class PlantStation:
    """``MakeRobotStation``'s numbers with its plant alone (``MakeRobotPlant``), stepped
    one step at a time as the Simulator steps it, without one (``_step``). The events of
    the instants before the time advanced to run in Drake's order: the plant's steps at n h,
    and at each sample instant k dS the station's loggers before the plant's step there
    and its samplers after it. The samples are taken in Python with the
    station's own steps: the encoders' [q; v], the physical wrist sensor's reading and
    faults (``PhysicalWristSensor.sample``), the applied torque; the loggers' rows go into
    the logs of ``diagram`` (in ``context``, never simulated) as its loggers log them. A
    delay of d ticks hands on sample k - d from each tick on, as ``TickDelay`` does (its
    initial value before); the stamps are the station's ``state_time`` and
    ``wrench_time`` at that time. The plant gets the driver's torque clamped to the
    limits, as the station's saturation does.
    """

    @staticmethod
    def covers(scenario: Scenario, diagram) -> bool:
        """Whether the station of ``diagram`` (``MakeRobotStation``'s) has only what this one takes."""
        sensor = diagram.GetSubsystemByName("station").GetSubsystemByName("wrist_sensor")
        return isinstance(sensor, PhysicalWristSensor) and not scenario.delays.actuation_ticks

    def __init__(self, scenario: Scenario, diagram, context, limits, actuation):
        station = diagram.GetSubsystemByName("station")
        self._sensor = station.GetSubsystemByName("wrist_sensor")
        self._limits, self._period, self._time_step = limits, scenario.sensor.period, scenario.plant.time_step
        plant_diagram = MakeRobotPlant(scenario)
        self._root = plant_diagram.CreateDefaultContext()
        self._plant = plant = plant_diagram.GetSubsystemByName("plant")
        self._plant_context = plant.GetMyMutableContextFromRoot(self._root)
        self._n, self._time = 0, 0.0  # the plant's next step's index; the time advanced to
        self._step_reactions = None  # the reactions of the last step before the next sample
        self._plant_state, self._reactions = plant.get_state_output_port(), plant.get_reaction_forces_output_port()
        self._station, self._context = diagram, context
        self._logs = [diagram.GetSubsystemByName(name).FindMutableLog(context) for name in ("state_log", SIGNALS_LOG)]
        self._k = 0  # the next sample instant's
        # signals_log's row, in _LogRobot's order: the driver's actuation, then
        # LOGGED_STATION_OUTPUTS (actuation_applied, sensor_dropouts)
        self._row = np.empty(2 * len(actuation) + 1)
        self._dropouts = 0.0
        sensor_context = self._sensor.GetMyContextFromRoot(context)
        self._reading = self._sensor.GetOutputPort("F_S_measured").Eval(sensor_context)
        delays = scenario.delays
        self._delayed = bool(delays.state_ticks or delays.wrench_ticks)
        diagram.GetInputPort("actuation").FixValue(context, actuation)  # for the initial values below
        # each channel's samples, the one handed on first; before the first, the delay's initial value
        self._samples = {
            name: collections.deque([diagram.GetOutputPort(name).Eval(context)] * ticks, maxlen=ticks + 1)
            for name, ticks in (("estimated_state", delays.state_ticks), ("wrist_wrench", delays.wrench_ticks),
                                ("actuation_reported", delays.state_ticks))
        }
        self._actuation = plant.get_actuation_input_port().FixValue(self._plant_context, actuation)
        self.actuate(actuation)
        plant_diagram.ExecuteInitializationEvents(self._root)  # as Simulator.Initialize

    def advance_to(self, t: float) -> None:
        """To ``t``, running the events of the instants before it as the Simulator's
        ``AdvanceTo(t)`` does (those at ``t`` wait), at Drake's instants (offset 0 plus
        n periods): at an instant of both, the loggers log before the plant's step (a
        publish, at the end of the Simulator's step to it), and the samplers sample after
        it (the plant's step is an unrestricted update, which runs before discrete updates)."""
        while True:
            t_step, t_sample = self._n * self._time_step, self._k * self._period
            if min(t_step, t_sample) >= t:
                break
            if t_sample <= t_step:
                self._log(t_sample, self._plant_state.Eval(self._plant_context))
            if t_step <= t_sample:
                self._step(t_step)
            if t_sample <= t_step:
                self._sample(t_sample)
                self._k += 1
        self._time = t

    def _step(self, t: float) -> None:
        """The plant's step at ``t``, as the Simulator takes it (its periodic discrete update,
        the state updated at its instant). The last step before a sample instant gives the
        reactions the sample reads: those of its own state and torque, which the station's
        sampled port reports after it (the plant's ports here are live)."""
        context = self._plant_context
        if self._k * self._period < (self._n + 1) * self._time_step:
            self._step_reactions = self._reactions.Eval(context)
        self._root.SetTime(t)
        context.SetDiscreteState(self._plant.EvalUniquePeriodicDiscreteUpdate(context))
        self._n += 1

    def _sample(self, t: float) -> None:
        x = self._plant_state.Eval(self._plant_context)
        self._reading, dropped = self._sensor.sample(self._step_reactions, self._reading, t)
        self._dropouts += dropped
        for name, value in (("estimated_state", x), ("wrist_wrench", self._reading),
                            ("actuation_reported", self._applied)):
            self._samples[name].append(value)

    def _log(self, t: float, x) -> None:
        """The loggers' rows of k dS: they log before the samplers run."""
        row, n = self._row, len(self._tau)
        row[:n], row[n:-1], row[-1] = self._tau, self._applied, self._dropouts
        self._logs[0].AddData(t, x)
        self._logs[1].AddData(t, row)

    def actuate(self, tau) -> None:
        """``tau`` is the driver's torque from now on; the plant gets it clamped."""
        self._tau, self._applied = tau, saturate(tau, self._limits)
        self._actuation.GetMutableData().get_mutable_value().SetFromVector(self._applied)

    def estimated_state(self):
        return self._samples["estimated_state"][0]

    def wrist_wrench(self):
        return self._samples["wrist_wrench"][0]

    def actuation_reported(self):
        """With a delayed state, the torque sampled with it; else the torque applied now."""
        return self._samples["actuation_reported"][0] if self._delayed else self._applied

    def stamp(self, name: str) -> int:
        t = self._time
        if not self._delayed:
            return sample_utime(t, self._period)
        self._context.SetTime(t)
        return round(self._station.GetOutputPort(name).Eval(self._context)[0] * 1e6)
