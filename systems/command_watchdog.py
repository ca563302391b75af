"""The robot's command watchdog: stale commands make the arm hold, torques are clamped."""

from __future__ import annotations

import numpy as np
from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem


class CommandWatchdog(LeafSystem):
    """What a robot's driver does with the torque commands it receives, every ``period``.

    .. pydrake_system::

        name: CommandWatchdog
        input_ports:
        - lcmt_panda_command
        - state_estimated
        output_ports:
        - actuation
        - timeouts
        - clamped_ticks
        - holding

    At each tick t = k ``period`` + ``offset`` it takes the last command received. A command whose
    age t - utime exceeds ``timeout`` makes the arm hold the position it had when the
    command went stale, with a joint PD plus the plant's gravity:
    ``tau = kp (q_hold - q) - kd v + g(q)``, g(q) the torques that hold the arm and
    load still (``-CalcGravityGeneralizedForces``). Each such event counts once in
    ``timeouts``; a fresh command ends the hold. Before the first command (none: zero
    torques in the message) the arm holds ``q_start`` the same way, uncounted. The
    torque is then clamped to ``limits``; a tick with any joint clamped counts in
    ``clamped_ticks``. The torque is held between ticks (``actuation``), and the
    counts and the hold are discrete state.

    Ports:
        lcmt_panda_command: the last command received, encoded (bytes, as on the
            wire: a ``drake.lcmt_panda_command`` with n torques, ``utime`` in us of the
            robot's clock), or an empty one.
        state_estimated: [q; v] as the encoders sampled it (2n).
        actuation: joint torques to apply (n; N m, N for prismatic joints).
        timeouts, clamped_ticks: the counts (1 each); holding: 1 while holding (1).

    Args:
        plant: the robot's MultibodyPlant, for g(q) (with whatever it carries).
        period: tick period (s), the robot's servo rate.
        offset: time (s) of the ticks after each k ``period``: after the command that
            answers the status of k ``period`` arrived, before the plant's next step.
        timeout: oldest command age (s) that is still followed.
        kp: hold stiffness per joint (n; N m/rad, N/m for prismatic joints).
        kd: hold damping per joint (n; N m s/rad, N s/m).
        limits: torque limit per joint (n; N m, N).
        q_start: the pose held before the first command (n; rad, m).
    """

    def __init__(self, plant, period: float, offset: float, timeout: float, kp, kd, limits, q_start):
        super().__init__()
        n = plant.num_velocities()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._timeout = timeout
        self._kp, self._kd = np.asarray(kp, dtype=float), np.asarray(kd, dtype=float)
        self._limits = np.asarray(limits, dtype=float)
        self._command = self.DeclareAbstractInputPort(
            "lcmt_panda_command", AbstractValue.Make(lcmt_panda_command().encode())
        )
        self._state = self.DeclareVectorInputPort("state_estimated", 2 * n)
        q_start = np.asarray(q_start, dtype=float)
        self._torque = self.DeclareDiscreteState(n)
        self._q_hold = self.DeclareDiscreteState(BasicVector(q_start))
        self._timeouts = self.DeclareDiscreteState(1)
        self._clamped = self.DeclareDiscreteState(1)
        self._holding = self.DeclareDiscreteState(BasicVector([1.0]))
        self.DeclarePeriodicDiscreteUpdateEvent(period, offset, self._tick)
        self.DeclareStateOutputPort("actuation", self._torque)
        self.DeclareStateOutputPort("timeouts", self._timeouts)
        self.DeclareStateOutputPort("clamped_ticks", self._clamped)
        self.DeclareStateOutputPort("holding", self._holding)

    def _hold_torque(self, q, v, q_hold):
        self._plant.SetPositions(self._plant_context, q)
        g = -self._plant.CalcGravityGeneralizedForces(self._plant_context)
        return self._kp * (q_hold - q) - self._kd * v + g

    def _tick(self, context, discrete_state):
        command = lcmt_panda_command.decode(self._command.Eval(context))
        x = self._state.Eval(context)
        q, v = np.split(x, 2)
        was_holding = context.get_discrete_state(self._holding).GetAtIndex(0) > 0.5
        q_hold = context.get_discrete_state(self._q_hold).get_value()
        if command.num_joint_torque == 0:  # nothing received yet: hold the start
            hold = True
        else:
            hold = context.get_time() - command.utime * 1e-6 > self._timeout + 1e-9
            if hold and not was_holding:
                q_hold = q.copy()
                timeouts = discrete_state.get_mutable_vector(self._timeouts)
                timeouts.SetAtIndex(0, timeouts.GetAtIndex(0) + 1)
        tau = self._hold_torque(q, v, q_hold) if hold else np.asarray(command.joint_torque)
        clamped = np.clip(tau, -self._limits, self._limits)
        if np.any(clamped != tau):
            count = discrete_state.get_mutable_vector(self._clamped)
            count.SetAtIndex(0, count.GetAtIndex(0) + 1)
        discrete_state.get_mutable_vector(self._torque).SetFromVector(clamped)
        discrete_state.get_mutable_vector(self._q_hold).SetFromVector(q_hold)
        discrete_state.get_mutable_vector(self._holding).SetAtIndex(0, float(hold))
