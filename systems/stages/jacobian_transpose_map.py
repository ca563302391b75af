"""Stage 5: joint torques from the wrist wrench (docs/algorithm.md, section 6; the paper's eq. 13)."""

from __future__ import annotations

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.leaf_system import LeafSystem


_ORIGIN = np.zeros(3)  # the point of S whose Jacobian is taken


class JacobianTransposeStep:
    """Stage 5's arithmetic, framework apart: the actuation ``B^T J_S(q)^T F`` of the
    joint state and a wrench at S, with the plant's kinematics on a context it is
    handed (``JacobianTransposeMap`` gives the units).

    Args:
        plant: the controller's MultibodyPlant model (kinematics only); every joint
            is actuated, by one actuator each.
        sensor_frame: S in ``plant``.
    """

    def __init__(self, plant, sensor_frame):
        self._plant = plant
        self._S, self._W, self._n = sensor_frame, plant.world_frame(), plant.num_positions()
        # u = B^T tau: B maps actuators to generalized forces (a permutation here; None
        # when it is the identity, which saves a product per sample).
        B_T = plant.MakeActuationMatrix().T
        self._B_T = None if np.array_equal(B_T, np.eye(len(B_T))) else B_T

    def __call__(self, plant_context, x, F_S_applied) -> np.ndarray:
        """The actuation at the positions of ``x`` = [q; v], set on ``plant_context``."""
        self._plant.SetPositions(plant_context, x[: self._n])
        return self.at_context(plant_context, F_S_applied)

    def at_context(self, plant_context, F_S_applied) -> np.ndarray:
        """The actuation at the positions ``plant_context`` holds (``__call__``'s, once set)."""
        J_S = self._plant.CalcJacobianSpatialVelocity(
            plant_context, JacobianWrtVariable.kV, self._S, _ORIGIN, self._W, self._S,
        )
        tau = J_S.T @ F_S_applied
        return tau if self._B_T is None else self._B_T @ tau


class JacobianTransposeMap(LeafSystem):
    """``tau = J_S(q)^T F_S_applied``, for any number of joints.

    .. pydrake_system::

        name: JacobianTransposeMap
        input_ports:
        - estimated_state
        - F_S_applied
        output_ports:
        - actuation

    ``J_S`` is the geometric Jacobian of the sensor frame S (origin), expressed in S,
    with respect to the generalized velocities, rows [angular; linear]. No mass matrix,
    no inverse kinematics, no inverse Jacobian. The arithmetic is ``step``
    (``JacobianTransposeStep``, whose arguments it takes).

    ``F_S_applied`` is [moment; force] about S in S (N m, N); ``actuation`` has one entry
    per actuator (N m or N), in the plant's actuator order.
    """

    def __init__(self, plant, sensor_frame):
        super().__init__()
        self.step = JacobianTransposeStep(plant, sensor_frame)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._F = self.DeclareVectorInputPort("F_S_applied", 6)
        # One output, no cache of B^T J_S^T: the plant asks for the torque at its own
        # steps, and by each one both the state and F_aw have changed since the last.
        self.DeclareVectorOutputPort(
            "actuation", plant.num_actuators(), self._calc, {self.all_input_ports_ticket()}
        )

    def _calc(self, context, output):
        output.SetFromVector(self.step(self._plant_context, self._state.Eval(context), self._F.Eval(context)))
