"""The wrist sensor, *paper* model: the paper's eq. 20 estimate from the measured twist."""

from __future__ import annotations

from typing import ClassVar

import numpy as np
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.load import LoadModel
from rmfc.sensor_faults import SensorFaults
from rmfc.spatial import gravity_holding_wrench, wrench_transfer_matrix


class PaperWristSensor(LeafSystem):
    """``F_o = M (Xdot_ma(t) - Xdot_ma(t - dS)) / dS``, reported as a sensor reading.

    .. pydrake_system::

        name: PaperWristSensor
        input_ports:
        - measured_state
        output_ports:
        - F_S_measured
        - dropouts

    The twist of M is differenced in W and the result expressed in M (differencing
    moving-frame components would add a spurious rotating-frame term), multiplied by
    the paper's diagonal M and moved to S. The load's weight support F_gw is added so
    that the output means what a real sensor's does: the wrench the arm applies to the
    load, [moment; force] about S in S (N m, N), sampled every ``period`` and held.
    ``faults`` act on each sample; ``dropouts`` counts lost ones.

    Args:
        plant: the simulated MultibodyPlant (kinematics only).
        sensor_frame: S in ``plant``.
        load: the true mass properties beyond S.
        period: dS (s).
        initial_F_S_measured: the reading before the first sample, shape (6,).
        gravity: gravity in W (m/s^2), shape (3,).
        faults: what each sample goes through (default: none).
    """

    def __init__(
        self,
        plant,
        sensor_frame,
        load: LoadModel,
        period: float,
        initial_F_S_measured,
        gravity=(0.0, 0.0, -9.81),
        faults=None,
    ):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._S = sensor_frame
        self._load = load
        self._WM = wrench_transfer_matrix(load.X_SM) @ load.mass_matrix()  # M's wrench, at S
        self._period = period
        self._g_W = np.asarray(gravity, dtype=float)
        self._faults = faults or SensorFaults()
        self._state = self.DeclareVectorInputPort("measured_state", plant.num_multibody_states())
        # Discrete state, one group each: V_WM_W at the previous sample (6), the held
        # reading (6), the dropouts counted (1).
        self._V_prev = self.DeclareDiscreteState(6)
        self._reading = self.DeclareDiscreteState(BasicVector(np.asarray(initial_F_S_measured, float)))
        self._dropouts = self.DeclareDiscreteState(1)
        self.DeclarePeriodicDiscreteUpdateEvent(period, 0.0, self._sample)
        self.DeclareVectorOutputPort(
            "F_S_measured", 6, lambda c, o: o.SetFromVector(c.get_discrete_state(self._reading).value()),
            {self.discrete_state_ticket(self._reading)},
        )
        self.DeclareVectorOutputPort(
            "dropouts", 1, lambda c, o: o.SetFromVector(c.get_discrete_state(self._dropouts).value()),
            {self.discrete_state_ticket(self._dropouts)},
        )

    def _sample(self, context, discrete_state):
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state.Eval(context))
        X_WS = self._S.CalcPoseInWorld(self._plant_context)
        V_WS = self._S.CalcSpatialVelocityInWorld(self._plant_context)
        p_SM_W = X_WS.rotation() @ self._load.X_SM.translation()
        V_WM = np.concatenate([V_WS.rotational(), V_WS.Shift(p_SM_W).translational()])
        V_prev = context.get_discrete_state(self._V_prev).value()
        R_MW = (X_WS @ self._load.X_SM).rotation().inverse()
        A_WM = (V_WM - V_prev) / self._period
        A_M = np.concatenate([R_MW @ A_WM[:3], R_MW @ A_WM[3:]])
        F_S = self._WM @ A_M + gravity_holding_wrench(
            X_WS.rotation(), self._load.X_SM.translation(), self._load.mass, self._g_W
        )
        tick = round(context.get_time() / self._period)
        reading, dropped = self._faults.apply(F_S, context.get_discrete_state(self._reading).value(), tick)
        dropouts = context.get_discrete_state(self._dropouts).value()[0] + dropped
        discrete_state.get_mutable_vector(self._V_prev).set_value(V_WM)
        discrete_state.get_mutable_vector(self._reading).set_value(reading)
        discrete_state.get_mutable_vector(self._dropouts).set_value([dropouts])


class Paper:
    """``sensor.model: paper``: the paper's eq. 20, from the plant's state."""

    name: ClassVar[str] = "paper"
    doc: ClassVar[str] = "the paper's eq. 20"
    block: ClassVar[type] = PaperWristSensor

    def build(self, arm, period: float, initial_F_S_measured, faults):
        """(the sensor, the plant output that feeds it), for ``arm``
        (``rmfc.diagrams.arm_plant.ArmPlant``, the simulated one)."""
        sensor = PaperWristSensor(arm.plant, arm.sensor_frame, arm.load, period, initial_F_S_measured,
                                  arm.gravity(), faults)
        return sensor, arm.plant.get_state_output_port()
