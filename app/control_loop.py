"""``rmfc control``'s tick: the fused tick's steps called directly at the Simulator's
instants (``DirectLoop``), or the controller Diagram under a Simulator (``SimulatorLoop``)
when the direct loop has no schedule for one of its blocks."""

from __future__ import annotations

from typing import Optional

import numpy as np
from drake import lcmt_force_torque
from pydrake.common.value import AbstractValue
from pydrake.systems.analysis import Simulator

from rmfc.diagrams.over_lcm import StartBumpless
from rmfc.diagrams.trajectory import MakePath
from rmfc.systems.baselines.fused_baseline_tick import FusedBaselineTick
from rmfc.systems.lcm.joint_gravity import gravity_torque
from rmfc.systems.lcm.force_torque_sender import decode_wrench
from rmfc.systems.lcm.torque_command_sender import torque_command
from rmfc.systems.robust.delay_tolerant_estimator import InFlightCompareAdd
from rmfc.systems.robust.load_matched_estimator import LoadMatchedCompareAdd
from rmfc.systems.stages.force_convergent_estimator import ForceCompareAdd

#: Events that fall at one instant run in this order, which gives what the Simulator's
#: simultaneous updates give: the path's sample is an unrestricted update, which Drake
#: applies before the discrete ones; of those, each reads the state before the instant, so
#: each runs before any that writes what it reads (the compare-add reads F_mw and the
#: aligned sample, z's update the servo's errors).
PATH, COMPARE_ADD, INTEGRATE, FILE, SERVO = range(5)


def direct_refusal(diagram) -> Optional[str]:
    """Why ``DirectLoop`` cannot run ``MakeLcmController``'s ``diagram``, or None: it
    schedules the fused tick's servo (and its integral), compare-adds (against the wrench
    in flight too, with the aligner), skipped stale samples and path, and no block of
    other instants or state (a tare, an online estimate, a force task, the open loop, a
    baseline's fused tick)."""
    controller = diagram.GetSubsystemByName("controller")
    if not controller.HasSubsystemNamed("fused_tick"):
        return "the stage Diagram"
    fused = controller.GetSubsystemByName("fused_tick")
    if isinstance(fused, FusedBaselineTick):  # a baseline's step, whose instants it has no schedule for
        return f"a baseline's fused tick ({type(fused.step).__name__})"
    tick = fused.tick
    extras = {"tare": tick.tare, "online": tick.online, "force_task": tick.force_task}
    named = [name for name, step in extras.items() if step is not None]
    compare_add = type(tick.compare_add)
    if compare_add not in ((InFlightCompareAdd,) if tick.in_flight else (ForceCompareAdd, LoadMatchedCompareAdd)):
        named.append(f"the compare-add {compare_add.__name__}")
    return f"the fused tick with {', '.join(named)}" if named else None


def MakeControlLoop(diagram, scenario, arm, bus, channels, franka: bool):
    """The loop for ``MakeLcmController``'s ``diagram``: ``DirectLoop`` when
    ``direct_refusal`` has nothing against it, else ``SimulatorLoop``, its ``why`` set."""
    _warm_up(diagram)  # the steps are the fused tick's: warmed up for either loop
    why = direct_refusal(diagram)
    if why is None:
        return DirectLoop(diagram, scenario, arm, bus, channels.wrench, franka)
    return SimulatorLoop(diagram, arm, why)


class SimulatorLoop:
    """The controller Diagram under a Simulator: each command advances it to the status's
    stamp plus dS/2 and evaluates its ``lcmt_panda_command``. Its LCM subscribers read the
    bus themselves. ``arm`` is the controller's model (``ArmPlant``), ``why`` what keeps
    the direct loop from running it."""

    name = "simulator"

    def __init__(self, diagram, arm, why: Optional[str] = None):
        self._diagram, self._arm, self.why = diagram, arm, why
        self._port = diagram.GetOutputPort("lcmt_panda_command")
        self._simulator = Simulator(diagram)
        self._context = self._simulator.get_mutable_context()
        self._half_dS_us = None

    def start(self, s0_us: int, dS_us: int, q, tau) -> None:
        """Starts the path at s0 (us), dS (us) a sensor tick, with the estimator's F_aw of
        the whole torques ``tau`` the robot applies at ``q`` (``StartBumpless``)."""
        self._half_dS_us = dS_us / 2
        self._context.SetTime(s0_us * 1e-6)
        trajectory = self._diagram.GetSubsystemByName("trajectory")
        trajectory.SetStartTime(trajectory.GetMyMutableContextFromRoot(self._context), s0_us * 1e-6)
        StartBumpless(self._arm, self._diagram, self._context, q, tau)
        self._simulator.Initialize()

    def command(self, stamp_us: int, status) -> bytes:
        """The encoded command that answers the status of ``stamp_us`` (read from the bus)."""
        self._simulator.AdvanceTo((stamp_us + self._half_dS_us) * 1e-6)
        return self._port.Eval(self._context)


