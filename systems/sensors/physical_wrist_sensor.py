"""The wrist sensor, *physical* model: what the weld beyond the flange transmits."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.sensor_faults import SensorFaults


def joint_slot(plant, joint) -> int:
    """Where ``joint``'s wrench sits in the plant's reaction-forces output: its ordinal,
    its place among the joints (a removed joint leaves a gap in the indices)."""
    return list(plant.GetJointIndices()).index(joint.index())


class PhysicalWristSensor(LeafSystem):
    """Samples the wrench the arm applies to the hand through the sensor weld.

    .. pydrake_system::

        name: PhysicalWristSensor
        input_ports:
        - reaction_forces
        output_ports:
        - F_S_measured
        - dropouts

    The plant's reaction force at ``weld`` is ``F_CJc_Jc``: the wrench on the child body
    (the hand, with everything welded to it) at the child frame, which is the sensor
    frame S. ``F_S_measured`` = [moment; force] about S in S (N m, N), sampled every
    ``period`` from t = 0 and held; it includes the load's weight support. ``faults``
(noise, bias, saturation, dropout) act on each sample; ``dropouts`` counts lost ones.

    Args:
        plant: the simulated MultibodyPlant (finalized); its reaction-forces port feeds
            ``reaction_forces``.
        weld: the WeldJoint between the last link (parent) and the hand (child), whose
            child frame is S.
        period: dS (s).
        initial_F_S_measured: the reading held before the first sample, shape (6,)
            (F_gw at the initial pose: the arm at rest holding its load).
        faults: what each sample goes through (default: none).
    """

    def __init__(self, plant, weld, period: float, initial_F_S_measured, faults=None):
        super().__init__()
        self._slot = joint_slot(plant, weld)
        self._period = period
        self._faults = faults or SensorFaults()
        self._reactions = self.DeclareAbstractInputPort(
            "reaction_forces", plant.get_reaction_forces_output_port().Allocate()
        )
        # State: the held reading (6) and the count of dropped samples (1), each a
        # group that its output port reads in C++.
        self._reading = self.DeclareDiscreteState(BasicVector(np.asarray(initial_F_S_measured, float)))
        self._dropped = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample)
        self.DeclareStateOutputPort("F_S_measured", self._reading)
        self.DeclareStateOutputPort("dropouts", self._dropped)

    def sample(self, reactions, held, t: float):
        """(the reading, whether it was dropped) of the sample at ``t`` (s) of the plant's
        ``reactions`` (its reaction-forces output), ``held`` the reading until then: the
        step of each sample, which ``rmfc robot``'s direct loop calls too."""
        return self._faults.apply(reactions[self._slot].get_coeffs(), held, round(t / self._period))

    def _sample(self, context, discrete_state):
        reading, dropped = self.sample(self._reactions.Eval(context), context.get_discrete_state(self._reading).value(),
                                       context.get_time())
        discrete_state.set_value(self._reading, reading)
        if dropped:
            discrete_state.set_value(self._dropped, context.get_discrete_state(self._dropped).value() + 1.0)


class Physical:
    """``sensor.model: physical``: the wrench the plant's sensor weld transmits."""

    name: ClassVar[str] = "physical"
    doc: ClassVar[str] = "plant reaction wrench"
    block: ClassVar[type] = PhysicalWristSensor

    def build(self, arm, period: float, initial_F_S_measured, faults):
        """(the sensor, the plant output that feeds it), for ``arm``
        (``rmfc.diagrams.arm_plant.ArmPlant``, the simulated one)."""
        sensor = PhysicalWristSensor(arm.plant, arm.weld, period, initial_F_S_measured, faults)
        return sensor, arm.plant.get_reaction_forces_output_port()
