"""Baseline: Khatib's operational-space controller at the control point C.

Also the pieces that the baselines share (``task_space_inertia``, ``pose_error``,
``TaskSpaceStep``, ``HeldUpdate`` and ``TaskSpaceController``, a baseline's step as a
system); see ``jacobian_transpose_pd.py`` and ``joint_reference_ik.py`` for the other users.
"""

from __future__ import annotations

import dataclasses
from typing import Callable, Optional

import numpy as np
from pydrake.common.value import AbstractValue
from pydrake.math import RigidTransform
from pydrake.multibody.tree import JacobianWrtVariable
from pydrake.systems.framework import BasicVector

from rmfc.leaf_system import LeafSystem
from rmfc.spatial import rotation_vector

# Relative cut-off on the singular values of J M^-1 J^T (mixed units: 1/kg and
# 1/(kg m^2)): near a singularity the pseudo-inverse drops the direction that would need
# an unbounded force instead of commanding it; away from one it is the exact inverse.
_RCOND = 1e-8

#: The desired motion, as the trajectory source provides it (a RigidTransform, then [angular; linear] in W).
DESIRED_MOTION = ("X_WC_desired", "V_WC_desired", "A_WC_desired")
#: The vector inputs a baseline's step may read, by name: their sizes.
_VECTOR_INPUTS = {"V_WC_desired": 6, "A_WC_desired": 6, "force_command": 2, "F_S_observed": 6}


def control_frame_jacobian(plant, plant_context, frame, expressed_in=None) -> np.ndarray:
    """J (6 x n): the geometric Jacobian of ``frame``'s origin in W with respect to v,
    rows [angular; linear], expressed in W or in the frame ``expressed_in``."""
    W = plant.world_frame()
    return plant.CalcJacobianSpatialVelocity(
        plant_context, JacobianWrtVariable.kV, frame, np.zeros(3), W, expressed_in or W
    )


def _inverse_and_task_inertia(M, J):
    """(M^-1, Lambda = (J M^-1 J^T)^+)."""
    M_inv = np.linalg.inv(M)
    return M_inv, np.linalg.pinv(J @ M_inv @ J.T, rcond=_RCOND, hermitian=True)


def task_space_inertia(plant, plant_context, frame, expressed_in=None) -> np.ndarray:
    """Lambda = (J M^-1 J^T)^+ (6 x 6, [angular; linear]): the inertia that ``frame``'s
    origin shows to a wrench, at the positions in ``plant_context``, expressed in W or
    in the frame ``expressed_in``."""
    J = control_frame_jacobian(plant, plant_context, frame, expressed_in)
    return _inverse_and_task_inertia(plant.CalcMassMatrix(plant_context), J)[1]


def pose_error(X_WC: RigidTransform, X_WC_desired: RigidTransform) -> np.ndarray:
    """e = [log(R_d R^T); p_d - p] (rad, m), in W: desired minus actual."""
    R_error = X_WC_desired.rotation() @ X_WC.rotation().inverse()
    return np.concatenate(
        [rotation_vector(R_error), X_WC_desired.translation() - X_WC.translation()]
    )


@dataclasses.dataclass(frozen=True)
class HeldUpdate:
    """What a baseline's step holds between ticks, one vector: its value before the first
    update, ``initial``, and its update every ``period`` (s) from ``offset`` (s),
    ``update(plant_context, t, held, x, *inputs)`` -> the new value, of the time t (s), the
    value held, the sampled state x = [q; v] and the controller inputs named ``reads``,
    in that order."""

    initial: np.ndarray
    period: float
    offset: float
    reads: tuple
    update: Callable


def step_reads(step) -> tuple:
    """The controller inputs a baseline's step reads, each once: ``step.reads``, then its
    held update's."""
    return tuple(dict.fromkeys(step.reads + (step.held.reads if step.held else ())))


class TaskSpaceStep:
    """What the task-space baselines' steps share, framework apart: the actuation
    ``B^T tau`` of the generalized force a subclass gives (``_generalized_force``), at the
    state ``x`` = [q; v] set on a plant context it is handed, and C's tracking errors.

    A step (this one, or a baseline's of its own: ``TaskSpaceController`` runs any) is
    called ``step(plant_context, x, *inputs, [held])``: ``inputs`` the controller inputs
    named ``reads``, in that order, and the value ``held`` when it holds one between ticks
    (``held``, a ``HeldUpdate``; None here).

    Args:
        plant: the controller's MultibodyPlant.
        control_frame: C in ``plant``, fixed to the hand.
    """

    reads: tuple = ()
    held: Optional[HeldUpdate] = None

    def __init__(self, plant, control_frame):
        self._plant, self._C = plant, control_frame
        # u = B^T tau: B maps actuators to generalized forces (a permutation here).
        self._B_T = plant.MakeActuationMatrix().T

    def __call__(self, plant_context, x, *inputs) -> np.ndarray:
        self._plant.SetPositionsAndVelocities(plant_context, x)
        return self._B_T @ self._generalized_force(plant_context, *inputs)

    def _tracking_errors(self, plant_context, X_WC_d, V_WC_d):
        """(J, e, V_d - V): the Jacobian of C and C's pose and velocity errors, in W."""
        J = control_frame_jacobian(self._plant, plant_context, self._C)
        X_WC = self._C.CalcPoseInWorld(plant_context)
        V_WC = J @ self._plant.GetVelocities(plant_context)
        return J, pose_error(X_WC, X_WC_d), V_WC_d - V_WC


