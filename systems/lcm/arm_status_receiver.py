"""The controller's side of the status message: lcmt_panda_status to the estimated state."""

from __future__ import annotations

import numpy as np
from drake import lcmt_panda_status
from pydrake.common.value import AbstractValue

from rmfc.leaf_system import LeafSystem


class ArmStatusReceiver(LeafSystem):
    """Unpacks the last encoded ``drake.lcmt_panda_status`` (bytes, as on the wire) into
    the state a controller reads.

    .. pydrake_system::

        name: ArmStatusReceiver
        input_ports:
        - lcmt_panda_status
        output_ports:
        - estimated_state
        - actuation_reported
        - status_time

    ``estimated_state`` = [joint_position; joint_velocity] (2n; rad, m, rad/s, m/s),
    ``actuation_reported`` = joint_torque_desired, the torques the robot applied up to
    the sample (n; N m, N), ``status_time`` = the stamp (s, the robot's clock): ``utime``,
    which a command answering this status echoes, or over Drake's Franka protocol
    ``robot_utime`` (its driver stamps ``utime`` with its wall clock). Before the first
    message (no joints in it), ``x0``, ``tau0`` and 0. A message with another number of
    joints is an error that says so.

    Args:
        x0: [q; v] until the first message (2n).
        tau0: the torques until the first message (n; default zeros).
        clock: the field that stamps the sample, ``utime`` or ``robot_utime``.
    """

    def __init__(self, x0, tau0=None, clock: str = "utime"):
        super().__init__()
        if clock not in ("utime", "robot_utime"):
            raise ValueError(f"clock: {clock!r} is not utime or robot_utime")
        self._clock = clock
        self._x0 = np.asarray(x0, dtype=float)
        self._n = len(self._x0) // 2
        self._tau0 = np.zeros(self._n) if tau0 is None else np.asarray(tau0, dtype=float)
        self._memo = (None, None)  # (bytes, decoded message): a cache, never state
        self._status = self.DeclareAbstractInputPort(
            "lcmt_panda_status", AbstractValue.Make(lcmt_panda_status().encode())
        )
        self.DeclareVectorOutputPort("estimated_state", 2 * self._n, self._calc_state)
        self.DeclareVectorOutputPort("actuation_reported", self._n, self._calc_torque)
        self.DeclareVectorOutputPort("status_time", 1, self._calc_time)

    def _message(self, context):
        data = self._status.Eval(context)
        if self._memo[0] != data:
            self._memo = (data, lcmt_panda_status.decode(data))
        status = self._memo[1]
        if status.num_joints not in (0, self._n):
            raise RuntimeError(f"lcmt_panda_status: {status.num_joints} joints, the arm has {self._n}")
        return status

    def _calc_state(self, context, output):
        status = self._message(context)
        if status.num_joints == 0:
            output.SetFromVector(self._x0)
        else:
            output.SetFromVector(np.concatenate([status.joint_position, status.joint_velocity]))

    def _calc_torque(self, context, output):
        status = self._message(context)
        output.SetFromVector(self._tau0 if status.num_joints == 0 else status.joint_torque_desired)

    def _calc_time(self, context, output):
        output.SetAtIndex(0, getattr(self._message(context), self._clock) * 1e-6)
