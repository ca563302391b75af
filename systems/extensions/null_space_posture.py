"""Redundancy: a joint posture and damping term acting only in the null space of J_S."""

import dataclasses
from typing import ClassVar

import numpy as np
from pydrake.multibody.tree import JacobianWrtVariable

from rmfc.leaf_system import LeafSystem
from rmfc.schema import ByTag, param


def _simple_projector(plant, context, J):
    """N^T = I - J^+ J: needs kinematics only; not dynamically consistent."""
    return np.eye(J.shape[1]) - np.linalg.pinv(J) @ J


def _dynamic_projector(plant, context, J):
    """N^T = I - J^T Jbar^T, Jbar = M^-1 J^T (J M^-1 J^T)^-1: torques that cause no
    acceleration of S (needs the mass matrix)."""
    M_inv = np.linalg.inv(plant.CalcMassMatrix(context))
    Jbar = M_inv @ J.T @ np.linalg.pinv(J @ M_inv @ J.T)
    return np.eye(J.shape[1]) - J.T @ Jbar.T


PROJECTORS = {"simple": _simple_projector, "dynamic": _dynamic_projector}


class NullSpaceStep:
    """The null-space term's arithmetic, framework apart: ``tau_0`` of the joint state,
    with the plant's kinematics on a context it is handed (``NullSpacePosture`` gives
    the formula, the arguments and units)."""

    def __init__(self, plant, sensor_frame, posture, stiffness: float, damping: float, projector: str):
        self._plant = plant
        self._S = sensor_frame
        self._posture = np.asarray(posture, dtype=float)
        self._K, self._D = stiffness, damping
        self._projector = PROJECTORS[projector]
        self._B_T = plant.MakeActuationMatrix().T

    def __call__(self, plant_context, x) -> np.ndarray:
        """The term's actuation at ``x`` = [q; v], set on ``plant_context``."""
        plant, pc = self._plant, plant_context
        plant.SetPositionsAndVelocities(pc, x)
        q, v = x[: plant.num_positions()], x[plant.num_positions():]
        J = plant.CalcJacobianSpatialVelocity(
            pc, JacobianWrtVariable.kV, self._S, np.zeros(3), plant.world_frame(), self._S
        )
        tau_0 = self._K * (self._posture - q) - self._D * v
        return self._B_T @ (self._projector(plant, pc, J) @ tau_0)


class NullSpacePosture(LeafSystem):
    """``tau_0 = N^T (K (q_posture - q) - D v)``: holds the self-motion of an arm with
    more joints than the task has directions, without disturbing the wrist.

    .. pydrake_system::

        name: NullSpacePosture
        input_ports:
        - estimated_state
        output_ports:
        - actuation

    Added to the Jacobian-transpose torques. With the ``simple`` projector
    ``I - J^+ J`` the term is orthogonal to the wrist's twist directions (kinematics
    only); with ``dynamic`` it is the dynamically consistent projector, which needs the
    arm's mass matrix. For n <= 6 at a regular pose both are zero.

    Args:
        plant: the controller's MultibodyPlant model.
        sensor_frame: S, whose motion the term must not disturb.
        posture: q_posture (rad or m), shape (n,).
        stiffness: K (N m/rad, N/m), scalar; damping: D (N m s/rad), scalar.
        projector: ``simple`` or ``dynamic``.

    The arithmetic is ``step`` (``NullSpaceStep``, whose arguments it takes).
    """

    def __init__(self, plant, sensor_frame, posture, stiffness: float, damping: float, projector: str):
        super().__init__()
        self.step = NullSpaceStep(plant, sensor_frame, posture, stiffness, damping, projector)
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self.DeclareVectorOutputPort(
            "actuation", plant.num_actuators(), self._calc, {self.all_input_ports_ticket()}
        )

    def _calc(self, context, output):
        output.SetFromVector(self.step(self._plant_context, self._state.Eval(context)))


# --- its configs (``null_space: !SimpleNullSpace {}``) ------------------------------

@dataclasses.dataclass
class NoNullSpace(ByTag):
    """Nothing beyond J^T F_aw (the paper's scheme)."""


@dataclasses.dataclass
class SimpleNullSpace(ByTag):
    """A posture + damping term projected by I - J^+ J."""

    block: ClassVar[type] = NullSpacePosture
    projector: ClassVar[str] = "simple"
    stiffness: float = param(20.0, "towards the start posture", "N m/rad", 0, 1e6)
    damping: float = param(4.0, "joint damping", "N m s/rad", 0, 1e6)

    def build(self, a) -> NullSpacePosture:
        """The block, from ``a`` (``rmfc.diagrams.blocks.StageArgs``): towards ``a.q0``."""
        return NullSpacePosture(a.plant, a.sensor_frame, a.q0, self.stiffness, self.damping, self.projector)


@dataclasses.dataclass
class DynamicNullSpace(SimpleNullSpace):
    """The same term, projected dynamically consistently (with the model's M)."""

    projector: ClassVar[str] = "dynamic"
