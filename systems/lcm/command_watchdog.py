"""The robot's driver: stale commands make the arm hold, reflexes stop it, torques are clamped."""

from __future__ import annotations

import dataclasses

from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.systems.lcm.driver_steps import CommandDecoder, DriverState, DriverTick, success_rate

#: The reflexes, by the code the ``stop`` output gives (0: none).
#: A Panda's own (libfranka's joint velocity, torque rate and Cartesian force reflexes, and
#: its driver's stale commands); the path is the controller's to watch (``rmfc control``).
REFLEXES = ("joint_velocity", "torque_rate", "wrench", "command_silence")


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
    stop and the last ticks' commands are discrete state (``DriverState``). The tick is
    ``rmfc.systems.lcm.driver_steps.DriverTick`` (``tick``); this system reads the ports
    and the state, calls it and writes the state.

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
        self.tick = DriverTick(plant, period, timeout, kp, kd, limits, q_start, bounds, adds_gravity)
        self._decode = CommandDecoder()
        self._command = self.DeclareAbstractInputPort(
            "lcmt_panda_command", AbstractValue.Make(lcmt_panda_command().encode())
        )
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._wrench = self.DeclareVectorInputPort("wrist_wrench", 6)
        # One discrete state group per DriverState field, in its order; until the first
        # tick, the torque that holds the start at rest.
        self._groups = [self.DeclareDiscreteState(BasicVector(value)) for value in self.tick.initial()]
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._update)
        for name in ("actuation", "timeouts", "clamped_ticks", "holding", "hold_since", "stop", "robot_mode"):
            self.DeclareStateOutputPort(name, self._groups[DriverState._fields.index(name)])
        taken = self._groups[DriverState._fields.index("taken")]
        self.DeclareVectorOutputPort(
            "command_success_rate", 1,
            lambda context, out: out.SetAtIndex(0, success_rate(context.get_discrete_state(taken).get_value())),
            {self.discrete_state_ticket(taken)},
        )

    def _update(self, context, discrete_state):
        state = DriverState(*(context.get_discrete_state(group).get_value() for group in self._groups))
        after = self.tick(state, self._decode(self._command.Eval(context)), self._state.Eval(context),
                          self._wrench.Eval(context), context.get_time())
        for group, value in zip(self._groups, after):
            discrete_state.get_mutable_vector(group).SetFromVector(value)
