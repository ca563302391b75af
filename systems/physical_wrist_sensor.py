"""The wrist sensor, *physical* model: what the weld beyond the flange transmits."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import BasicVector, LeafSystem


def _joint_slot(joint) -> int:
    # Drake >= 1.5x orders per-joint outputs by ordinal; older releases by index.
    return int(joint.ordinal() if hasattr(joint, "ordinal") else joint.index())


class PhysicalWristSensor(LeafSystem):
    """Samples the wrench the arm applies to the hand through the sensor weld.

    .. pydrake_system::

        name: PhysicalWristSensor
        input_ports:
        - reaction_forces
        output_ports:
        - F_S_measured

    The plant's reaction force at ``weld`` is ``F_CJc_Jc``: the wrench on the child body
    (the hand, with everything welded to it) at the child frame, which is the sensor
    frame S. ``F_S_measured`` = [moment; force] about S in S (N m, N), sampled every
    ``period`` from t = 0 and held; it includes the load's weight support.

    Args:
        plant: the simulated MultibodyPlant (finalized); its reaction-forces port feeds
            ``reaction_forces``.
        weld: the WeldJoint between the last link (parent) and the hand (child), whose
            child frame is S.
        period: dS (s).
        initial_F_S_measured: the reading held before the first sample, shape (6,)
            (F_gw at the initial pose: the arm at rest holding its load).
    """

    def __init__(self, plant, weld, period: float, initial_F_S_measured):
        super().__init__()
        self._slot = _joint_slot(weld)
        self._reactions = self.DeclareAbstractInputPort(
            "reaction_forces", plant.get_reaction_forces_output_port().Allocate()
        )
        state = self.DeclareDiscreteState(BasicVector(np.asarray(initial_F_S_measured, float)))
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample)
        self.DeclareStateOutputPort("F_S_measured", state)

    def _sample(self, context, discrete_state):
        F_CJc_Jc = self._reactions.Eval(context)[self._slot]
        discrete_state.set_value(F_CJc_Jc.get_coeffs())
