"""The packed encoders of the robot's messages (``status_message``, ``wrench_message``):
the bytes of LCM's own ``encode()`` of the same message, fingerprint included."""

import numpy as np
import pytest
from drake import lcmt_force_torque, lcmt_panda_status

from rmfc.systems.lcm.arm_status_sender import decode_status, status_message
from rmfc.systems.lcm.force_torque_sender import decode_wrench, wrench_message


def _lcm_status(utime, x, torque, desired, mode, success) -> bytes:
    """The status ``status_message`` packs, filled field by field and encoded by LCM."""
    n = len(x) // 2
    status = lcmt_panda_status()
    status.utime = status.robot_utime = utime
    status.num_joints = n
    status.joint_position = status.joint_position_desired = list(x[:n])
    status.joint_velocity = list(x[n:])
    status.joint_velocity_desired = status.joint_acceleration_desired = status.joint_torque_external = [0.0] * n
    status.joint_torque, status.joint_torque_desired = list(torque), list(desired)
    status.robot_mode, status.control_mode = mode, lcmt_panda_status.CONTROL_MODE_TORQUE
    status.control_command_success_rate = success
    return status.encode()


@pytest.mark.parametrize("n", [1, 6, 7, 48])
def test_the_packed_status_is_lcms_encoding(n):
    rng = np.random.default_rng(n)
    for _ in range(50):
        x, torque, desired = rng.normal(scale=1e3, size=2 * n), rng.normal(size=n), rng.normal(size=n)
        utime, mode = int(rng.integers(-2**62, 2**62)), int(rng.integers(0, 7))
        success = float(np.mean(rng.integers(0, 2, 100)))
        packed = status_message(utime, x, torque, desired, mode, success)
        assert packed == _lcm_status(utime, x, torque, desired, mode, success)
        decoded = lcmt_panda_status.decode(packed)
        np.testing.assert_array_equal(decoded.joint_velocity, x[n:])


@pytest.mark.parametrize("n", [0, 1, 7, 48])
def test_the_packed_decoder_reads_every_field_as_lcms_decode(n):
    rng = np.random.default_rng(100 + n)
    for _ in range(50):
        status = lcmt_panda_status()
        status.num_joints = n
        status.utime, status.robot_utime = (int(i) for i in rng.integers(-2**62, 2**62, 2))
        for name in ("joint_position", "joint_position_desired", "joint_velocity", "joint_velocity_desired",
                     "joint_acceleration_desired", "joint_torque", "joint_torque_desired", "joint_torque_external"):
            setattr(status, name, list(rng.normal(size=n)))
        status.control_command_success_rate = float(rng.random())
        status.robot_mode, status.control_mode = (int(i) for i in rng.integers(-128, 128, 2))
        data = status.encode()
        ours, lcms = decode_status(data), lcmt_panda_status.decode(data)
        for name in lcmt_panda_status.__slots__:
            assert getattr(ours, name) == getattr(lcms, name), name
            assert type(getattr(ours, name)) is type(getattr(lcms, name)), name
        # Another message's fingerprint, a byte short, a byte over: refused as LCM refuses
        # the first (LCM's own raises struct.error for the second and reads the third).
        for bad in (b"x" + data[1:], data[:-1], data + b"\0"):
            with pytest.raises(ValueError):
                decode_status(bad)


def test_the_packed_wrench_is_lcms_encoding():
    rng = np.random.default_rng(6)
    for _ in range(200):
        wrench, timestamp = rng.normal(scale=50.0, size=6), int(rng.integers(-2**62, 2**62))
        message = lcmt_force_torque()
        message.timestamp = timestamp
        message.tx, message.ty, message.tz, message.fx, message.fy, message.fz = wrench.tolist()
        assert wrench_message(timestamp, wrench) == message.encode()


def test_the_packed_wrench_decoder_reads_lcms_fields():
    rng = np.random.default_rng(7)
    for _ in range(200):
        message = lcmt_force_torque()
        message.timestamp = int(rng.integers(-2**62, 2**62))
        message.tx, message.ty, message.tz, message.fx, message.fy, message.fz = rng.normal(size=6).tolist()
        data = message.encode()
        timestamp, wrench = decode_wrench(data)
        assert timestamp == message.timestamp
        assert wrench == (message.tx, message.ty, message.tz, message.fx, message.fy, message.fz)
        with pytest.raises(ValueError):
            decode_wrench(b"x" + data[1:])