class TaskSpaceController(LeafSystem):
    """A baseline's step as a system: it reads the ports, calls ``step`` and writes
    ``actuation``, and holds what the step holds between ticks as discrete state, updated
    at the step's instants (``step.held``, a ``HeldUpdate``). Each baseline names its
    step and documents its ports.

    Inputs: ``estimated_state`` [q; v] (2n), then the ones the step reads
    (``step.reads`` and ``step.held.reads``, in that order): ``X_WC_desired``
    (RigidTransform), ``V_WC_desired`` ([w; v] of C in W), ``A_WC_desired`` (its derivative
    in W), ``force_command`` [s; f_d], ``F_S_observed`` ([moment; force] in S). Output:
    ``actuation`` (n, actuator order).
    """

    def __init__(self, plant, step):
        super().__init__()
        self.step = step
        self._plant_context = plant.CreateDefaultContext()  # scratch cache only
        self._state = self.DeclareVectorInputPort("estimated_state", plant.num_multibody_states())
        self._inputs = {name: self._declare_input(name) for name in step_reads(step)}
        self._held = None
        if step.held is not None:
            self._held = self.DeclareDiscreteState(BasicVector(step.held.initial))
            self.DeclarePeriodicDiscreteUpdateEvent(step.held.period, step.held.offset, self._update)
        # Recomputed when the state it takes or what it reads changes, and only then (an
        # input only the held update reads, F_o, changes at every sensor sample).
        tickets = {self._x_ticket(), self.all_state_ticket()} | {self._inputs[name][1] for name in step.reads}
        self.DeclareVectorOutputPort("actuation", plant.num_actuators(), self._calc, tickets)

    def _declare_input(self, name: str) -> tuple:
        """The input ``name``: (a function of the context that evaluates it, its ticket)."""
        port = (self.DeclareAbstractInputPort(name, AbstractValue.Make(RigidTransform())) if name == "X_WC_desired"
                else self.DeclareVectorInputPort(name, _VECTOR_INPUTS[name]))
        return port.Eval, port.ticket()

    def _x(self, context):
        """The state the step takes: the input's here."""
        return self._state.Eval(context)

    def _x_ticket(self):
        return self._state.ticket()

    def _read(self, context, names: tuple) -> tuple:
        return tuple(self._inputs[name][0](context) for name in names)

    def _calc(self, context, output):
        held = () if self._held is None else (context.get_discrete_state(self._held).value(),)
        output.SetFromVector(self.step(self._plant_context, self._x(context), *self._read(context, self.step.reads), *held))

    def _update(self, context, discrete_state):
        held = self.step.held
        value = held.update(self._plant_context, context.get_time(), context.get_discrete_state(self._held).value(),
                            self._x(context), *self._read(context, held.reads))
        discrete_state.set_value(self._held, value)


