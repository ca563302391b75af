"""Stage 3: the wrist gravity model (spec, seed eqs. 14-16)."""

from __future__ import annotations

import numpy as np
from pydrake.systems.framework import LeafSystem

from rmfc.load import LoadModel
from rmfc.spatial import gravity_holding_wrench


class WristGravityModel(LeafSystem):
    """The wrench the arm must apply at the wrist sensor to hold the load still.

    .. pydrake_system::

        name: WristGravityModel
        input_ports:
        - estimated_state
        output_ports:
        - F_S_gravity

    ``F_S_gravity`` is the seed's F_gw, [moment; force] about S's origin, in S (N m, N):
    force ``-R_WS^T C_g`` and moment ``p_SM_S x force``, ``C_g = m_e g``.

    Args:
        plant: the controller's MultibodyPlant model (kinematics only).
        sensor_frame: the wrist-sensor frame S in ``plant``.
        load: mass m_e (kg) and centre of mass (X_SM's origin, m, in S).
        gravity: gravity vector in W (m/s^2), shape (3,).
    """

    def __init__(self, plant, sensor_frame, load: LoadModel, gravity=(0.0, 0.0, -9.81)):
        super().__init__()
        self._plant = plant
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._S = sensor_frame
        self._load = load
        self._g_W = np.asarray(gravity, dtype=float)
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort(
            "F_S_gravity", 6, self._calc, {self.all_input_ports_ticket()}
        )

    def _calc(self, context, output):
        self._plant.SetPositionsAndVelocities(self._plant_context, self._state.Eval(context))
        R_WS = self._S.CalcPoseInWorld(self._plant_context).rotation()
        F = gravity_holding_wrench(
            R_WS, self._load.X_SM.translation(), self._load.mass, self._g_W
        )
        output.SetFromVector(F)
