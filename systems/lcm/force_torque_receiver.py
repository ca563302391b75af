"""The controller's side of the wrist-sensor message: lcmt_force_torque to the wrench."""

from __future__ import annotations

import numpy as np
from drake import lcmt_force_torque
from pydrake.common.value import AbstractValue

from rmfc.leaf_system import LeafSystem


class ForceTorqueReceiver(LeafSystem):
    """Unpacks the last encoded ``drake.lcmt_force_torque`` (bytes, as on the wire) into
    the wrench a controller reads.

    .. pydrake_system::

        name: ForceTorqueReceiver
        input_ports:
        - lcmt_force_torque
        output_ports:
        - wrist_wrench
        - wrench_time

    ``wrist_wrench`` = [tx, ty, tz, fx, fy, fz]: [moment; force] about S, in S (6;
    N m, N). Before the first message (timestamp 0 and all zeros), ``initial_value``.
    ``wrench_time`` = timestamp (s, the robot's clock): the instant the sample was taken.

    Args:
        initial_value: the wrench until the first message (6; N m, N), e.g. the
            load's weight at the start pose.
    """

    def __init__(self, initial_value):
        super().__init__()
        self._initial = np.asarray(initial_value, dtype=float)
        self._message = self.DeclareAbstractInputPort(
            "lcmt_force_torque", AbstractValue.Make(lcmt_force_torque().encode())
        )
        self.DeclareVectorOutputPort("wrist_wrench", 6, self._calc)
        self.DeclareVectorOutputPort("wrench_time", 1, self._calc_time)

    def _calc_time(self, context, output):
        output.SetAtIndex(0, lcmt_force_torque.decode(self._message.Eval(context)).timestamp * 1e-6)

    def _calc(self, context, output):
        m = lcmt_force_torque.decode(self._message.Eval(context))
        wrench = np.array([m.tx, m.ty, m.tz, m.fx, m.fy, m.fz])
        output.SetFromVector(self._initial if m.timestamp == 0 and not wrench.any() else wrench)
