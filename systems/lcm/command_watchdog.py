"""The robot's driver: stale commands make the arm hold, reflexes stop it, torques are clamped."""

from __future__ import annotations

import dataclasses

import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.systems.lcm.driver_steps import (
    CommandDecoder,
    clamp,
    first_reflex,
    hold_torque,
    hold_transition,
    is_fresh,
    path_clock,
    reflex_readings,
    robot_mode,
    taken_window,
    torque_rate,
)
from rmfc.systems.lcm.joint_gravity import gravity_torque

#: The reflexes, by the code the ``stop`` output gives (0: none).
#: A Panda's own (libfranka's joint velocity, torque rate and Cartesian force reflexes, and
#: its driver's stale commands); the path is the controller's to watch (``rmfc control``).
REFLEXES = ("joint_velocity", "torque_rate", "wrench", "command_silence")

#: How many of the last ticks ``command_success_rate`` is taken over, as FCI's.
SUCCESS_WINDOW = 100


@dataclasses.dataclass(frozen=True)
class ReflexBounds:
    """What the driver stops the arm at (see ``rmfc.scenario.ReflexConfig``)."""

    max_joint_velocity: float  # rad/s (m/s)
    max_torque_rate: float  # N m/s (N/s), |tau_cmd - tau_applied| / period of a fresh command
    max_force: float  # N, |f| the wrist sensor reads
    max_moment: float  # N m, |m| the wrist sensor reads
    hold_time: float  # s, without a fresh command after which a hold becomes a stop


