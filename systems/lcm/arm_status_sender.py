"""The robot's status message: the arm's sampled state and torques, as lcmt_panda_status."""

from __future__ import annotations

import functools
import math
import struct

from drake import lcmt_panda_status
from pydrake.common.value import AbstractValue

from rmfc.leaf_system import LeafSystem


def sample_utime(t: float, period: float) -> int:
    """The last sample instant k period at or before t, in us (math.floor: np.floor's
    number, a third of its cost)."""
    return round(math.floor(t / period + 1e-6) * period * 1e6)


def sample_stamp(context, stamp_port, period: float) -> int:
    """A message's stamp (us): the sample instant on ``stamp_port`` (s) if it is
    connected, else the last sample instant at or before the context's time."""
    if stamp_port.HasValue(context):
        return round(stamp_port.Eval(context)[0] * 1e6)
    return sample_utime(context.get_time(), period)


class ArmStatusSender(LeafSystem):
    """Packs the arm's status into an encoded ``drake.lcmt_panda_status``, for any n joints.

    .. pydrake_system::

        name: ArmStatusSender
        input_ports:
        - estimated_state
        - actuation_applied
        - robot_mode (optional)
        - state_time (optional)
        - actuation_desired (optional)
        - command_success_rate (optional)
        output_ports:
        - lcmt_panda_status

    ``utime`` is ``state_time`` (s, sent as us) when it is connected, the instant the
    encoders sampled the state (a station that delays its samples says which), else the
    last sample instant k ``period`` at or before the context's time. ``joint_position`` and ``joint_velocity``
    come from ``estimated_state`` = [q; v] (2n; rad, m, rad/s, m/s), ``joint_torque``
    and ``joint_torque_desired`` from ``actuation_applied`` (n; N m, N): the torques
    that acted up to the sample, whether the command's, a hold's or clamped, which the
    delay-tolerant estimator integrates on; ``joint_torque_desired`` comes from
    ``actuation_desired`` (n) instead when it is connected: over Drake's Franka protocol,
    those torques without gravity (FCI's tau_J_d). ``robot_utime`` is the stamp too.
    As Drake's Franka driver fills them from FCI in torque control: ``control_mode``
    is torque; ``joint_position_desired`` is q (FCI's q_d follows q when no motion
    generator runs); ``joint_velocity_desired`` and ``joint_acceleration_desired`` are
    zeros; ``joint_torque_external`` (FCI's estimate of the external torques) is
    zeros, which it is in free space with the load known, as here; and
    ``control_command_success_rate`` comes from ``command_success_rate`` (1; 0 to 1),
    1 when not connected. ``robot_mode`` is the driver's (kMove, kIdle while holding,
    kReflex once stopped; 1), kMove when not connected. The output is the
    message as it goes on the wire (bytes): cheap to copy between systems, unlike the
    message object.

    Args:
        num_joints: n.
        period: the encoders' sample period (s).
    """

    def __init__(self, num_joints: int, period: float):
        super().__init__()
        self._period = period
        self._state = self.DeclareVectorInputPort("estimated_state", 2 * num_joints)
        self._torque = self.DeclareVectorInputPort("actuation_applied", num_joints)
        self._mode = self.DeclareVectorInputPort("robot_mode", 1)
        self._stamp = self.DeclareVectorInputPort("state_time", 1)
        self._desired = self.DeclareVectorInputPort("actuation_desired", num_joints)
        self._success = self.DeclareVectorInputPort("command_success_rate", 1)
        self.DeclareAbstractOutputPort(
            "lcmt_panda_status", lambda: AbstractValue.Make(lcmt_panda_status().encode()), self._calc
        )

    def _calc(self, context, output):
        desired = self._desired if self._desired.HasValue(context) else self._torque
        mode = int(self._mode.Eval(context)[0]) if self._mode.HasValue(context) else lcmt_panda_status.kMove
        success = self._success.Eval(context)[0] if self._success.HasValue(context) else 1.0
        output.set_value(status_message(sample_stamp(context, self._stamp, self._period), self._state.Eval(context),
                                        self._torque.Eval(context), desired.Eval(context), mode, success))


def status_message(utime: int, x, torque, desired, mode: int, success: float) -> bytes:
    """The encoded status of ``ArmStatusSender`` (which says what each field holds): the
    sample's stamp (us), [q; v] ``x``, the applied and the desired torques, ``robot_mode``
    and the command success rate. Packed in one ``struct`` call, in the layout of LCM's
    ``lcmt_panda_status.encode()`` (fingerprint, then its fields in order, big-endian),
    at a fifth of its cost (tests/app/test_lcm_encoding.py: the same bytes)."""
    n = len(x) // 2
    q, zeros = x[:n].tolist(), (0.0,) * n
    return _status_layout(n).pack(
        _STATUS_FINGERPRINT, utime, n, *q, *q, *x[n:].tolist(), *zeros, *zeros, *torque.tolist(),
        *desired.tolist(), *zeros, success, mode, utime, lcmt_panda_status.CONTROL_MODE_TORQUE,
    )


_STATUS_FINGERPRINT = lcmt_panda_status._get_packed_fingerprint()
_ARRAYS = ("joint_position", "joint_position_desired", "joint_velocity", "joint_velocity_desired",
           "joint_acceleration_desired", "joint_torque", "joint_torque_desired", "joint_torque_external")


def decode_status(data: bytes) -> lcmt_panda_status:
    """``lcmt_panda_status.decode(data)``, field for field (tuples, as LCM's), in one
    ``struct`` call of the layout ``status_message`` packs: a third of LCM's cost, which
    reads each array apart (tests/app/test_lcm_encoding.py). Raises ValueError for another
    message's fingerprint, as LCM's does, and for a buffer short or long of its layout
    (LCM's raises struct.error for the one and reads the other)."""
    if data[:8] != _STATUS_FINGERPRINT or len(data) < 20:
        raise ValueError("Decode error")
    n = int.from_bytes(data[16:20], "big", signed=True)
    layout = _status_layout(n) if 0 <= n <= 1024 else None
    if layout is None or len(data) != layout.size:
        raise ValueError("Decode error")
    fields = layout.unpack(data)
    status = lcmt_panda_status()
    status.utime, status.num_joints = fields[1], n
    for i, name in enumerate(_ARRAYS):
        setattr(status, name, fields[3 + i * n: 3 + (i + 1) * n])
    (status.control_command_success_rate, status.robot_mode, status.robot_utime,
     status.control_mode) = fields[3 + 8 * n:]
    return status


@functools.lru_cache(maxsize=None)
def _status_layout(n: int) -> struct.Struct:
    """``lcmt_panda_status``'s wire layout for n joints: fingerprint, utime, num_joints,
    its eight arrays of n doubles, success rate, robot_mode, robot_utime, control_mode."""
    return struct.Struct(f">8sqi{8 * n + 1}dbqb")  # the +1: the success rate