class DirectLoop:
    """The fused tick's steps (``RmfcTick``), run without a framework at the instants the
    Simulator runs ``FusedRmfcTick`` and the path's source at, with the same state: for
    each status, every event after the last one run up to its stamp plus dS/2, then the
    actuation, encoded as ``TorqueCommandSender`` does (with the model's gravity left out
    over Drake's Franka protocol, as ``command_torque``, and added to the reported torques,
    as ``reported_with_gravity``). It reads the status it is handed and the newest wrist
    wrench on ``wrench_channel`` (before one, ``wrench_receiver``'s initial value). The
    path is sampled once, at ``start``, at the source's ticks, with its numbers.

    Args:
        diagram: ``MakeLcmController``'s, with a fused tick ``direct_refusal`` accepts.
        scenario: its scenario; arm: the controller's model (``ArmPlant``).
        bus: the DrakeLcm the wrench arrives on; wrench_channel: its channel.
        franka: whether commands leave out the model's gravity.
    """

    name = "direct"

    def __init__(self, diagram, scenario, arm, bus, wrench_channel: str, franka: bool):
        fused = diagram.GetSubsystemByName("controller").GetSubsystemByName("fused_tick")
        self._diagram, self._fused, self.tick, self._arm = diagram, fused, fused.tick, arm
        self._path, self._path_period = MakePath(scenario), scenario.controller.servo_period
        self._end_s = self._path.duration + scenario.trajectory.settle_time
        n = arm.plant.num_positions()
        self._n, self._x, self._F_meas = n, np.empty(2 * n), _initial_wrench(diagram)
        self._F0, self._wrench_time = self._F_meas.copy(), 0.0
        self._gravity = (arm.plant, arm.plant.CreateDefaultContext(), arm.plant.MakeActuationMatrix().T) if franka else None
        self._wrench = None  # the newest encoded wrench
        bus.Subscribe(wrench_channel, self._on_wrench)

    def _on_wrench(self, data: bytes) -> None:
        self._wrench = data

    def start(self, s0_us: int, dS_us: int, q, tau) -> None:
        """As ``SimulatorLoop.start``: the path from s0 (us), F_aw of ``tau`` at ``q``,
        and every block's state as the fused tick initializes it."""
        context = self._diagram.CreateDefaultContext()  # for StartBumpless's F_aw only
        StartBumpless(self._arm, self._diagram, context, q, tau)
        self._F_aw = self._fused.GetMyContextFromRoot(context).get_discrete_state(self._fused.applied_state).value().copy()
        self._half_dS_us = dS_us / 2
        self._sample_path(s0_us * 1e-6)
        tick = self.tick
        self._held = 0  # the index of the path's sample held: before its first tick, tick 0's
        self._x_servo = np.array(tick.servo.initial_value, dtype=float)
        integral = getattr(tick.servo_law, "integral", None)
        self._z = None if integral is None else np.array(integral.initial_value, dtype=float)
        self._last = tick.compare_add.initial_last if getattr(tick.compare_add, "skip_stale", False) else None
        if tick.in_flight is not None:
            *self._histories, paired = tick.in_flight[0].initial
            self._aligned = paired[:3]  # (F_raw, x, tau); loop_age is no output here
        self._servo_tick()
        self._next = self._first_events(s0_us * 1e-6)  # the Simulator's: due strictly after s0

    def _sample_path(self, start: float) -> None:
        """The path's samples as the source evaluates them (path time ``period * k -
        start``): at tick 0 (the sample it holds before its first tick) and at every tick
        from s0 that the run can reach, in one call (its cost is mostly per call); each
        pose is made at its servo tick. ``_sample_index`` finds them."""
        period = self._path_period
        self._k0 = round(start / period)
        ticks = np.concatenate([[0], np.arange(self._k0, round((start + self._end_s) / period) + 2)])
        self._samples = self._path.sample(period * ticks - start)

    def _sample_index(self, k: int) -> int:
        return 0 if k == 0 else k - self._k0 + 1

    def _first_events(self, t: float) -> list:
        """[time, kind, k, period, offset] of each periodic event's first instant after ``t``,
        each computed as Drake does (offset + k period)."""
        tick = self.tick
        periodic = [(PATH, self._path_period, 0.0), (SERVO, tick.servo.period, tick.servo.offset)]
        periodic += [(COMPARE_ADD, tick.compare_add.period, offset) for offset in tick.compare_add.offsets]
        if self._z is not None:
            periodic.append((INTEGRATE, tick.servo_law.integral.period, tick.servo_law.integral.offset))
        if tick.in_flight is not None:
            periodic.append((FILE, tick.in_flight[0].period, tick.in_flight[0].offset))
        events = []
        for kind, period, offset in periodic:
            k = 0 if t < offset else int(np.floor((t - offset) / period)) + 1
            events.append([offset + k * period, kind, k, period, offset])
        return events

    def command(self, stamp_us: int, status) -> bytes:
        """The encoded command that answers ``status`` (stamped ``stamp_us`` on the robot's
        clock), with the newest wrench."""
        n, x = self._n, self._x
        x[:n], x[n:] = status.joint_position, status.joint_velocity
        g = None if self._gravity is None else gravity_torque(*self._gravity, x[:n])
        self._stamp_s, self._tau_reported = stamp_us * 1e-6, status.joint_torque_desired
        if self.tick.in_flight is not None:  # read by the aligner only
            self._tau_reported = np.asarray(self._tau_reported) + (0.0 if g is None else g)
        self._read_wrench()
        self._advance_to((stamp_us + self._half_dS_us) * 1e-6)
        tau = self.tick.actuation(x, self._F_aw)
        return torque_command(stamp_us, tau if g is None else tau - g)

    def _read_wrench(self) -> None:
        if self._wrench is None:
            return
        timestamp, wrench = decode_wrench(self._wrench)
        F, self._wrench_time = self._F_meas, timestamp * 1e-6
        F[:] = wrench
        if timestamp == 0 and not F.any():  # an empty message: the receiver's initial value
            F[:] = self._F0

    def _advance_to(self, t: float) -> None:
        """Runs every event due up to ``t``, in time order (by kind at one instant)."""
        events = self._next
        while True:
            event = min(events)  # by time, then kind: lists compare item by item
            if event[0] > t:
                break
            self._run(event)
            event[2] += 1
            event[0] = event[4] + event[2] * event[3]

    def _run(self, event) -> None:
        kind = event[1]
        if kind == PATH:
            self._held = self._sample_index(event[2])
        elif kind == COMPARE_ADD:
            self._compare_add()
        elif kind == INTEGRATE:
            self._z = self.tick.servo_law.integrate(self._z, self._errors[0])
            self._F_mw = self._desired()
        elif kind == FILE:
            *self._histories, paired = self.tick.in_flight[0](
                *self._histories, self._wrench_time, self._F_meas, self._stamp_s, self._x, self._tau_reported, event[0])
            self._aligned = paired[:3]
        else:
            self._x_servo[:] = self._x
            self._servo_tick()

    def _compare_add(self) -> None:
        """``FusedRmfcTick``'s compare-add: on the newest sample, or the aligned one."""
        if self.tick.in_flight is None:
            F, x, tau = self._F_meas, self._x, None
        else:
            F, x, tau = self._aligned
        if self._last is not None:
            if self.tick.compare_add.stale(F, self._last):
                return  # the sensor's held sample: nothing new to compare
            self._last = F.copy()
        F_o = self.tick.observed(x, F)
        self._F_aw = self.tick.next_applied(self._F_aw, self._F_mw, F_o, x, tau)

    def _servo_tick(self) -> None:
        """The errors of the servo's held sample and the path's, and their F_mw."""
        j, samples = self._held, self._samples
        self._errors = self.tick.errors(self._x_servo, samples.pose(j), samples.V[j], samples.A[j])
        self._F_mw = self._desired()

    def _desired(self):
        return self.tick.desired(self._errors, () if self._z is None else (self._z,), self._x_servo, None)


def _initial_wrench(diagram) -> np.ndarray:
    """``wrench_receiver``'s wrench before its first message."""
    receiver = diagram.GetSubsystemByName("wrench_receiver")
    context = receiver.CreateDefaultContext()
    receiver.get_input_port().FixValue(context, AbstractValue.Make(lcmt_force_torque().encode()))
    return receiver.GetOutputPort("wrist_wrench").Eval(context).copy()


def _warm_up(diagram) -> None:
    """A few ticks of a throwaway run: the first ticks pay once for what Python and Drake
    set up (about 10 ms here), and a first command that late makes the robot hold."""
    scratch = Simulator(diagram)
    scratch.AdvanceTo(0.01)
    diagram.GetOutputPort("lcmt_panda_command").Eval(scratch.get_context())