class CommandWatchdog(LeafSystem):
    """What a robot's driver does with the torque commands it receives, every ``period``.

    .. pydrake_system::

        name: CommandWatchdog
        input_ports:
        - lcmt_panda_command
        - estimated_state
        - wrist_wrench
        output_ports:
        - actuation
        - timeouts
        - clamped_ticks
        - holding
        - hold_since
        - stop
        - robot_mode
        - command_success_rate

    At each tick t = k ``period`` + ``offset`` it takes the last command received.

    - **Hold.** A command whose age t - utime exceeds ``timeout`` makes the arm hold the
      position it had when the command went stale, with a joint PD in acceleration
      units through the arm's mass matrix, plus the plant's gravity:
      ``tau = M(q) (kp (q_hold - q) - kd v) + g(q)``, g(q) the torques that hold the
      arm and load still (``-CalcGravityGeneralizedForces``). Through M(q) every joint
      gets the same ``kp`` and ``kd`` in rad/s^2 per rad and per rad/s, whatever its
      inertia and its coupling to the others: a PD on M's diagonal alone is unstable on
      an arm whose distal joints are light and coupled (the Panda's). Each such event
      counts once in ``timeouts``; a fresh command ends the hold. Before the first
      command (none: zero torques in the message) the arm holds ``q_start`` the same
      way, uncounted.
    - **Stop.** Once the first command has come, a reflex past its bound (``bounds``)
      stops the arm: a joint's speed, the wrench the sensor reads, a fresh command
      whose torque, clamped to the limits, jumps faster than ``max_torque_rate`` from
      the torque applied (that command is not applied), or no fresh command for
      ``hold_time``. These are a Panda's own; how far the arm is from its path is the
      controller's to watch. A stop holds where the arm was (where the hold was, if it
      was holding) and is latched: no command is followed again until the driver is
      restarted (a new context), so the arm never resumes into a command that wound up
      meanwhile.

    With ``adds_gravity`` (Franka's FCI, which Drake's Franka protocol sends torques
    without gravity for) a command's torques get g(q) added at each tick, before the
    torque-rate reflex and the clamp.

    The torque is then clamped to ``limits``; a tick with any joint clamped counts in
    ``clamped_ticks``. The torque is held between ticks (``actuation``); the counts,
    the hold and when it began, the path's start, the last fresh command's tick, the
    stop and the last ticks' commands are discrete state. Each step's arithmetic is a
    function of ``rmfc.systems.lcm.driver_steps``; this system reads the ports, calls
    them and writes the state.

    Ports:
        lcmt_panda_command: the last command received, encoded (bytes, as on the
            wire: a ``drake.lcmt_panda_command`` with n torques, ``utime`` in us of the
            robot's clock), or an empty one.
        estimated_state: [q; v] as the encoders sampled it (2n).
        wrist_wrench: [moment; force] the sensor read, about S in S (6; N m, N).
        actuation: joint torques to apply (n; N m, N for prismatic joints).
        timeouts, clamped_ticks: the counts (1 each); holding: 1 while holding (1);
            hold_since: when the last hold began (s; 1).
        stop: [reflex code (1 + index in ``REFLEXES``; 0: none), when it tripped (s), the
            value that tripped it, its bound] (4; the value in the bound's unit: rad/s,
            N m/s, N or N m, s).
        robot_mode: what ``lcmt_panda_status.robot_mode`` reports: kMove while
            following, kIdle while holding, kReflex once stopped (1).
        command_success_rate: the share of the last ``SUCCESS_WINDOW`` ticks that took a
            new command, as FCI's ``control_command_success_rate`` (1; 0 to 1).

    Args:
        plant: the robot's MultibodyPlant, for M(q) and g(q) (with whatever it carries).
        period: tick period (s), the robot's servo rate.
        offset: time (s) of the ticks after each k ``period``: after the command that
            the driver takes at k ``period``, before the plant's next step.
        timeout: oldest command age (s) that is still followed.
        kp: hold stiffness per joint (n; 1/s^2: rad/s^2 per rad, m/s^2 per m).
        kd: hold damping per joint (n; 1/s).
        limits: torque limit per joint (n; N m, N).
        q_start: the pose held before the first command (n; rad, m).
        bounds: the reflexes' bounds (``ReflexBounds``).
        adds_gravity: whether a command's torques lack g(q), which the driver adds.
    """

    def __init__(self, plant, period: float, offset: float, timeout: float,
                 kp, kd, limits, q_start, bounds: ReflexBounds, adds_gravity: bool = False):
        super().__init__()
        self._adds_gravity = adds_gravity
        n = plant.num_velocities()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._B_T = plant.MakeActuationMatrix().T
        self._period, self._timeout, self._bounds = period, timeout, bounds
        self._kp, self._kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        self._limits = np.asarray(limits, dtype=float)
        self._decode = CommandDecoder()
        self._command = self.DeclareAbstractInputPort(
            "lcmt_panda_command", AbstractValue.Make(lcmt_panda_command().encode())
        )
        self._state = self.DeclareVectorInputPort("estimated_state", 2 * n)
        self._wrench = self.DeclareVectorInputPort("wrist_wrench", 6)
        q_start = np.asarray(q_start, dtype=float)
        # Until the first tick, the torque that holds the start at rest.
        self._torque = self.DeclareDiscreteState(BasicVector(self._hold_torque(q_start, np.zeros(n), q_start)))
        self._q_hold = self.DeclareDiscreteState(BasicVector(q_start))
        self._timeouts = self.DeclareDiscreteState(1)
        self._clamped = self.DeclareDiscreteState(1)
        self._holding = self.DeclareDiscreteState(BasicVector([1.0]))
        # [the first command's stamp (s; -1 before it), the last fresh command's tick (s)]
        self._clock = self.DeclareDiscreteState(BasicVector([-1.0, -1.0]))
        self._hold_since = self.DeclareDiscreteState(1)
        self._stop = self.DeclareDiscreteState(4)
        self._mode = self.DeclareDiscreteState(BasicVector([float(lcmt_panda_status.kIdle)]))
        # [utime of the last command taken (-1: none); 1 for each of the last ticks that took a new one]
        self._taken = self.DeclareDiscreteState(BasicVector([-1.0] + [0.0] * SUCCESS_WINDOW))
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._tick)
        self.DeclareStateOutputPort("actuation", self._torque)
        self.DeclareStateOutputPort("timeouts", self._timeouts)
        self.DeclareStateOutputPort("clamped_ticks", self._clamped)
        self.DeclareStateOutputPort("holding", self._holding)
        self.DeclareStateOutputPort("hold_since", self._hold_since)
        self.DeclareStateOutputPort("stop", self._stop)
        self.DeclareStateOutputPort("robot_mode", self._mode)
        self.DeclareVectorOutputPort(
            "command_success_rate", 1,
            lambda context, out: out.SetAtIndex(0, np.mean(context.get_discrete_state(self._taken).get_value()[1:])),
            {self.discrete_state_ticket(self._taken)},
        )

    def _gravity(self, q):
        """g(q), the torques that hold the arm and what it carries still at q (the plant
        context left at q)."""
        return gravity_torque(self._plant, self._plant_context, self._B_T, q)

    def _hold_torque(self, q, v, q_hold):
        g = self._gravity(q)  # first: it leaves the plant context at q, for M(q)
        M = self._plant.CalcMassMatrix(self._plant_context)
        return hold_torque(M, g, self._B_T, q, v, q_hold, self._kp, self._kd)

    def _increment(self, discrete_state, index) -> None:
        count = discrete_state.get_mutable_vector(index)
        count.SetAtIndex(0, count.GetAtIndex(0) + 1)

    def _tick(self, context, discrete_state):
        command = self._decode(self._command.Eval(context))
        x = self._state.Eval(context)
        q, v = x[: len(x) // 2], x[len(x) // 2:]
        t = context.get_time()
        was_holding = context.get_discrete_state(self._holding).GetAtIndex(0) > 0.5
        q_hold = context.get_discrete_state(self._q_hold).get_value().copy()
        start, last_fresh = context.get_discrete_state(self._clock).get_value()
        hold_since = context.get_discrete_state(self._hold_since).GetAtIndex(0)
        stop = context.get_discrete_state(self._stop).get_value().copy()
        received = command.num_joint_torque > 0
        discrete_state.get_mutable_vector(self._taken).SetFromVector(
            taken_window(context.get_discrete_state(self._taken).get_value(), command.utime, received))
        tau_command = np.asarray(command.joint_torque)
        if received and self._adds_gravity:
            tau_command = tau_command + self._gravity(q)
        fresh = received and is_fresh(t, command.utime, self._timeout)
        start, last_fresh = path_clock(start, last_fresh, t, command.utime, received, fresh)
        if stop[0] == 0 and start >= 0:
            applied = context.get_discrete_state(self._torque).get_value()
            rate = torque_rate(tau_command, applied, self._limits, self._period) if fresh else 0.0
            tripped = first_reflex(reflex_readings(v, self._wrench.Eval(context), rate, t - last_fresh, self._bounds))
            if tripped:
                stop[:] = tripped[0], t, *tripped[1:]
                q_hold = q_hold if was_holding else q.copy()
        hold, began, timed_out = hold_transition(was_holding, fresh, stop[0] > 0, received)
        if began:
            hold_since = t
        if timed_out:
            q_hold = q.copy()
            self._increment(discrete_state, self._timeouts)
        tau, clamped_any = clamp(self._hold_torque(q, v, q_hold) if hold else tau_command, self._limits)
        if clamped_any:
            self._increment(discrete_state, self._clamped)
        mode = robot_mode(stop[0] > 0, hold)
        discrete_state.get_mutable_vector(self._torque).SetFromVector(tau)
        discrete_state.get_mutable_vector(self._q_hold).SetFromVector(q_hold)
        discrete_state.get_mutable_vector(self._holding).SetAtIndex(0, float(hold))
        discrete_state.get_mutable_vector(self._clock).SetFromVector([start, last_fresh])
        discrete_state.get_mutable_vector(self._hold_since).SetAtIndex(0, hold_since)
        discrete_state.get_mutable_vector(self._stop).SetFromVector(stop)
        discrete_state.get_mutable_vector(self._mode).SetAtIndex(0, float(mode))
