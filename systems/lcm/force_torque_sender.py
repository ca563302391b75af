"""The robot's wrist-sensor message: the sampled wrench as lcmt_force_torque."""

from __future__ import annotations

import struct

from drake import lcmt_force_torque
from pydrake.common.value import AbstractValue

from rmfc.leaf_system import LeafSystem
from rmfc.systems.lcm.arm_status_sender import sample_stamp


class ForceTorqueSender(LeafSystem):
    """Packs the wrist wrench into an encoded ``drake.lcmt_force_torque`` (bytes).

    .. pydrake_system::

        name: ForceTorqueSender
        input_ports:
        - wrist_wrench
        - wrench_time (optional)
        output_ports:
        - lcmt_force_torque

    ``wrist_wrench`` is [moment; force] about the sensor frame S, in S (6; N m, N);
    the message's ``tx, ty, tz`` carry the moment and ``fx, fy, fz`` the force, and
    ``timestamp`` is ``wrench_time`` (s, sent as us) when it is connected, the instant the
    sample was taken (a station that delays its samples says which), else the last
    sample instant k ``period`` at or before the context's time.

    Args:
        period: the sensor's sample period (s).
    """

    def __init__(self, period: float):
        super().__init__()
        self._period = period
        self._wrench = self.DeclareVectorInputPort("wrist_wrench", 6)
        self._stamp = self.DeclareVectorInputPort("wrench_time", 1)
        self.DeclareAbstractOutputPort(
            "lcmt_force_torque", lambda: AbstractValue.Make(lcmt_force_torque().encode()), self._calc
        )

    def _calc(self, context, output):
        output.set_value(wrench_message(sample_stamp(context, self._stamp, self._period), self._wrench.Eval(context)))


def wrench_message(timestamp: int, wrench) -> bytes:
    """The encoded ``lcmt_force_torque`` of the sample stamped ``timestamp`` (us) of
    ``wrench``, [moment; force] (6; N m, N). Packed in one ``struct`` call, in the layout
    of LCM's ``encode()`` (fingerprint, timestamp, fx fy fz tx ty tz, big-endian)."""
    tx, ty, tz, fx, fy, fz = wrench.tolist()
    return _WRENCH_LAYOUT.pack(_WRENCH_FINGERPRINT, timestamp, fx, fy, fz, tx, ty, tz)


def decode_wrench(data: bytes) -> tuple:
    """(timestamp (us), [moment; force] as tx ty tz fx fy fz) of an encoded
    ``lcmt_force_torque``: ``wrench_message``'s layout unpacked in one ``struct`` call, a
    third of LCM's ``decode()``. Raises ValueError for another message's fingerprint, as
    LCM's does."""
    fingerprint, timestamp, fx, fy, fz, tx, ty, tz = _WRENCH_LAYOUT.unpack_from(data)
    if fingerprint != _WRENCH_FINGERPRINT:
        raise ValueError("Decode error")
    return timestamp, (tx, ty, tz, fx, fy, fz)


_WRENCH_FINGERPRINT = lcmt_force_torque._get_packed_fingerprint()
_WRENCH_LAYOUT = struct.Struct(">8sq6d")
