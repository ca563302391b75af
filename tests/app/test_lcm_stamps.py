"""The stamp ``restamped()`` writes: the ``utime`` that any LCM client decodes, not only ours.

Both of our ends restamp, so a stamp written in the wrong byte order or at the wrong offset
would cancel out between them; here each stamped message is decoded on its own, from bytes
that Python's LCM and Drake's C++ serializer encoded.
"""

import numpy as np
from drake import lcmt_panda_command, lcmt_panda_status
from pydrake.lcm import DrakeLcm
from pydrake.manipulation import PandaCommandSender, PandaControlMode, PandaStatusSender
from pydrake.systems.lcm import LcmPublisherSystem

from rmfc.app.lcm_link import restamped

#: A wall-clock stamp (us since the epoch, as Drake's Franka driver stamps) with eight
#: different bytes: any other byte order or offset reads another number.
UTIME = 1_765_432_109_876_543
N = 7


def _status() -> lcmt_panda_status:
    status = lcmt_panda_status()
    status.utime, status.robot_utime, status.num_joints = 42_000, 43_000, N
    for k, name in enumerate(("joint_position", "joint_position_desired", "joint_velocity", "joint_velocity_desired",
                              "joint_acceleration_desired", "joint_torque", "joint_torque_desired",
                              "joint_torque_external")):
        setattr(status, name, list(np.linspace(-1.0, 1.0, N) + k))
    status.robot_mode = lcmt_panda_status.kMove
    return status


def _command() -> lcmt_panda_command:
    command = lcmt_panda_command()
    command.utime, command.num_joint_torque = 42_000, N
    command.joint_torque = list(np.linspace(-3.0, 3.0, N))
    command.control_mode_expected = int(PandaControlMode.kTorque)
    return command


def test_a_restamped_status_and_command_decode_to_the_stamp_and_keep_every_other_byte():
    for message, lcm_type in ((_status(), lcmt_panda_status), (_command(), lcmt_panda_command)):
        stamped = restamped(message.encode(), UTIME)
        assert lcm_type.decode(stamped).utime == UTIME
        message.utime = UTIME
        assert stamped == message.encode()  # as if encoded with that stamp


def _cpp_encoded(dut, lcm_type, context) -> bytes:
    """The bytes that ``dut``'s output is published as through Drake's C++ serializer."""
    bus = DrakeLcm("memq://")
    received = []
    bus.Subscribe("CHANNEL", received.append)
    publisher = LcmPublisherSystem.Make("CHANNEL", lcm_type, bus, use_cpp_serializer=True)
    publisher_context = publisher.CreateDefaultContext()
    publisher.get_input_port().FixValue(publisher_context, dut.get_output_port().EvalAbstract(context))
    publisher.ForcedPublish(publisher_context)
    bus.HandleSubscriptions(0)
    (data,) = received
    return data


def test_a_message_drakes_cpp_serializer_encoded_decodes_restamped_to_the_stamp():
    dut = PandaStatusSender(N)
    context = dut.CreateDefaultContext()
    context.SetTime(1.234567)
    for i in range(dut.num_input_ports()):
        dut.get_input_port(i).FixValue(context, np.linspace(-1.0, 1.0, N) + i)
    wire = _cpp_encoded(dut, lcmt_panda_status, context)
    assert lcmt_panda_status.decode(wire).utime == 1_234_567  # Drake's own stamp: the context's time in us
    status = lcmt_panda_status.decode(restamped(wire, UTIME))
    assert status.utime == UTIME and status.num_joints == N
    assert status.encode() == restamped(wire, UTIME)  # every other byte as Drake wrote it
    np.testing.assert_array_equal(status.joint_position, np.linspace(-1.0, 1.0, N) + 1)  # position_measured
    np.testing.assert_array_equal(status.joint_torque_external, np.linspace(-1.0, 1.0, N) + 7)

    dut = PandaCommandSender(N, PandaControlMode.kTorque)
    context = dut.CreateDefaultContext()
    context.SetTime(2.5)
    dut.get_input_port().FixValue(context, np.linspace(-3.0, 3.0, N))
    wire = _cpp_encoded(dut, lcmt_panda_command, context)
    assert lcmt_panda_command.decode(wire).utime == 2_500_000
    command = lcmt_panda_command.decode(restamped(wire, UTIME))
    assert command.utime == UTIME and command.control_mode_expected == int(PandaControlMode.kTorque)
    assert command.encode() == restamped(wire, UTIME)
    np.testing.assert_array_equal(command.joint_torque, np.linspace(-3.0, 3.0, N))
