"""Stage 3: the wrist gravity model (docs/algorithm.md, section 4;
the paper's eqs. 14-16)."""

from __future__ import annotations

import numpy as np

from rmfc.leaf_system import LeafSystem
from rmfc.load import LoadModel
from rmfc.spatial import gravity_holding_map


class WristGravityStep:
    """Stage 3's arithmetic, framework apart: F_gw of the joint state, with the plant's
    kinematics on a context it is handed (``WristGravityModel`` gives the formula).

    Args:
        plant: the controller's MultibodyPlant model (kinematics only).
        sensor_frame: the wrist-sensor frame S in ``plant``.
        load: mass m_e (kg) and centre of mass (X_SM's origin, m, in S).
        gravity: gravity vector in W (m/s^2), shape (3,).
    """

    def __init__(self, plant, sensor_frame, load: LoadModel, gravity=(0.0, 0.0, -9.81)):
        self._plant = plant
        self._S, self._n = sensor_frame, plant.num_positions()
        self._g_W = np.asarray(gravity, dtype=float)
        self._G = gravity_holding_map(load.mass, load.X_SM.translation())  # F_gw = G g_S

    def __call__(self, plant_context, x, mass_com=None) -> np.ndarray:
        """F_gw at the positions of ``x`` = [q; v], set on ``plant_context``; for the load
        ``mass_com`` = [m_e; p_SM_S] when given, else the constructor's."""
        self._plant.SetPositions(plant_context, x[: self._n])
        return self.at_context(plant_context, mass_com)

    def at_context(self, plant_context, mass_com=None) -> np.ndarray:
        """F_gw at the positions ``plant_context`` holds (``__call__``'s, once set)."""
        g_S = self._g_W @ self._S.CalcPoseInWorld(plant_context).GetAsMatrix4()[:3, :3]
        G = self._G if mass_com is None else gravity_holding_map(mass_com[0], mass_com[1:])
        return G @ g_S


class WristGravityModel(LeafSystem):
    """The wrench the arm must apply at the wrist sensor to hold the load still.

    .. pydrake_system::

        name: WristGravityModel
        input_ports:
        - estimated_state
        - load_mass_com (optional)
        output_ports:
        - F_S_gravity

    ``F_S_gravity`` is the paper's F_gw, [moment; force] about S's origin, in S (N m, N):
    force ``-R_WS^T C_g`` and moment ``p_SM_S x force``, ``C_g = m_e g``. When the
    optional ``load_mass_com`` = [m_e (kg), p_SM_S (m, 3)] is connected (an online
    payload estimate), it replaces the constructor's load. The arithmetic is ``step``
    (``WristGravityStep``), whose arguments it takes.
    """

    def __init__(self, plant, sensor_frame, load: LoadModel, gravity=(0.0, 0.0, -9.81)):
        super().__init__()
        self.step = WristGravityStep(plant, sensor_frame, load, gravity)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._load_input = self.DeclareVectorInputPort("load_mass_com", 4)
        # One output, no cache of g_S: the state and an online load change at the same
        # samples, and each Python callback costs more than the product it would save.
        self.DeclareVectorOutputPort(
            "F_S_gravity", 6, self._calc, {self.all_input_ports_ticket()}
        )

    def _calc(self, context, output):
        # An online estimate of the load, when one is connected.
        mass_com = self._load_input.Eval(context) if self._load_input.HasValue(context) else None
        output.SetFromVector(self.step(self._plant_context, self._state.Eval(context), mass_com))