class OscStep(TaskSpaceStep):
    """The operational-space controller's arithmetic, framework apart
    (``OperationalSpaceController`` gives the formulas and takes the same arguments):
    ``step(plant_context, x, X_WC_desired, V_WC_desired, A_WC_desired)`` -> actuation."""

    reads = DESIRED_MOTION

    def __init__(self, plant, control_frame, wn: float, posture_q=None, posture_gain=5.0):
        super().__init__(plant, control_frame)
        self._Kp, self._Kd = wn**2, 2.0 * wn
        self._redundant = plant.num_velocities() > 6
        self._q_posture = np.asarray(
            plant.GetDefaultPositions() if posture_q is None else posture_q, dtype=float
        )
        self._Kp_null, self._Kd_null = posture_gain**2, 2.0 * posture_gain

    def _task_acceleration(self, A_WC_d, e, V_error) -> np.ndarray:
        """a* = A_WC_desired + Kd (V_WC_desired - V_WC) + Kp e (6, [angular; linear] in W)."""
        return A_WC_d + self._Kd * V_error + self._Kp * e

    def _task_wrench(self, Lambda, a_star, V_WC_d, V_error) -> np.ndarray:
        """Lambda a* (6, [moment; force] at C in W), before the bias terms."""
        return Lambda @ a_star

    def _generalized_force(self, plant_context, X_WC_d, V_WC_d, A_WC_d, *task):
        plant = self._plant
        J, e, V_error = self._tracking_errors(plant_context, X_WC_d, V_WC_d)
        M = plant.CalcMassMatrix(plant_context)
        M_inv, Lambda = _inverse_and_task_inertia(M, J)
        W = plant.world_frame()
        Jdot_v = plant.CalcBiasSpatialAcceleration(
            plant_context, JacobianWrtVariable.kV, self._C, np.zeros(3), W, W
        ).get_coeffs()
        Cv = plant.CalcBiasTerm(plant_context)
        tau_g = plant.CalcGravityGeneralizedForces(plant_context)
        mu = Lambda @ (J @ M_inv @ Cv - Jdot_v)
        p = -Lambda @ (J @ M_inv @ tau_g)
        F = self._task_wrench(Lambda, self._task_acceleration(A_WC_d, e, V_error), V_WC_d, V_error, *task)
        tau = J.T @ (F + mu + p)
        if self._redundant:
            q, v = plant.GetPositions(plant_context), plant.GetVelocities(plant_context)
            N = np.eye(len(v)) - M_inv @ J.T @ Lambda @ J
            tau_0 = M @ (self._Kp_null * (self._q_posture - q) - self._Kd_null * v) + Cv - tau_g
            tau += N.T @ tau_0
        return tau


class OperationalSpaceController(TaskSpaceController):
    """Khatib's operational-space control of the control point C (a baseline).

    .. pydrake_system::

        name: OperationalSpaceController
        input_ports:
        - estimated_state
        - X_WC_desired
        - V_WC_desired
        - A_WC_desired
        output_ports:
        - actuation

    ``tau = J^T (Lambda a* + mu + p)`` with J the geometric Jacobian of C (w.r.t. v, in W,
    rows [angular; linear]), ``Lambda = (J M^-1 J^T)^+``, the task-space bias terms
    ``mu = Lambda (J M^-1 C v - Jdot v)`` (Coriolis, centrifugal) and
    ``p = -Lambda J M^-1 tau_g`` (gravity; Drake's ``tau_g`` is on the right-hand side of
    ``M vdot + C v = tau_g + tau``), and the commanded task acceleration
    ``a* = A_WC_desired + Kd (V_WC_desired - V_WC) + Kp e``, e = ``pose_error`` (log map
    of ``R_d R^T``; ``p_d - p``), ``Kp = wn^2``, ``Kd = 2 wn`` (critical damping). Then
    ``J vdot + Jdot v = a*`` exactly, away from singularities.

    For n > 6 the redundant joints are held near a posture by the null-space torque
    ``N^T tau_0``, ``N = I - Jbar J``, ``Jbar = M^-1 J^T Lambda`` (dynamically
    consistent: it does not change the task acceleration), with
    ``tau_0 = M (Kp_null (q_posture - q) - Kd_null v) + C v - tau_g``; the bias part
    completes ``J^T (mu + p)`` to the full joint-space compensation ``C v - tau_g``, so
    the posture loop acts on an uncoupled double integrator. For n <= 6, N = 0 and the
    term is skipped. The arithmetic is ``step`` (``OscStep``, whose arguments it takes).

    Model knowledge: the full arm and load (M, C v and tau_g of ``plant``).

    Args:
        plant: the controller's MultibodyPlant, the full model of the arm *and* the load.
        control_frame: C in ``plant``, fixed to the hand.
        wn: natural frequency of the task-space error (rad/s), > 0.
        posture_q: posture of the null-space term (n, rad or m); default the plant's
            default positions. Unused for n <= 6.
        posture_gain: natural frequency of the null-space posture loop (rad/s):
            ``Kp_null = posture_gain^2``, ``Kd_null = 2 posture_gain``.

    ``estimated_state`` is the plant's [q; v] (2n); ``X_WC_desired`` a RigidTransform;
    ``V_WC_desired``, ``A_WC_desired`` 6-vectors [angular; linear] in W (rad/s, m/s,
    rad/s^2, m/s^2); ``actuation`` one entry per actuator (N m or N).
    """

    MODEL_KNOWLEDGE = "full arm and load (M, C v, g)"

    def __init__(self, plant, control_frame, wn: float, posture_q=None, posture_gain=5.0):
        super().__init__(plant, OscStep(plant, control_frame, wn, posture_q, posture_gain))
