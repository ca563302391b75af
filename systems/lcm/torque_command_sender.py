"""The controller's command message: joint torques as lcmt_panda_command."""

from __future__ import annotations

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
    """An encoded torque-mode ``lcmt_panda_command``: ``utime`` (us) and the torques."""
    command = lcmt_panda_command()
    command.utime = utime
    command.num_joint_position = command.num_joint_velocity = 0
    command.joint_position, command.joint_velocity = [], []
    command.num_joint_torque = len(torques)
    command.joint_torque = list(map(float, torques))
    command.control_mode_expected = int(PandaControlMode.kTorque)
    return command.encode()
