"""The packed torque command (``torque_command``): the bytes of LCM's own ``encode()``
of the same message, fingerprint included."""

import numpy as np
import pytest
from drake import lcmt_panda_command
from pydrake.manipulation import PandaControlMode

from rmfc.systems.lcm.torque_command_sender import torque_command


def _lcm_command(utime, torques) -> bytes:
    """The command ``torque_command`` packs, filled field by field and encoded by LCM."""
    command = lcmt_panda_command()
    command.utime = utime
    command.num_joint_torque = len(torques)
    command.joint_torque = [float(t) for t in torques]
    command.control_mode_expected = int(PandaControlMode.kTorque)
    return command.encode()


@pytest.mark.parametrize("n", [1, 6, 7, 48])
def test_the_packed_command_is_lcms_encoding(n):
    rng = np.random.default_rng(n)
    for _ in range(50):
        torques, utime = rng.normal(scale=1e3, size=n), int(rng.integers(-2**62, 2**62))
        packed = torque_command(utime, torques)
        assert packed == _lcm_command(utime, torques)
        np.testing.assert_array_equal(lcmt_panda_command.decode(packed).joint_torque, torques)


def test_a_list_of_torques_packs_as_an_array():
    assert torque_command(5, [1, -0.0, 2.5]) == _lcm_command(5, [1, -0.0, 2.5])
