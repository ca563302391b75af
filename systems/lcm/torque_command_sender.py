"""The controller's command message: joint torques as lcmt_panda_command."""

from __future__ import annotations

import functools
import struct

import numpy as np
from drake import lcmt_panda_command
from pydrake.common.value import AbstractValue
from pydrake.manipulation import PandaControlMode

from rmfc.leaf_system import LeafSystem


class TorqueCommandSender(LeafSystem):
    """Packs joint torques into an encoded torque-mode ``drake.lcmt_panda_command``
    (bytes), for n joints.

    .. pydrake_system::

        name: TorqueCommandSender
        input_ports:
        - actuation
        - status_time
        output_ports:
        - lcmt_panda_command

    ``utime`` echoes ``status_time`` (s, the robot's clock, sent as us): the stamp of
    the status the torques answer, from which the robot knows the command's age.
    ``joint_torque`` is ``actuation`` (n; N m, N); no positions or velocities.

    Args:
        num_joints: n.
    """

    def __init__(self, num_joints: int):
        super().__init__()
        self._n = num_joints
        self._actuation = self.DeclareVectorInputPort("actuation", num_joints)
        self._status_time = self.DeclareVectorInputPort("status_time", 1)
        self.DeclareAbstractOutputPort(
            "lcmt_panda_command", lambda: AbstractValue.Make(lcmt_panda_command().encode()), self._calc
        )

    def _calc(self, context, output):
        output.set_value(torque_command(round(self._status_time.Eval(context)[0] * 1e6), self._actuation.Eval(context)))


def torque_command(utime: int, torques) -> bytes:
    """An encoded torque-mode ``lcmt_panda_command``: ``utime`` (us) and the torques, no
    positions or velocities. Packed in one ``struct`` call, in the layout of LCM's
    ``lcmt_panda_command.encode()`` (fingerprint, then its fields in order, big-endian),
    at a fifth of its cost (tests/systems/test_torque_command.py: the same bytes)."""
    n = len(torques)
    return _command_layout(n).pack(_COMMAND_FINGERPRINT, utime, 0, 0, n, *np.asarray(torques, dtype=float).tolist(),
                                   _TORQUE_MODE)


_COMMAND_FINGERPRINT = lcmt_panda_command._get_packed_fingerprint()
_TORQUE_MODE = int(PandaControlMode.kTorque)


@functools.lru_cache(maxsize=None)
def _command_layout(n: int) -> struct.Struct:
    """``lcmt_panda_command``'s wire layout with n torques: fingerprint, utime, the
    (empty) positions' and velocities' counts, the torques' count and its n doubles,
    control_mode_expected."""
    return struct.Struct(f">8sqiii{n}db")
